// Feature methods: ours (MULTI+PFH, and MULTI and PFH alone) and the baselines of the
// paper's §5.2 (POS, RELA-COOR, RELA-DIS, RELA-TRANS), each a per-frame state vector, a
// frame distance, a key-frame distance and a blob encoding. Every method goes through the
// same key-frame and DTW machinery. docs/methods.md describes each one.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>
#include <bisector/recognizer/keyframes.h>
#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::recognizer {

/// One frame as a method sees it.
struct MethodFrame {
  bool valid = false;
  std::vector<float> flat;                    ///< the state vector, dim() floats when valid
  std::optional<pipeline::FrameFeature> ibs;  ///< IBS methods: the whole feature (it is stored)
};

/// A feature method. Implementations are immutable after construction: every member is
/// const and safe to call from several threads.
class FeatureMethod {
 public:
  virtual ~FeatureMethod() = default;
  virtual std::string name() const = 0;
  /// Bumped whenever the state vector or distance changes; stored with every clip.
  virtual int version() const = 0;
  /// The parameters that shape the stored features ("key=value ..."), stored with clips.
  virtual std::string params() const = 0;
  /// True if compute() needs the frame's IBS feature (pipeline::FeatureEngine).
  virtual bool uses_ibs() const = 0;
  /// Length of the state vector.
  virtual int dim() const = 0;

  /// The frame's state vector. `ibs` must be given when uses_ibs() (may be null otherwise).
  virtual MethodFrame compute(const RigFrame& frame, const RigConfig& rig,
                              const pipeline::FrameFeature* ibs) const = 0;
  /// Frame distance (the DTW cost) between two state vectors of dim() floats; symmetric
  /// (the k-NN bounds rely on it).
  virtual double distance(const float* a, const float* b) const = 0;
  /// True if distance() is a metric (the triangle inequality holds), which the coarse
  /// clip index (clip_index.h) relies on.
  virtual bool distance_is_metric() const { return false; }
  /// A lower bound of distance(q, x) over every x inside the axis-aligned box [lo, hi].
  virtual double box_lower_bound(const float* q, const float* lo, const float* hi) const = 0;
  /// The distance key-frame selection uses, and how its threshold is read.
  virtual double keyframe_distance(const float* a, const float* b) const = 0;
  virtual ThresholdMode keyframe_mode() const = 0;
  virtual double keyframe_threshold() const = 0;

  /// Blob of one key-frame as stored in the database (IBS methods: the whole FrameFeature,
  /// so the live recognizer can use it; baselines: the state vector).
  std::vector<uint8_t> encode(const MethodFrame& f) const;
  /// Reads a blob back (state vector rebuilt for IBS methods). Errors name what is wrong.
  Result<MethodFrame> decode(const uint8_t* data, size_t size) const;

 protected:
  /// IBS methods: the state vector of a FrameFeature.
  virtual std::vector<float> flatten(const pipeline::FrameFeature& f) const;
};

/// Every method name, ours first: multi_pfh, multi, pfh, multi_pfh_rel, then the baselines pos,
/// rela_coor, rela_dis, rela_trans.
const std::vector<std::string>& method_names();
/// The default of query and the Python module: the extended feature multi_pfh_rel, the best
/// retrieval of real motion (docs/real-motion.md). The paper's MULTI+PFH is "multi_pfh".
inline constexpr std::string_view kDefaultMethod = "multi_pfh_rel";
/// The method `name` for pipeline config `cfg`; throws BisectorError naming the known methods.
std::unique_ptr<FeatureMethod> make_method(std::string_view name, const PipelineConfig& cfg);
/// Parses "a,b,c" (or "all") into method names; throws BisectorError on an unknown name.
std::vector<std::string> parse_method_list(const std::string& list);

/// multi_pfh_rel's weight of d_pos (the object's body-relative position, L1 in body sizes)
/// beside eq. 5. Chosen from the scales, not from the real-motion results: moving the object by
/// a quarter of the body's size (about 0.2 m) costs 0.005, a quarter of the median eq.-5
/// distance between frames of the synthetic dataset (0.020, bench_feature). FeatureConfig::w3
/// set to it gives the live recognizer the same frame distance.
inline constexpr double kPositionWeight = 0.02;

/// Key-frame threshold of the baselines and PFH alone, relative to the clip's first pair
/// distance: their distances have other units than d_multi, so the paper's absolute 0.15
/// does not transfer (docs/methods.md).
inline constexpr double kRelativeKeyframeThreshold = 0.3;

/// The joints the baselines use: every bone's proximal point (14; torso -> pelvis, head ->
/// neck) plus the distal ends of the head, hands and feet (5), in this order.
inline constexpr int kJointCount = 19;
std::array<Eigen::Vector3d, kJointCount> body_joints(const RigFrame& frame, const RigConfig& rig);

// FrameFeature blobs, shared by the IBS methods and the interaction log.
std::vector<uint8_t> encode_frame_feature(const pipeline::FrameFeature& f);
Result<pipeline::FrameFeature> decode_frame_feature(const uint8_t* data, size_t size);
/// Several blobs in one (u32 count, then u32 length + bytes each), little-endian.
std::vector<uint8_t> pack_blobs(const std::vector<std::vector<uint8_t>>& blobs);
Result<std::vector<std::vector<uint8_t>>> unpack_blobs(const uint8_t* data, size_t size);

}  // namespace bisector::recognizer
