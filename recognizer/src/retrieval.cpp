// k-NN over key-frame sequences: brute force and the pruned cascade.
#include <bisector/recognizer/retrieval.h>

#include <bisector/result.h>

#include <algorithm>
#include <numeric>
#include <queue>
#include <tuple>

namespace bisector::recognizer {

namespace {
// Bounds are compared with a little slack so rounding in a bound that equals the DTW
// distance in exact arithmetic never prunes a true neighbour.
double slack(double kth) { return kth * (1.0 + 1e-9) + 1e-300; }
bool exceeds(double bound, double kth) { return bound > slack(kth); }

bool before(const Neighbor& a, const Neighbor& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
}

// The k best so far by (distance, index); kth() is the k-th best (infinity until k are in).
class TopK {
 public:
  explicit TopK(int k) : k_(static_cast<size_t>(std::max(k, 0))) {}
  double kth() const { return best_.size() < k_ ? kDtwInfinity : best_.top().distance; }
  void offer(const Neighbor& n) {
    if (best_.size() < k_) {
      best_.push(n);
    } else if (before(n, best_.top())) {
      best_.pop();
      best_.push(n);
    }
  }
  std::vector<Neighbor> ascending() {
    std::vector<Neighbor> out;
    while (!best_.empty()) out.push_back(best_.top()), best_.pop();
    std::reverse(out.begin(), out.end());
    return out;
  }

