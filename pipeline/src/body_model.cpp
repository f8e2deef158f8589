// Labelled cylinder sampling of the body (see body_model.h for the label tables).
#include <bisector/pipeline/body_model.h>

#include "random.h"

#include <cmath>

namespace bisector::pipeline {
namespace {

constexpr int kLevel1[kBoneCount] = {0, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5};
constexpr const char* kLevel0Names[2] = {"upper_body", "lower_body"};
constexpr const char* kLevel1Names[6] = {"head",    "torso",    "left_arm",
                                         "right_arm", "left_leg", "right_leg"};

// First level-4 label of each bone (2 or 4 labels per bone, in Bone order).
std::array<int, kBoneCount + 1> fine_offsets() {
  std::array<int, kBoneCount + 1> off{};
  for (int b = 0; b < kBoneCount; ++b)
    off[b + 1] = off[b] + (split_along_axis(static_cast<Bone>(b)) ? 4 : 2);
  return off;
}
const std::array<int, kBoneCount + 1> kFineOffset = fine_offsets();

}  // namespace

bool split_along_axis(Bone b) {
  return b == Bone::torso || b == Bone::left_upper_arm || b == Bone::right_upper_arm ||
         b == Bone::left_thigh || b == Bone::right_thigh;
}

int BodyModel::fine_label(Bone bone, bool front, bool proximal) {
  const int b = static_cast<int>(bone);
  if (!split_along_axis(bone)) return kFineOffset[b] + (front ? 0 : 1);
  return kFineOffset[b] + (front ? 0 : 2) + (proximal ? 0 : 1);
}

SampleLabels BodyModel::labels_for(Bone bone, bool front, bool proximal) {
  const int b = static_cast<int>(bone);
  SampleLabels l;
  l[0] = static_cast<uint8_t>(b >= static_cast<int>(Bone::left_thigh) ? 1 : 0);
  l[1] = static_cast<uint8_t>(kLevel1[b]);
  l[2] = static_cast<uint8_t>(b);
  l[3] = static_cast<uint8_t>(2 * b + (front ? 0 : 1));
  l[4] = static_cast<uint8_t>(fine_label(bone, front, proximal));
  return l;
}

int BodyModel::mirror_label(int level, int label) {
  switch (level) {
    case 0:
      return label;
    case 1:
      return label < 2 ? label : (label % 2 == 0 ? label + 1 : label - 1);
    case 2:
      return static_cast<int>(mirror_bone(static_cast<Bone>(label)));
    case 3:
      return 2 * static_cast<int>(mirror_bone(static_cast<Bone>(label / 2))) + label % 2;
    default: {
      int b = 0;
      while (kFineOffset[b + 1] <= label) ++b;
      const int mb = static_cast<int>(mirror_bone(static_cast<Bone>(b)));
      return kFineOffset[mb] + (label - kFineOffset[b]);
    }
  }
}

std::string BodyModel::label_name(int level, int label) {
  switch (level) {
    case 0:
      return kLevel0Names[label];
    case 1:
      return kLevel1Names[label];
    case 2:
      return std::string(kBoneNames[label]);
    case 3:
      return std::string(kBoneNames[label / 2]) + (label % 2 == 0 ? "_front" : "_back");
    default: {
      int b = 0;
      while (kFineOffset[b + 1] <= label) ++b;
      const int k = label - kFineOffset[b];
      std::string n(kBoneNames[b]);
      if (!split_along_axis(static_cast<Bone>(b))) return n + (k == 0 ? "_front" : "_back");
      return n + (k < 2 ? "_front" : "_back") + (k % 2 == 0 ? "_proximal" : "_distal");
    }
  }
}

BodyModel::BodyModel(const RigConfig& rig, const SamplingConfig& sampling, double jitter) {
  if (!(sampling.body_samples_per_m2 > 0.0))
    throw BisectorError("sampling.body_samples_per_m2 must be positive");
  const double spacing = 1.0 / std::sqrt(sampling.body_samples_per_m2);
  struct Grid {
    int rings = 0, per_ring = 0;
  };
  std::array<Grid, kBoneCount> grids{};
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& spec = rig.bones[b];
    if (!(spec.length > 0.0) || !(spec.radius > 0.0))
      throw BisectorError("bone " + std::string(kBoneNames[b]) +
                          " needs a positive length and radius for the body model");
    // At least 6 samples round and 2 rings, so that every front/back (and proximal/distal)
    // region of even the thinnest bone has samples.
    grids[b].per_ring = std::max(6, static_cast<int>(std::lround(2 * M_PI * spec.radius / spacing)));
    grids[b].rings = std::max(2, static_cast<int>(std::lround(spec.length / spacing)));
  }
  for (int b = 0; b < kBoneCount; ++b) {
    const Bone bone = static_cast<Bone>(b);
    const BoneSpec& spec = rig.bones[b];
    const Grid g = grids[b];
    begin_[b] = local_.size();
    // Left and right twins share one random stream, so equal sizes give equal patterns.
    const int pair = std::min(b, static_cast<int>(mirror_bone(bone)));
    SplitMix64 rng(sampling.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(pair) + 1);
    // Independent jitter per sample: an exactly mirror-symmetric pattern would contain
    // exactly cocircular quadruples (isosceles trapezoids), which qhull has to merge.
    std::vector<Eigen::Vector3d> jit(static_cast<size_t>(g.rings * g.per_ring));
    for (auto& d : jit)
      d = Eigen::Vector3d(rng.uniform(-jitter, jitter), rng.uniform(-jitter, jitter),
                          rng.uniform(-jitter, jitter));
    auto mirror_index = [&](int ring, int i) {
      return (ring % 2 == 0) ? (g.per_ring - i) % g.per_ring : g.per_ring - 1 - i;
    };
    const bool twins = grids[static_cast<int>(mirror_bone(bone))].rings == g.rings &&
                       grids[static_cast<int>(mirror_bone(bone))].per_ring == g.per_ring;
    for (int j = 0; j < g.rings; ++j) {
      const double y = (j + 0.5) * spec.length / g.rings;
      const bool proximal = (j + 0.5) < 0.5 * g.rings;
      const double offset = (j % 2 == 0) ? 0.0 : 0.5;  // staggered rings
      for (int i = 0; i < g.per_ring; ++i) {
        const double phi = 2 * M_PI * (i + offset) / g.per_ring;  // from +Z towards +X
        const Eigen::Vector3d p =
            Eigen::Vector3d(spec.radius * std::sin(phi), y, spec.radius * std::cos(phi)) +
            jit[j * g.per_ring + i];
        local_.push_back(p);
        labels_.push_back(labels_for(bone, p.z() >= 0.0, proximal));
        mirror_.push_back(static_cast<uint32_t>(j * g.per_ring + mirror_index(j, i)));
      }
    }
    // mirror_ holds in-bone indices for now; resolved below once every bone has its range.
    if (!twins)
      for (size_t k = begin_[b]; k < local_.size(); ++k)
        mirror_[k] = static_cast<uint32_t>(k - begin_[b]) | 0x80000000u;
  }
  begin_[kBoneCount] = local_.size();
  for (int b = 0; b < kBoneCount; ++b) {
    const size_t mb_begin = begin_[static_cast<int>(mirror_bone(static_cast<Bone>(b)))];
    for (size_t k = begin_[b]; k < begin_[b + 1]; ++k)
      mirror_[k] = (mirror_[k] & 0x80000000u) ? static_cast<uint32_t>(k)
                                              : static_cast<uint32_t>(mb_begin + mirror_[k]);
  }
}

void BodyModel::transform(const RigFrame& frame, std::vector<Eigen::Vector3d>& out) const {
  out.resize(local_.size());
  for (int b = 0; b < kBoneCount; ++b) {
    const Eigen::Matrix3d r = frame.bones[b].orientation.normalized().toRotationMatrix();
    const Eigen::Vector3d t = frame.bones[b].position;
    for (size_t k = begin_[b]; k < begin_[b + 1]; ++k) out[k] = r * local_[k] + t;
  }
}

}  // namespace bisector::pipeline
