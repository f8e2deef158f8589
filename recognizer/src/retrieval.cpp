// k-NN over key-frame sequences: brute force and the pruned cascade.
#include <bisector/recognizer/retrieval.h>

#include <algorithm>
#include <numeric>
#include <queue>

namespace bisector::recognizer {

namespace {
// Bounds are compared with a little slack so rounding in a bound that equals the DTW
// distance in exact arithmetic never prunes a true neighbour.
bool exceeds(double bound, double kth) { return bound > kth * (1.0 + 1e-9) + 1e-300; }

bool before(const Neighbor& a, const Neighbor& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
}
}  // namespace

void SearchStats::add(const SearchStats& o) {
  candidates += o.candidates;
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
  if (frames == 0) return;
  std::copy(frame(0), frame(0) + dim, lo.begin());
  std::copy(frame(0), frame(0) + dim, hi.begin());
  for (int i = 1; i < frames; ++i)
    for (int k = 0; k < dim; ++k) {
      lo[k] = std::min(lo[k], frame(i)[k]);
      hi[k] = std::max(hi[k], frame(i)[k]);
    }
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

double sequence_distance(const FeatureMethod& method, const Sequence& a, const Sequence& b,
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
  SearchStats st;
  std::vector<Neighbor> all;
  all.reserve(candidates.size());
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (c == skip) continue;
    ++st.candidates;
    ++st.dtw_started;
    const double d = sequence_distance(method, query, candidates[c], window_fraction);
    if (d < kDtwInfinity) all.push_back({c, d});
  }
  const size_t keep = std::min(all.size(), static_cast<size_t>(std::max(k, 0)));
  std::partial_sort(all.begin(), all.begin() + keep, all.end(), before);
  all.resize(keep);
  if (stats) stats->add(st);
  return all;
}

std::vector<Neighbor> knn_pruned(const FeatureMethod& method, const Sequence& query,
                                 const std::vector<Sequence>& candidates, int k,
                                 double window_fraction, SearchStats* stats, size_t skip) {
  SearchStats st;
  if (k <= 0 || query.frames == 0 || query.dim != method.dim()) {
    if (stats) stats->add(st);
    return {};
  }
  // Stage 1: the first/last bound (two frame distances) for every candidate.
  std::vector<std::pair<double, size_t>> order;
  order.reserve(candidates.size());
  const int n = query.frames;
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (c == skip) continue;
    ++st.candidates;
    const Sequence& s = candidates[c];
    if (s.frames == 0 || s.dim != method.dim()) continue;
    const double lb = dtw_lower_bound(
        n, s.frames, [&](int i, int j) { return method.distance(query.frame(i), s.frame(j)); },
        [](int) { return 0.0; });
    order.emplace_back(lb, c);
  }
  std::sort(order.begin(), order.end());
  // Max-heap of the best k so far (top = the k-th best).
  auto worse = [](const Neighbor& a, const Neighbor& b) { return before(a, b); };
  std::priority_queue<Neighbor, std::vector<Neighbor>, decltype(worse)> best(worse);
  auto kth = [&] {
    return best.size() < static_cast<size_t>(k) ? kDtwInfinity : best.top().distance;
  };
  for (size_t o = 0; o < order.size(); ++o) {
    const size_t c = order[o].second;
    if (exceeds(order[o].first, kth())) {
      st.pruned_first_last += order.size() - o;  // sorted: every later one exceeds too
      break;
    }
    const Sequence& s = candidates[c];
    if (n > 2 && kth() < kDtwInfinity) {
      const double lb = dtw_lower_bound(
          n, s.frames, [&](int i, int j) { return method.distance(query.frame(i), s.frame(j)); },
          [&](int i) { return method.box_lower_bound(query.frame(i), s.lo.data(), s.hi.data()); });
      if (exceeds(lb, kth())) {
        ++st.pruned_box;
        continue;
      }
    }
    ++st.dtw_started;
    const double d = sequence_distance(method, query, s, window_fraction, kth());
    if (d == kDtwInfinity) {
      ++st.dtw_abandoned;
      continue;
    }
    const Neighbor cand{c, d};
    if (best.size() < static_cast<size_t>(k)) {
      best.push(cand);
    } else if (before(cand, best.top())) {
      best.pop();
      best.push(cand);
    }
  }
  std::vector<Neighbor> out;
  while (!best.empty()) out.push_back(best.top()), best.pop();
  std::reverse(out.begin(), out.end());
  if (stats) stats->add(st);
  return out;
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
