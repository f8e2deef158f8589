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
        // Front means cos(phi) >= 0 on the grid, decided in integers (phi = pi k / per_ring):
        // the jittered z of a sample at phi = +-90 degrees has a random sign, which would give
        // a sample and its mirror image (whose jitter differs) different halves.
        const int k = 2 * i + (j % 2);
        const bool front = 2 * k <= g.per_ring || 2 * k >= 3 * g.per_ring;
        labels_.push_back(labels_for(bone, front, proximal));
        mirror_.push_back(static_cast<uint32_t>(j * g.per_ring + mirror_index(j, i)));
      }
    }
    // mirror_ holds in-bone indices for now; resolved below once every bone has its range.
    if (!twins)
      for (size_t k = begin_[b]; k < local_.size(); ++k)
        mirror_[k] = static_cast<uint32_t>(k - begin_[b]) | 0x80000000u;
  }
  begin_[kBoneCount] = local_.size();
  // Free cones (object_model.h), against the samples of the sample's own bone. Turning a bone
  // about its axis by 2 pi / per_ring maps its grid onto itself, so one sample per ring
  // (i = 0) is computed, in a frame where it sits at phi = 0, and the others are turned
  // copies. The grid is taken without jitter; the slack covers the jitter of both ends.
  // Solid cones also block balls entering the solid cylinder (see body_model.h), for the
  // rings at least radius + margin from both ends; the others keep their hollow cones.
  cones_.resize(local_.size() * kFreeConeLevels);
  solid_cones_.resize(local_.size() * kFreeConeLevels);
  const double slack = 2.0 * std::sqrt(3.0) * jitter + 1e-9;
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& spec = rig.bones[b];
    const Grid g = grids[b];
    // Covering radius of the lateral surface by the staggered grid (arc spacing a around,
    // ring spacing c along): the circumradius of its triangles, or, in the end strips, the
    // distance from an end's midpoint between two samples.
    const double a = 2 * M_PI * spec.radius / g.per_ring, c = spec.length / g.rings;
    margin_[b] = std::max((a * a + 4 * c * c) / (8 * c), std::hypot(0.5 * a, 0.5 * c)) +
                 std::sqrt(3.0) * jitter + 1e-9;
    const double R = spec.radius, L = spec.length, m = margin_[b];
    // Whether a ball meets the inside of the solid cylinder between heights y0 and y1.
    auto enters = [R](const Eigen::Vector3d& p, double r, double y0, double y1) {
      if (!(y1 > y0)) return false;
      const double rho = std::hypot(p.x(), p.z());
      const double dy = p.y() < y0 ? y0 - p.y() : p.y() > y1 ? p.y() - y1 : 0.0;
      return std::hypot(std::max(0.0, rho - R), dy) < r;
    };
    const double sin_cap = std::sin(free_cone_cap());
    auto ring_y = [&](int j) { return (j + 0.5) * spec.length / g.rings; };
    auto ring_phi = [&](int j, int i) {
      return 2 * M_PI * (i + ((j % 2 == 0) ? 0.0 : 0.5)) / g.per_ring;
    };
    for (int parity = 0; parity < 2 && parity < g.rings; ++parity) {
      const double turn = ring_phi(parity, 0);
      std::vector<Eigen::Vector3d> grid, reps;
      for (int j = 0; j < g.rings; ++j)
        for (int i = 0; i < g.per_ring; ++i) {
          const double phi = ring_phi(j, i) - turn;
          grid.emplace_back(spec.radius * std::sin(phi), ring_y(j), spec.radius * std::cos(phi));
        }
      for (int j = parity; j < g.rings; j += 2) reps.emplace_back(0.0, ring_y(j), spec.radius);
      const std::vector<FreeCone> rc = free_cones(reps, grid, slack);
      // Solid cones (body_model.h). A ball whose centre stays between the ends and that enters
      // the solid is no ridge's; nor is one that reaches the middle part of the solid (more than
      // R from either end), whatever its centre. A sample at least R + m from an end is never
      // touched by a ball centred beyond that end; below that, only directions that move the
      // centre away from the end (by more than the cap) keep it between the ends.
      std::vector<FreeCone> sc;
      for (int j = parity, r = 0; j < g.rings; j += 2, ++r) {
        const double y = ring_y(j);
        const bool near0 = y < R + m, near1 = y > L - R - m;
        auto rule = [&](const Eigen::Vector3d& c, double rad, const Eigen::Vector3d& dir) {
          if (enters(c, rad, R, L - R)) return true;
          const bool stays = (!near0 || dir.y() >= sin_cap) && (!near1 || dir.y() <= -sin_cap);
          return stays && enters(c, rad, 0.0, L);
        };
        const std::vector<FreeCone> one = free_cones({reps[r]}, grid, slack, rule, m);
        sc.insert(sc.end(), one.begin(), one.end());
      }
      for (int j = parity, r = 0; j < g.rings; j += 2, ++r)
        for (int i = 0; i < g.per_ring; ++i) {
          const double phi = ring_phi(j, i), cs = std::cos(phi), sn = std::sin(phi);
          auto turned = [&](FreeCone cone) {
            const Eigen::Vector3f ax = cone.axis;
            cone.axis = Eigen::Vector3f(static_cast<float>(ax.x() * cs + ax.z() * sn), ax.y(),
                                        static_cast<float>(-ax.x() * sn + ax.z() * cs))
                            .normalized();
            return cone;
          };
          for (int l = 0; l < kFreeConeLevels; ++l) {
            const size_t at = (begin_[b] + j * g.per_ring + i) * kFreeConeLevels + l;
            cones_[at] = turned(rc[r * kFreeConeLevels + l]);
            solid_cones_[at] = turned(sc[r * kFreeConeLevels + l]);
          }
        }
    }
    // Patches: balls over blocks of 3 rings by 4 samples round (bone coordinates).
    patch_begin_[b] = patches_.size();
    for (int j0 = 0; j0 < g.rings; j0 += 3)
      for (int i0 = 0; i0 < g.per_ring; i0 += 4) {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
        std::vector<size_t> in;
        for (int j = j0; j < std::min(j0 + 3, g.rings); ++j)
          for (int i = i0; i < std::min(i0 + 4, g.per_ring); ++i) {
            const size_t k = begin_[b] + j * g.per_ring + i;
            in.push_back(k);
            lo = lo.cwiseMin(local_[k]);
            hi = hi.cwiseMax(local_[k]);
          }
        const Eigen::Vector3d centre = 0.5 * (lo + hi);
        double r = 0.0;
        for (size_t k : in) r = std::max(r, (local_[k] - centre).norm());
        patches_.push_back({centre, r * (1 + 1e-12) + 1e-12});
      }
    {
      const Eigen::Vector3d centre(0.0, 0.5 * spec.length, 0.0);
      double r = 0.0;
      for (size_t k = begin_[b]; k < begin_[b + 1]; ++k) r = std::max(r, (local_[k] - centre).norm());
      bone_ball_[b] = {centre, r * (1 + 1e-12) + 1e-12};
    }
  }
  patch_begin_[kBoneCount] = patches_.size();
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
