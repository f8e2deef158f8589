// A coarse index over a ClipStore for the k-NN cascade: clips clustered by their (first, last)
// key-frame pair, so a query skips whole clusters, and most clips of the clusters it opens,
// on a bound that costs no frame distance per clip.
//
// Why it is exact: the first/last-frame bound of DTW is FL(q, x) / (n + m), where
// FL(q, x) = d(q_0, x_0) + d(q_{n-1}, x_{m-1}). If the frame distance d is a metric (every
// method's but RELA-TRANS's squared distance), FL is a metric on the pairs, so for a centre
// c, FL(q, x) >= FL(q, c) - FL(c, x) (the triangle inequality). The index keeps FL(c, x) for
// every clip (rounded up) and per cluster the largest of them and the most key-frames; a query
// computes FL(q, c) once per cluster.
#pragma once

#include <bisector/recognizer/clip_store.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace bisector::recognizer {

class FeatureMethod;

struct ClipIndexOptions {
  int top_clusters = 16;  ///< first level: centres among all clips (farthest-first)
  int leaf_size = 1000;   ///< second level: about this many clips per leaf cluster on average
  uint32_t seed = 1;      ///< the first centre drawn (the build is deterministic)
  int threads = 1;        ///< threads for the build
};

class ClipIndex {
 public:
  struct Cluster {
    uint32_t centre = 0;          ///< the clip whose (first, last) pair is the centre
    uint32_t begin = 0, end = 0;  ///< its members: members()[begin, end)
    float radius = 0;             ///< the largest FL(centre, member), rounded up
    int max_frames = 0;           ///< the most key-frames of a member
  };

  ClipIndex() = default;
  /// Clusters the non-empty clips of `store` under `method`'s frame distance. Throws
  /// BisectorError if that distance is no metric or the store holds other state vectors.
  /// Cost: about (top_clusters + leaf clusters per top cluster) FL evaluations per clip, fewer
  /// where the triangle inequality rules a centre out. The store must not change afterwards.
  ClipIndex(const FeatureMethod& method, const ClipStore& store, const ClipIndexOptions& opts = {});

  size_t size() const { return clips_; }  ///< clips of the store it was built over
  const std::vector<Cluster>& clusters() const { return clusters_; }
  /// Non-empty clip indices grouped by cluster.
  const std::vector<uint32_t>& members() const { return members_; }
  /// FL(centre, member) rounded up, aligned with members().
  const std::vector<float>& radii() const { return radii_; }
  /// Key-frames of each member, aligned with members().
  const std::vector<uint32_t>& member_frames() const { return member_frames_; }
  size_t bytes() const;

 private:
  size_t clips_ = 0;
  std::vector<Cluster> clusters_;
  std::vector<uint32_t> members_;
  std::vector<float> radii_;
  std::vector<uint32_t> member_frames_;
};

/// FL(a, b) = d(a_0, b_0) + d(a_last, b_last) under `method`'s frame distance (both non-empty).
double first_last_distance(const FeatureMethod& method, const SequenceView& a,
                           const SequenceView& b);

/// A lower bound of the DTW distance (dtw.h convention) of a query of `n` frames and a clip of
/// at most `max_frames` frames, from FL(q, c) and an upper bound `radius` of FL(c, x): the
/// triangle inequality, less a margin for rounding (1e-6 of FL(q, c) + radius: the frame
/// distances subtract in float), over the largest divisor (halved when a
/// 1 x 1 DTW is possible, whose first and last cells coincide). 0 when nothing is known.
double index_lower_bound(double fl_query_centre, double radius, int n, int max_frames);

}  // namespace bisector::recognizer
