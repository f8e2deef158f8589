// The per-frame interaction feature of the paper (§3.3-3.4): the multi-resolution vectors V^r,
// the PFH of the IBS, and the frame distance d = w1 d_multi + w2 d_PFH (eq. 4, 5), plus the
// extended feature's position term w3 d_pos (FeatureConfig::w3).
#pragma once

#include <bisector/pipeline/body_model.h>
#include <bisector/pipeline/ibs.h>
#include <bisector/pipeline/object_model.h>
#include <bisector/pipeline_config.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bisector::pipeline {

/// Region counts of the five levels of the body hierarchy (upper/lower, 6 parts, 14 bones,
/// 28 front/back halves, 38 with upper arms, thighs and torso also split along their axis).
inline constexpr std::array<int, 5> kLevelSizes = {2, 6, 14, 28, 38};
inline constexpr int kLevelCount = 5;
inline constexpr int kPfhBins = 125;
/// A frame whose best possible ridge weight, (1 - d_min / 2D)^n for the closest body-object
/// sample pair, is below this has an empty IBS (the object is too far away to interact:
/// about 0.75 of the scene's half-diagonal D apart, 1.5-2 m for a standing subject).
inline constexpr double kMinBestWeight = 1e-12;

/// What the IBS of one frame looked like (for logs, sanity checks and the benchmark).
struct IbsSummary {
  int body_sites = 0;     ///< body samples given to qhull (after culling)
  int culled_sites = 0;   ///< body samples left out by culling
  int object_sites = 0;
  int shell_sites = 0;
  int ridges = 0;         ///< body-object ridges kept
  double area = 0.0;      ///< m^2, total IBS area
  double weight = 0.0;    ///< sum of ridge weights before normalisation
};

/// The feature of one frame. `valid` is false when no feature could be computed (invalid
/// bones, no object, NaN pose, empty IBS); `invalid_reason` then says why.
struct FrameFeature {
  bool valid = false;
  std::string invalid_reason;
  double time = 0.0;
  uint64_t frame_no = 0;
  std::array<std::vector<float>, kLevelCount> V;  ///< V[r] has kLevelSizes[r] entries
  std::array<float, kPfhBins> pfh{};              ///< sums to 1 when valid
  IbsSummary ibs;
  /// Where the object is relative to the body: the centre of the object's samples in the torso
  /// (pelvis) frame, divided by the body's size (torso + thigh + shin length, about 0.8 m for
  /// a 1.75 m subject), so subjects of any size compare. Not part of the paper's feature: the
  /// extended method multi_pfh_rel adds it (docs/methods.md). Set on every valid frame.
  std::array<float, 3> object_in_body{};
  bool object_in_body_valid = false;
};

/// The body size object_in_body is measured in: torso + left thigh + left shin length (m).
double body_size(const RigConfig& rig);

/// Wall time of each stage of one compute() (seconds), for the benchmark and logs.
struct FeatureTimings {
  double transform = 0.0;   ///< body and object samples to world, scene bounds
  double cull = 0.0;        ///< nearest-sample bounds, shell sites
  double qhull = 0.0;       ///< the Delaunay triangulation
  double ridge_walk = 0.0;  ///< body-object ridges out of it
  double weights = 0.0;     ///< eq. 1-3 and normalisation
  double pfh = 0.0;         ///< sampling the IBS and the pair histogram
  double total = 0.0;
};

/// Everything behind one frame's feature, for drawing and for checks: the world samples,
/// the qhull input, the ridges and their weights.
struct FrameIbs {
  FrameFeature feature;
  std::vector<Eigen::Vector3d> body_world;    ///< every body sample (BodyModel order)
  std::vector<Eigen::Vector3d> object_world;  ///< every object sample
  IbsSites sites;              ///< what qhull got: kept body, kept object, shell sites
  std::vector<int> site_sample;  ///< per site: its body or object sample index; -1 shell
  Ibs ibs;                     ///< ridges; body_site / object_site index `sites`
  std::vector<double> weights; ///< per ridge: area * w_distance * w_angle
  double D = 0.0;              ///< half the scene's bounding-box diagonal (eq. 3)
  Eigen::Vector3d scene_min = Eigen::Vector3d::Zero(), scene_max = Eigen::Vector3d::Zero();
};

/// The feature of the mirrored scene (left <-> right): V entries moved by
/// BodyModel::mirror_label, PFH bins moved by f2 -> -f2 (a reflection negates v = dp x u).
FrameFeature mirror_feature(const FrameFeature& f);

/// d_multi (eq. 4): sum over the first cfg.levels levels of (1/2)^r * (1/n_r) * ||V^r - V'^r||_1.
double d_multi(const FrameFeature& a, const FrameFeature& b, const FeatureConfig& cfg);
/// d_PFH: L1 distance of the two histograms divided by the 125 bins.
double d_pfh(const FrameFeature& a, const FrameFeature& b);
/// d_pos: L1 distance of the two object_in_body positions (body sizes); 0 unless both are valid.
double d_pos(const FrameFeature& a, const FrameFeature& b);
/// The recognizer's frame distance d = w1 * d_multi + w2 * d_PFH + w3 * d_pos: the paper's
/// eq. 5 plus the extended feature's position term (cfg.w3 = 0: eq. 5 exactly).
double frame_distance(const FrameFeature& a, const FrameFeature& b, const FeatureConfig& cfg);
/// The paper's eq. 5 alone: w1 * d_multi + w2 * d_PFH, whatever cfg.w3 says.
double paper_frame_distance(const FrameFeature& a, const FrameFeature& b, const FeatureConfig& cfg);

/// Turns RigFrames into FrameFeatures for one rig (body sizes) and its object mesh.
/// Construction samples the body and the object once (throws BisectorError if the mesh
/// cannot be loaded); compute() is const and safe to call from several threads at once.
/// The same frame always gives the same feature (sampling and qhull are deterministic).
/// A rig without an object gives an engine whose features are all invalid ("no object").
class FeatureEngine {
 public:
  FeatureEngine(const RigConfig& rig, const PipelineConfig& cfg);
  /// With an object model of the caller's (tests: mirrored or planar objects); null = none.
  FeatureEngine(const RigConfig& rig, const PipelineConfig& cfg,
                std::shared_ptr<const ObjectModel> object);
  ~FeatureEngine();
  FeatureEngine(FeatureEngine&&) noexcept;
  FeatureEngine& operator=(FeatureEngine&&) noexcept;

  FrameFeature compute(const RigFrame& frame) const;
  /// The same, filling `timings` (may be null).
  FrameFeature compute(const RigFrame& frame, FeatureTimings* timings) const;
  /// The feature with everything behind it (slower: copies the IBS out).
  FrameIbs analyse(const RigFrame& frame) const;
  const PipelineConfig& config() const;
  const BodyModel& body() const;
  const ObjectModel* object() const;  ///< null without an object

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::pipeline
