// Retrieval over clips of one method: DTW between key-frame sequences, k nearest clips by
// brute force or with lower-bound pruning (same answer, far fewer DTWs), and single-frame
// retrieval (§5.3: per clip its most similar key-frame, ranked). Candidates are a vector of
// Sequence or, at scale, a ClipStore (contiguous) with an optional ClipIndex.
#pragma once

#include <bisector/recognizer/clip_index.h>
#include <bisector/recognizer/clip_store.h>
#include <bisector/recognizer/dtw.h>
#include <bisector/recognizer/methods.h>

#include <cstddef>
#include <vector>

namespace bisector::recognizer {

/// A clip's key-frames as one method's state vectors, with their axis-aligned bounding box
/// (the per-clip summary the pruning bound uses).
struct Sequence {
  int frames = 0;
  int dim = 0;
  std::vector<float> data;  ///< frames x dim, row-major
  std::vector<float> lo, hi;

  const float* frame(int i) const { return data.data() + static_cast<size_t>(i) * dim; }
  SequenceView view() const { return {frames, dim, data.data(), lo.data(), hi.data()}; }
  /// Builds from state vectors of equal length (throws BisectorError if they differ).
  static Sequence from(const std::vector<std::vector<float>>& frames);
  void recompute_box();
};

/// Key-frames of a run of frames for `method` (its key-frame distance and threshold).
KeyframeResult select_method_keyframes(const FeatureMethod& method,
                                       const std::vector<MethodFrame>& frames);

/// DTW distance (dtw.h convention) of two sequences under `method`'s frame distance.
double sequence_distance(const FeatureMethod& method, const SequenceView& a, const SequenceView& b,
                         double window_fraction = 0.0, double abandon_above = kDtwInfinity);
inline double sequence_distance(const FeatureMethod& method, const Sequence& a, const Sequence& b,
                                double window_fraction = 0.0, double abandon_above = kDtwInfinity) {
  return sequence_distance(method, a.view(), b.view(), window_fraction, abandon_above);
}

struct Neighbor {
  size_t index = 0;  ///< into the candidate list
  double distance = 0.0;
};

/// What a search did (the pruning benchmark reports these).
struct SearchStats {
  size_t candidates = 0;
  size_t pruned_index = 0;       ///< skipped on the coarse index's bound (clip_index.h)
  size_t pruned_first_last = 0;  ///< skipped on the first/last-frame bound
  size_t pruned_box = 0;         ///< skipped on the bounding-box bound
  size_t dtw_started = 0;        ///< DTWs run (each is one "full DTW evaluation" begun)
  size_t dtw_abandoned = 0;      ///< of which stopped early against the k-th best
  void add(const SearchStats& o);
};

/// The k nearest candidates by DTW, ascending by (distance, index). Every candidate gets a
/// full DTW. `skip` (if < candidates.size()) is left out (leave-one-out queries).
std::vector<Neighbor> knn_brute_force(const FeatureMethod& method, const Sequence& query,
                                      const std::vector<Sequence>& candidates, int k,
                                      double window_fraction = 0.0, SearchStats* stats = nullptr,
                                      size_t skip = static_cast<size_t>(-1));

/// Same result as knn_brute_force (exactly, ties included), computed with a cascade: the
/// first/last-frame bound for every candidate, candidates visited in ascending order of it
/// (stop once it exceeds the k-th best), then the bounding-box bound (the query's key-frames
/// against the clip's box, or the clip's against the query's box: the larger), then DTW
/// abandoned against the k-th best so far.
std::vector<Neighbor> knn_pruned(const FeatureMethod& method, const Sequence& query,
                                 const std::vector<Sequence>& candidates, int k,
                                 double window_fraction = 0.0, SearchStats* stats = nullptr,
                                 size_t skip = static_cast<size_t>(-1));

/// knn_brute_force over a store (the same distances and result as over its clips as Sequences).
std::vector<Neighbor> knn_brute_force(const FeatureMethod& method, const Sequence& query,
                                      const ClipStore& candidates, int k,
                                      double window_fraction = 0.0, SearchStats* stats = nullptr,
                                      size_t skip = static_cast<size_t>(-1));

/// knn_pruned over a store: the same result as knn_brute_force, exactly. Without `index` the
/// cascade above; with one (built over this store under this method: else BisectorError) the
/// index's clusters are visited in ascending order of their bound (stop once it exceeds the
/// k-th best), each member first on its own index bound (no frame distance), then the members
/// left through the cascade above.
std::vector<Neighbor> knn_pruned(const FeatureMethod& method, const Sequence& query,
                                 const ClipStore& candidates, int k, double window_fraction = 0.0,
                                 SearchStats* stats = nullptr,
                                 size_t skip = static_cast<size_t>(-1),
                                 const ClipIndex* index = nullptr);

struct FrameMatch {
  size_t index = 0;  ///< candidate clip
  int keyframe = 0;  ///< its most similar key-frame
  double distance = 0.0;
};
/// Single-frame retrieval: for each clip its key-frame nearest to `query` (dim floats),
/// clips ranked by that distance; the first k (all if k <= 0).
std::vector<FrameMatch> frame_retrieval(const FeatureMethod& method, const float* query,
                                        const std::vector<Sequence>& candidates, int k);

}  // namespace bisector::recognizer