 private:
  static bool worse(const Neighbor& a, const Neighbor& b) { return before(a, b); }
  size_t k_;
  std::priority_queue<Neighbor, std::vector<Neighbor>, decltype(&worse)> best_{&worse};
};

// Every candidate gets a full DTW; `clip(c)` is candidate c.
template <typename Clip>
std::vector<Neighbor> brute_force(const FeatureMethod& method, const SequenceView& query,
                                  size_t count, Clip&& clip, int k, double window_fraction,
                                  SearchStats* stats, size_t skip) {
  SearchStats st;
  std::vector<Neighbor> all;
  all.reserve(count);
  for (size_t c = 0; c < count; ++c) {
    if (c == skip) continue;
    ++st.candidates;
    ++st.dtw_started;
    const double d = sequence_distance(method, query, clip(c), window_fraction);
    if (d < kDtwInfinity) all.push_back({c, d});
  }
  const size_t keep = std::min(all.size(), static_cast<size_t>(std::max(k, 0)));
  std::partial_sort(all.begin(), all.begin() + keep, all.end(), before);
  all.resize(keep);
  if (stats) stats->add(st);
  return all;
}

// Whether the box bound of DTW(q, s) exceeds `kth`, from its first/last bound `first_last`
// (normalised): a path visits a cell in every row, and (the distance being symmetric) in
// every column, so the sum of the distances of the rows' (columns') key-frames to the other
// side's box adds to it. The columns are summed only if the rows did not suffice.
bool box_bound_exceeds(const FeatureMethod& method, const SequenceView& q, const SequenceView& s,
                       double first_last, double kth) {
  const int divisor = q.frames + s.frames;
  double rows = 0.0, cols = 0.0;
  for (int i = 1; i + 1 < q.frames; ++i) rows += method.box_lower_bound(q.frame(i), s.lo, s.hi);
  if (exceeds(first_last + rows / divisor, kth)) return true;
  for (int j = 1; j + 1 < s.frames; ++j) cols += method.box_lower_bound(s.frame(j), q.lo, q.hi);
  return exceeds(first_last + cols / divisor, kth);
}

// The cascade over the candidates `ids` (neither skipped nor empty): the first/last bound of
// each, visited in ascending order of it (stop once it exceeds the k-th best), then the
// bounding-box bound, then DTW abandoned against the k-th best so far. `order` is scratch.
template <typename Clip>
void cascade(const FeatureMethod& method, const SequenceView& q, const std::vector<size_t>& ids,
             Clip&& clip, double window_fraction, TopK& best, SearchStats& st,
             std::vector<std::pair<double, size_t>>& order) {
  const int n = q.frames;
  order.clear();
  for (size_t c : ids) {
    const SequenceView s = clip(c);
    const double lb = dtw_lower_bound(
        n, s.frames, [&](int i, int j) { return method.distance(q.frame(i), s.frame(j)); },
        [](int) { return 0.0; });
    order.emplace_back(lb, c);
  }
  std::sort(order.begin(), order.end());
  for (size_t o = 0; o < order.size(); ++o) {
    const size_t c = order[o].second;
    if (exceeds(order[o].first, best.kth())) {
      st.pruned_first_last += order.size() - o;  // sorted: every later one exceeds too
      break;
    }
    const SequenceView s = clip(c);
    if (best.kth() < kDtwInfinity && box_bound_exceeds(method, q, s, order[o].first, best.kth())) {
      ++st.pruned_box;
      continue;
    }
    ++st.dtw_started;
    // Abandoned only above the slack too: a tie with the k-th best must finish to be ranked.
    const double d = sequence_distance(method, q, s, window_fraction, slack(best.kth()));
    if (d == kDtwInfinity) {
      ++st.dtw_abandoned;
      continue;
    }
    best.offer({c, d});
  }
}

bool searchable(const FeatureMethod& method, const Sequence& query, int k) {
  return k > 0 && query.frames > 0 && query.dim == method.dim();
}

// The query as the cascade reads it, with its box computed here (into `box`, 2 dim floats)
// rather than trusted from the caller.
SequenceView boxed(const Sequence& query, std::vector<float>& box) {
  box.resize(2 * static_cast<size_t>(query.dim));
  SequenceView q{query.frames, query.dim, query.data.data(), box.data(), box.data() + query.dim};
  frame_box(q.data, q.frames, q.dim, box.data(), box.data() + q.dim);
  return q;
}

// The cascade over every candidate of a list or store (no index).
template <typename Clip>
std::vector<Neighbor> pruned(const FeatureMethod& method, const Sequence& query, size_t count,
                             Clip&& clip, int k, double window_fraction, SearchStats* stats,
                             size_t skip) {
  SearchStats st;
  TopK best(k);
  if (searchable(method, query, k)) {
    std::vector<size_t> ids;
    ids.reserve(count);
    for (size_t c = 0; c < count; ++c) {
      if (c == skip) continue;
      ++st.candidates;
      const SequenceView s = clip(c);
      if (s.frames > 0 && s.dim == method.dim()) ids.push_back(c);
    }
    std::vector<std::pair<double, size_t>> order;
    order.reserve(ids.size());
    std::vector<float> box;
    cascade(method, boxed(query, box), ids, clip, window_fraction, best, st, order);
  }
  if (stats) stats->add(st);
  return best.ascending();
}

// The cascade behind the coarse index: clusters in ascending order of their bound, members
// on theirs, the rest through cascade() cluster by cluster.
std::vector<Neighbor> indexed(const FeatureMethod& method, const Sequence& query,
                              const ClipStore& store, const ClipIndex& index, int k,
                              double window_fraction, SearchStats* stats, size_t skip) {
  if (index.size() != store.size() || store.dim() != method.dim())
    throw BisectorError("knn_pruned: the index was not built over this store and method");
  SearchStats st;
  TopK best(k);
  if (searchable(method, query, k)) {
    st.candidates = store.size() - (skip < store.size() ? 1 : 0);
    std::vector<float> box;
    const SequenceView q = boxed(query, box);
    const int n = q.frames;
    const auto& clusters = index.clusters();
    // (bound, FL to the centre, cluster): among clusters of equal bound (often 0, near the
    // query) the nearest centre first, so the k-th best falls early.
    std::vector<std::tuple<double, double, size_t>> visit(clusters.size());
    for (size_t g = 0; g < clusters.size(); ++g) {
      const double fl = first_last_distance(method, q, store.clip(clusters[g].centre));
      visit[g] = {index_lower_bound(fl, clusters[g].radius, n, clusters[g].max_frames), fl, g};
    }
    std::sort(visit.begin(), visit.end());
    const auto& members = index.members();
    const auto& radii = index.radii();
    const auto& frames = index.member_frames();
    auto clip = [&](size_t c) { return store.clip(c); };
    std::vector<size_t> left;
    std::vector<std::pair<double, size_t>> order;
    for (size_t v = 0; v < visit.size(); ++v) {
      const auto [lb, fl, g] = visit[v];
      const auto& cl = clusters[g];
      if (exceeds(lb, best.kth())) {  // sorted: every later cluster exceeds too
        for (size_t w = v; w < visit.size(); ++w) {
          const auto& c = clusters[std::get<2>(visit[w])];
          st.pruned_index += c.end - c.begin;
          if (skip < store.size() && std::find(members.begin() + c.begin, members.begin() + c.end,
                                               skip) != members.begin() + c.end)
            --st.pruned_index;
        }
        break;
      }
      left.clear();
      for (uint32_t i = cl.begin; i < cl.end; ++i) {
        if (members[i] == skip) continue;
        if (exceeds(index_lower_bound(fl, radii[i], n, static_cast<int>(frames[i])), best.kth()))
          ++st.pruned_index;
        else
          left.push_back(members[i]);
      }
      cascade(method, q, left, clip, window_fraction, best, st, order);
    }
  }
  if (stats) stats->add(st);
  return best.ascending();
}
}  // namespace

void SearchStats::add(const SearchStats& o) {
  candidates += o.candidates;
  pruned_index += o.pruned_index;
  pruned_first_last += o.pruned_first_last;
  pruned_box += o.pruned_box;
  dtw_started += o.dtw_started;
  dtw_abandoned += o.dtw_abandoned;
}

Sequence Sequence::from(const std::vector<std::vector<float>>& frames) {
  Sequence s;
  s.frames = static_cast<int>(frames.size());
  s.dim = frames.empty() ? 0 : static_cast<int>(frames[0].size());
  s.data.reserve(static_cast<size_t>(s.frames) * s.dim);
  for (const auto& f : frames) {
    if (static_cast<int>(f.size()) != s.dim)
      throw BisectorError("key-frames of one clip have different state-vector lengths");
    s.data.insert(s.data.end(), f.begin(), f.end());
  }
  s.recompute_box();
  return s;
}

void Sequence::recompute_box() {
  lo.assign(dim, 0.0f);
  hi.assign(dim, 0.0f);
  frame_box(data.data(), frames, dim, lo.data(), hi.data());
}

KeyframeResult select_method_keyframes(const FeatureMethod& method,
                                       const std::vector<MethodFrame>& frames) {
  std::vector<bool> valid(frames.size());
  for (size_t i = 0; i < frames.size(); ++i)
    valid[i] = frames[i].valid && static_cast<int>(frames[i].flat.size()) == method.dim();
  return select_keyframes(
      static_cast<int>(frames.size()), valid,
      [&](int i, int j) {
        return method.keyframe_distance(frames[i].flat.data(), frames[j].flat.data());
      },
      method.keyframe_threshold(), method.keyframe_mode());
}

double sequence_distance(const FeatureMethod& method, const SequenceView& a, const SequenceView& b,
                         double window_fraction, double abandon_above) {
  if (a.frames == 0 || b.frames == 0 || a.dim != method.dim() || b.dim != method.dim())
    return kDtwInfinity;
  const int radius = sakoe_chiba_radius(a.frames, b.frames, window_fraction);
  return dtw(
      a.frames, b.frames, [&](int i, int j) { return method.distance(a.frame(i), b.frame(j)); },
      radius, abandon_above);
}

std::vector<Neighbor> knn_brute_force(const FeatureMethod& method, const Sequence& query,
                                      const std::vector<Sequence>& candidates, int k,
                                      double window_fraction, SearchStats* stats, size_t skip) {
  return brute_force(
      method, query.view(), candidates.size(), [&](size_t c) { return candidates[c].view(); }, k,
      window_fraction, stats, skip);
}

std::vector<Neighbor> knn_brute_force(const FeatureMethod& method, const Sequence& query,
                                      const ClipStore& candidates, int k, double window_fraction,
                                      SearchStats* stats, size_t skip) {
  return brute_force(
      method, query.view(), candidates.size(), [&](size_t c) { return candidates.clip(c); }, k,
      window_fraction, stats, skip);
}

std::vector<Neighbor> knn_pruned(const FeatureMethod& method, const Sequence& query,
                                 const std::vector<Sequence>& candidates, int k,
                                 double window_fraction, SearchStats* stats, size_t skip) {
  return pruned(
      method, query, candidates.size(), [&](size_t c) { return candidates[c].view(); }, k,
      window_fraction, stats, skip);
}

std::vector<Neighbor> knn_pruned(const FeatureMethod& method, const Sequence& query,
                                 const ClipStore& candidates, int k, double window_fraction,
                                 SearchStats* stats, size_t skip, const ClipIndex* index) {
  if (index) return indexed(method, query, candidates, *index, k, window_fraction, stats, skip);
  return pruned(
      method, query, candidates.size(), [&](size_t c) { return candidates.clip(c); }, k,
      window_fraction, stats, skip);
}

std::vector<FrameMatch> frame_retrieval(const FeatureMethod& method, const float* query,
                                        const std::vector<Sequence>& candidates, int k) {
  std::vector<FrameMatch> out;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const Sequence& s = candidates[c];
    if (s.dim != method.dim()) continue;
    FrameMatch m{c, -1, kDtwInfinity};
    for (int i = 0; i < s.frames; ++i) {
      const double d = method.distance(query, s.frame(i));
      if (d < m.distance) m.keyframe = i, m.distance = d;
    }
    if (m.keyframe >= 0) out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const FrameMatch& a, const FrameMatch& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
  });
  if (k > 0 && out.size() > static_cast<size_t>(k)) out.resize(k);
  return out;
}

}  // namespace bisector::recognizer
