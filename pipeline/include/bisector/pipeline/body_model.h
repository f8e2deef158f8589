// The body model of the paper (§3.2): one cylinder per bone, sampled once in bone coordinates,
// every sample labelled at the five levels of the body hierarchy; per frame only transforms.
//
// Label tables (the same numbers are in docs/features.md):
//  level 0 (2 regions):  0 upper body (head, torso, arms), 1 lower body (legs).
//  level 1 (6 regions):  0 head, 1 torso, 2 left arm, 3 right arm, 4 left leg, 5 right leg
//                        (arm = upper arm, forearm, hand; leg = thigh, shin, foot).
//  level 2 (14 regions): the Bone enum value.
//  level 3 (28 regions): 2 * bone + half, half 0 = front (bone-local z >= 0, anterior,
//                        on the sample grid before jitter), 1 = back (z < 0).
//  level 4 (38 regions): bones in Bone order, each taking 2 consecutive labels (front, back),
//                        except torso, upper arms and thighs which take 4:
//                        front-proximal, front-distal, back-proximal, back-distal
//                        (proximal = the half of the rings nearer the bone's origin).
// Mirror maps swap left and right and keep front/back and proximal/distal.
#pragma once

#include <bisector/pipeline/object_model.h>
#include <bisector/pipeline_config.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace bisector::pipeline {

/// Labels of one body sample at every level (see the tables above).
using SampleLabels = std::array<uint8_t, 5>;

class BodyModel {
 public:
  /// Samples every bone's lateral cylinder surface (caps are inside the neighbouring joints
  /// and are not sampled) on a staggered ring grid of spacing 1/sqrt(density), with a
  /// deterministic jitter of at most `jitter` metres per coordinate. The grid of each bone
  /// (before jitter) is symmetric under bone-local x -> -x and the same for a left bone and
  /// its right twin of the same size, so a mirrored rig gives the mirrored sample set up to
  /// the jitter (mirror_sample() pairs them up).
  /// Throws BisectorError if a bone has a non-positive length or radius, or density <= 0.
  BodyModel(const RigConfig& rig, const SamplingConfig& sampling, double jitter);

  size_t size() const { return local_.size(); }
  /// Sample positions in their bone's coordinates; samples of one bone are contiguous.
  const std::vector<Eigen::Vector3d>& local_points() const { return local_; }
  Bone bone_of(size_t i) const { return static_cast<Bone>(labels_[i][2]); }
  const SampleLabels& labels(size_t i) const { return labels_[i]; }
  int label(int level, size_t i) const { return labels_[i][level]; }
  /// Samples of bone b are [bone_begin(b), bone_end(b)).
  size_t bone_begin(Bone b) const { return begin_[static_cast<int>(b)]; }
  size_t bone_end(Bone b) const { return begin_[static_cast<int>(b) + 1]; }
  /// The sample that is the mirror image of sample i up to jitter (on the mirror bone, local
  /// x negated); i itself if the twin bones differ in size.
  size_t mirror_sample(size_t i) const { return mirror_[i]; }

  /// The free cone (object_model.h) of sample i at `level`, in its bone's coordinates, against
  /// the samples of its own bone (the others move): a conservative bound for culling.
  ///
  /// `solid`: the cone that also blocks the balls which, shrunk by solid_margin(bone), enter
  /// the bone's solid cylinder. Every point of the lateral surface is within the margin of a
  /// sample, so an empty ball shrunk by it never crosses the lateral surface: it enters the
  /// solid only by lying inside it or through an (unsampled) end cap. Inside, its partner
  /// site is within the margin of the solid; through a cap, the ball only reaches samples
  /// less than radius + margin from that end (those rings keep their hollow cones), or has
  /// its partner within radius + margin beyond that end and of the axis. So solid cones hold
  /// for a frame in which no other site lies in solid_zone(bone): the cylinder of radius
  /// R + m around the axis from R + m before its start to R + m past its end, m the margin.
  const FreeCone& free_cone(size_t i, int level, bool solid = false) const {
    return (solid ? solid_cones_ : cones_)[i * kFreeConeLevels + level];
  }
  /// The covering radius of bone b's lateral surface by its samples (with their jitter).
  double solid_margin(Bone b) const { return margin_[static_cast<int>(b)]; }

  /// Balls (bone coordinates) over a dozen neighbouring samples each, holding all of bone b's
  /// samples between them, and one ball holding them all: what the object's culling tests.
  struct Ball {
    Eigen::Vector3d centre;
    double radius;
  };
  const Ball* patches_begin(Bone b) const { return patches_.data() + patch_begin_[static_cast<int>(b)]; }
  const Ball* patches_end(Bone b) const { return patches_.data() + patch_begin_[static_cast<int>(b) + 1]; }
  const Ball& bone_ball(Bone b) const { return bone_ball_[static_cast<int>(b)]; }

  /// World positions of every sample for the frame's bone poses (out is resized to size()).
  void transform(const RigFrame& frame, std::vector<Eigen::Vector3d>& out) const;

  /// The label of region `label` of `level` in the mirrored body (left <-> right).
  static int mirror_label(int level, int label);
  /// A stable name for a region: "upper_body", "left_arm", "left_thigh_front_distal", ...
  static std::string label_name(int level, int label);
  /// The level-4 (38-region) label of a sample of `bone` on the front (or back) half,
  /// proximal (or distal) half.
  static int fine_label(Bone bone, bool front, bool proximal);
  /// The coarser labels (levels 0..3) of a bone and half.
  static SampleLabels labels_for(Bone bone, bool front, bool proximal);

 private:
  std::vector<Eigen::Vector3d> local_;
  std::vector<SampleLabels> labels_;
  std::vector<uint32_t> mirror_;
  std::vector<FreeCone> cones_, solid_cones_;
  std::array<double, kBoneCount> margin_{};
  std::vector<Ball> patches_;
  std::array<size_t, kBoneCount + 1> patch_begin_{};
  std::array<Ball, kBoneCount> bone_ball_{};
  std::array<size_t, kBoneCount + 1> begin_{};
};

/// True for the bones split along their axis at level 4 (torso, upper arms, thighs).
bool split_along_axis(Bone b);

}  // namespace bisector::pipeline
