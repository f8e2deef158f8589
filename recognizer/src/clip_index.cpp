// ClipIndex: two-level clustering of the clips' (first, last) key-frame pairs.
#include <bisector/recognizer/clip_index.h>
#include <bisector/recognizer/methods.h>
#include <bisector/result.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <thread>

namespace bisector::recognizer {

double first_last_distance(const FeatureMethod& method, const SequenceView& a,
                           const SequenceView& b) {
  return method.distance(a.first(), b.first()) + method.distance(a.last(), b.last());
}

double index_lower_bound(double fl_query_centre, double radius, int n, int max_frames) {
  // The triangle inequality holds for the exact distances; the computed ones differ by up to
  // 2^-24 relatively (the methods subtract in float), so FL(q, x) >= FL(q, c) (1 - 2^-23) - r
  // for the computed values: the margin is 8 times that.
  const double gap = fl_query_centre - radius - 1e-6 * (fl_query_centre + radius);
  if (!(gap > 0.0)) return 0.0;
  const double lb = gap / (n + max_frames);
  return n == 1 ? lb / 2.0 : lb;
}

namespace {

struct Nearest {
  uint32_t slot = 0;  ///< into the centre list
  double distance = 0.0;
};

// Runs work(from, to) over [0, count) split among `threads` threads (this one included).
template <typename Work>
void parallel(size_t count, int threads, Work&& work) {
  const size_t nt = std::clamp<size_t>(threads, 1, std::max<size_t>(1, count / 4096));
  std::vector<std::thread> pool;
  for (size_t t = 1; t < nt; ++t) pool.emplace_back(work, count * t / nt, count * (t + 1) / nt);
  work(0, count / nt);
  for (auto& th : pool) th.join();
}

struct Centres {
  std::vector<uint32_t> clips;   ///< the centres' clip indices
  std::vector<Nearest> nearest;  ///< per item: its nearest centre and FL to it
};

// Up to `count` centres among `items` by farthest-first traversal (each new centre the item
// farthest from every centre so far, the first one drawn at random): the greedy k-centre
// clustering, whose largest radius is within twice the best possible, so the index's radii
// stay small and no natural cluster is left without a centre. An item skips the distance to a
// new centre c when FL(b, c) >= 2 FL(x, b) for its nearest centre b (triangle inequality).
Centres farthest_first(const FeatureMethod& method, const ClipStore& store,
                       const std::vector<uint32_t>& items, size_t count, std::mt19937& rng,
                       int threads) {
  Centres out;
  std::uniform_int_distribution<size_t> pick(0, items.size() - 1);
  out.clips.push_back(items[pick(rng)]);
  out.nearest.resize(items.size());
  const SequenceView first = store.clip(out.clips[0]);
  parallel(items.size(), threads, [&](size_t from, size_t to) {
    for (size_t t = from; t < to; ++t)
      out.nearest[t] = {0, first_last_distance(method, store.clip(items[t]), first)};
  });
  std::vector<double> to_new;  // FL(centre j, the new centre)
  while (out.clips.size() < std::min(count, items.size())) {
    size_t far = 0;
    for (size_t t = 1; t < items.size(); ++t)
      if (out.nearest[t].distance > out.nearest[far].distance) far = t;
    if (!(out.nearest[far].distance > 0.0)) break;  // every item sits on a centre
    const auto slot = static_cast<uint32_t>(out.clips.size());
    const SequenceView c = store.clip(items[far]);
    to_new.resize(slot);
    for (uint32_t j = 0; j < slot; ++j)
      to_new[j] = first_last_distance(method, store.clip(out.clips[j]), c);
    out.clips.push_back(items[far]);
    parallel(items.size(), threads, [&](size_t from, size_t to) {
      for (size_t t = from; t < to; ++t) {
        Nearest& n = out.nearest[t];
        if (to_new[n.slot] >= 2.0 * n.distance) continue;
        const double d = first_last_distance(method, store.clip(items[t]), c);
        if (d < n.distance) n = {slot, d};
      }
    });
  }
  return out;
}

// Items grouped by their nearest centre's slot.
std::vector<std::vector<uint32_t>> group(const std::vector<uint32_t>& items,
                                         const std::vector<Nearest>& nearest, size_t groups) {
  std::vector<std::vector<uint32_t>> out(groups);
  for (size_t t = 0; t < items.size(); ++t) out[nearest[t].slot].push_back(items[t]);
  return out;
}

float round_up(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace

ClipIndex::ClipIndex(const FeatureMethod& method, const ClipStore& store,
                     const ClipIndexOptions& opts)
    : clips_(store.size()) {
  if (store.size() >= std::numeric_limits<uint32_t>::max())
    throw BisectorError("ClipIndex holds at most 2^32 - 1 clips");
  if (!method.distance_is_metric())
    throw BisectorError("ClipIndex needs a metric frame distance; method " + method.name() +
                        "'s is not");
  if (store.dim() != method.dim())
    throw BisectorError("ClipIndex: the store's state vectors are not of method " + method.name());
  std::vector<uint32_t> ids;
  for (size_t i = 0; i < store.size(); ++i)
    if (store.frames(i) > 0) ids.push_back(static_cast<uint32_t>(i));
  if (ids.empty()) return;
  std::mt19937 rng(opts.seed);
  const auto top = farthest_first(
      method, store, ids, static_cast<size_t>(std::max(1, opts.top_clusters)), rng, opts.threads);
  const auto top_groups = group(ids, top.nearest, top.clips.size());
  members_.reserve(ids.size());
  radii_.reserve(ids.size());
  member_frames_.reserve(ids.size());
  for (const auto& g : top_groups) {
    if (g.empty()) continue;
    const auto leaf_size = static_cast<size_t>(std::max(1, opts.leaf_size));
    const size_t leaves = std::max<size_t>(1, (g.size() + leaf_size / 2) / leaf_size);
    const auto leaf = farthest_first(method, store, g, leaves, rng, opts.threads);
    const auto& centres = leaf.clips;
    const auto& nearest = leaf.nearest;
    std::vector<std::vector<size_t>> by_leaf(centres.size());
    for (size_t t = 0; t < g.size(); ++t) by_leaf[nearest[t].slot].push_back(t);
    for (size_t l = 0; l < centres.size(); ++l) {
      Cluster c;
      c.centre = centres[l];
      c.begin = static_cast<uint32_t>(members_.size());
      for (size_t t : by_leaf[l]) {
        const float r = round_up(nearest[t].distance);
        members_.push_back(g[t]);
        radii_.push_back(r);
        member_frames_.push_back(static_cast<uint32_t>(store.frames(g[t])));
        c.radius = std::max(c.radius, r);
        c.max_frames = std::max(c.max_frames, store.frames(g[t]));
      }
      c.end = static_cast<uint32_t>(members_.size());
      if (c.end > c.begin) clusters_.push_back(c);
    }
  }
}

size_t ClipIndex::bytes() const {
  return clusters_.capacity() * sizeof(Cluster) + members_.capacity() * sizeof(uint32_t) +
         radii_.capacity() * sizeof(float) + member_frames_.capacity() * sizeof(uint32_t) +
         sizeof(*this);
}

}  // namespace bisector::recognizer
