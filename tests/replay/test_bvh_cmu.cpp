// BVH import on the real CMU clips, both joint-name conventions: what the rig's sensors read
// reconstructs bones of constant length, feet on the floor when standing, continuous poses.
#include <bisector/replay/bvh_import.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>

using namespace bisector;
using namespace bisector::replay;

namespace {

std::string cmu(const std::string& file) {
  return std::string(BISECTOR_SHARED_DATA) + "/cmu/" + file;
}
bool have_cmu() { return std::filesystem::exists(cmu("INDEX.tsv")); }
#define REQUIRE_CMU()                                                                \
  if (!have_cmu()) {                                                                 \
    WARN("SKIPPED: CMU data not found at " << cmu("") << " (BISECTOR_SHARED_DATA)"); \
    return;                                                                          \
  }

// A clip imported the way `bisector import bvh` does, with the bone poses recovered back from
// the sensor samples (bone_pose_from), i.e. what a session reader would see.
struct Imported {
  BvhClip clip;
  std::optional<BvhImporter> im;
  std::vector<std::array<Pose, kBoneCount>> bones;  // from the samples, per written frame
  std::vector<std::vector<Pose>> fk;                // raw FK (file units), per written frame
};

// Heap-allocated so the importer's pointer to its clip stays valid.
std::unique_ptr<Imported> import(const std::string& file) {
  auto holder = std::make_unique<Imported>();
  Imported& out = *holder;
  auto c = load_bvh(cmu(file));
  REQUIRE(c.ok());
  out.clip = std::move(*c);
  auto im = BvhImporter::create(out.clip, {});
  INFO((im.ok() ? "" : im.error().to_string()));
  REQUIRE(im.ok());
  out.im.emplace(std::move(*im));
  const BvhImporter& imp = *out.im;
  const RigConfig& rig = imp.rig();
  std::vector<Pose> scratch;
  std::vector<SensorSample> samples;
  for (int f = imp.first_frame(); f < out.clip.frame_count; ++f) {
    std::array<Pose, kBoneCount> direct;
    imp.bone_poses(f, direct, scratch);
    out.fk.push_back(scratch);
    samples.clear();
    imp.body_samples(f, direct, samples);
    REQUIRE(samples.size() == kBoneCount);
    std::array<Pose, kBoneCount> rec;
    for (const SensorSample& s : samples) {
      const auto b = rig.bone_for_sensor(s.sensor_id);
      REQUIRE(b.has_value());
      CHECK(s.frame_no == static_cast<uint64_t>(f));
      CHECK(s.host_time == Approx(f * out.clip.frame_time));
      rec[static_cast<int>(*b)] =
          bone_pose_from({s.position, s.orientation}, rig.bone(*b).sensor_in_bone);
    }
    out.bones.push_back(rec);
  }
  return holder;
}

Eigen::Vector3d tip(const Imported& d, size_t f, Bone b) {
  return d.bones[f][static_cast<int>(b)].apply({0, d.im->rig().bone(b).length, 0});
}

// Parent bone -> the bone whose origin is at the parent's distal joint.
const std::pair<Bone, Bone> kChains[] = {{Bone::left_upper_arm, Bone::left_forearm},
                                         {Bone::left_forearm, Bone::left_hand},
                                         {Bone::right_upper_arm, Bone::right_forearm},
                                         {Bone::right_forearm, Bone::right_hand},
                                         {Bone::left_thigh, Bone::left_shin},
                                         {Bone::left_shin, Bone::left_foot},
                                         {Bone::right_thigh, Bone::right_shin},
                                         {Bone::right_shin, Bone::right_foot},
                                         {Bone::torso, Bone::head}};

void check_lengths(const Imported& d) {
  const RigConfig& rig = d.im->rig();
  double worst_rigid = 0.0, worst_aim_dir = 0.0, worst_attach = 0.0, torso_var = 0.0;
  for (size_t f = 0; f < d.bones.size(); ++f) {
    for (auto [parent, child] : kChains) {
      const Eigen::Vector3d a = d.bones[f][static_cast<int>(parent)].position;
      const Eigen::Vector3d c = d.bones[f][static_cast<int>(child)].position;
      if (parent == Bone::torso) {
        // The torso spans several spine joints: its +Y aims exactly at the neck, its length is
        // the rest length (the straight pelvis-neck distance varies a little as the spine bends).
        const Eigen::Vector3d y = d.bones[f][1].orientation * Eigen::Vector3d::UnitY();
        worst_aim_dir = std::max(worst_aim_dir, y.cross((c - a).normalized()).norm());
        torso_var = std::max(torso_var, std::abs((c - a).norm() - rig.bone(parent).length));
      } else {
        worst_rigid = std::max(worst_rigid, std::abs((c - a).norm() - rig.bone(parent).length));
        worst_rigid = std::max(worst_rigid, (tip(d, f, parent) - c).norm());
      }
    }
    // Hands, feet, head end at an End Site: the tip stays fixed in the frame of the joint the
    // bone follows (rigid attachment), checked in world metres.
    for (Bone b : {Bone::left_hand, Bone::right_hand, Bone::left_foot, Bone::right_foot}) {
      const int o = d.im->bone_nodes(b)[2];
      const Pose jw = d.im->to_world(d.fk[f][o]);
      const Pose jw0 = d.im->to_world(d.fk[0][o]);
      const Eigen::Vector3d local = jw.inverse().apply(tip(d, f, b));
      const Eigen::Vector3d local0 = jw0.inverse().apply(tip(d, 0, b));
      worst_attach = std::max(worst_attach, (local - local0).norm());
    }
  }
  INFO("worst chain length error " << worst_rigid << " m, torso aim " << worst_aim_dir
                                   << ", end attachment " << worst_attach
                                   << " m, torso straight-length variation " << torso_var << " m");
  CHECK(worst_rigid < 1e-6);
  CHECK(worst_attach < 1e-6);
  CHECK(worst_aim_dir < 1e-9);
  CHECK(torso_var < 0.1 * rig.bone(Bone::torso).length);
}

// No flips: every bone's step between frames is bounded; bones rigid on one joint turn by
// exactly as much as that joint does in the file (the mapping adds no jumps of its own).
void check_continuity(const Imported& d, double max_trunk_deg) {
  const double dt = d.clip.frame_time;
  double worst_extra = 0.0, worst_trunk = 0.0, worst_speed = 0.0;
  for (size_t f = 1; f < d.bones.size(); ++f) {
    for (int b = 0; b < kBoneCount; ++b) {
      const double step = d.bones[f][b].orientation.angularDistance(d.bones[f - 1][b].orientation);
      const int o = d.im->bone_nodes(static_cast<Bone>(b))[2];
      const double joint_step = d.fk[f][o].orientation.angularDistance(d.fk[f - 1][o].orientation);
      const bool aimed = d.im->mapping().bones[b].aim;
      worst_extra = std::max(worst_extra, step - joint_step - (aimed ? 0.1 : 1e-7));
      if (b == static_cast<int>(Bone::torso) || b == static_cast<int>(Bone::head) ||
          b == static_cast<int>(Bone::left_thigh) || b == static_cast<int>(Bone::right_thigh))
        worst_trunk = std::max(worst_trunk, step);
      const double v = (d.bones[f][b].position - d.bones[f - 1][b].position).norm() / dt;
      worst_speed = std::max(worst_speed, v);
    }
  }
  INFO("extra rotation beyond the file's joint " << worst_extra << " rad, trunk step "
                                                 << worst_trunk * 180 / M_PI << " deg, speed "
                                                 << worst_speed << " m/s");
  CHECK(worst_extra <= 0.0);
  CHECK(worst_trunk < max_trunk_deg * M_PI / 180.0);
  CHECK(worst_speed < 10.0);
}

// Lowest point of a foot's cylinder (ankle or toe tip end, minus the radius).
double foot_low(const Imported& d, size_t f, Bone b) {
  return std::min(d.bones[f][static_cast<int>(b)].position.z(), tip(d, f, b).z()) -
         d.im->rig().bone(b).radius;
}

// In frames where a foot stands still (ankle and toe tip move < 0.15 m/s over +-2 frames) its
// lowest point is on the floor within `tol`. Returns the number of standing foot-frames
// checked. The importer calibrates the floor from planted feet too, but as one number per
// clip: this checks that every planted frame of both feet agrees with it, and that it agrees
// with the floor the file itself has (CMU's y = 0).
int check_floor(const Imported& d, double tol) {
  std::vector<double> h;
  const double dt = d.clip.frame_time;
  INFO("floor " << d.im->floor() * d.im->scale() << " m above the file's zero ("
                << d.im->floor_reason() << ")");
  CHECK(std::abs(d.im->floor() * d.im->scale()) < 0.07);
  for (Bone b : {Bone::left_foot, Bone::right_foot}) {
    const int i = static_cast<int>(b);
    for (size_t f = 2; f + 2 < d.bones.size(); ++f) {
      const double v = std::max((tip(d, f + 2, b) - tip(d, f - 2, b)).norm(),
                                (d.bones[f + 2][i].position - d.bones[f - 2][i].position).norm()) /
                       (4 * dt);
      if (v > 0.15) continue;
      h.push_back(std::abs(foot_low(d, f, b)));
    }
  }
  REQUIRE(!h.empty());
  std::sort(h.begin(), h.end());
  const double p95 = h[h.size() * 95 / 100], worst = h.back();
  INFO(h.size() << " standing foot-frames, |height| median " << h[h.size() / 2] << " p95 " << p95
                << " max " << worst << " m");
  // Real CMU feet sit a few cm higher or lower from step to step (marker placement, heel
  // strike frames count as standing): 95% within `tol`, every one within 2 tol.
  CHECK(p95 < tol);
  CHECK(worst < 2 * tol);
  WARN(d.clip.source << ": floor " << d.im->floor() * d.im->scale() << " m vs file zero, "
                     << h.size() << " standing foot-frames, |height| median " << h[h.size() / 2]
                     << " p95 " << p95 << " max " << worst);
  return static_cast<int>(h.size());
}

}  // namespace

TEST_CASE("CMU MotionBuilder convention (115_02 pick box up, 141_09 step over)") {
  REQUIRE_CMU();
  const auto box_p = import("115_02.bvh");
  const Imported& box = *box_p;
  CHECK(box.im->mapping().name == "cmu-motionbuilder");
  // The unit is inferred from the skeleton's height: CMU's 0.0254/0.45 m.
  CHECK(box.im->scale() == Approx(0.0254 / 0.45));
  CHECK(box.im->height() > 1.2);
  CHECK(box.im->height() < 2.0);
  check_lengths(box);
  check_continuity(box, 10.0);
  // The subject stands throughout this clip: every frame is a standing frame for both feet.
  CHECK(check_floor(box, 0.03) > static_cast<int>(box.bones.size()));
  for (size_t f = 0; f < box.bones.size(); ++f)
    CHECK(std::abs(std::min(foot_low(box, f, Bone::left_foot),
                            foot_low(box, f, Bone::right_foot))) < 0.04);

  const auto step_p = import("141_09.bvh");
  const Imported& step = *step_p;
  CHECK(step.im->first_frame() == 1);  // leading T-pose frame dropped
  check_lengths(step);
  check_continuity(step, 20.0);
  CHECK(check_floor(step, 0.05) > 30);
}

TEST_CASE("CMU 3ds Max convention (131_01 walk, 131_03 hop)") {
  REQUIRE_CMU();
  const auto walk_p = import("131_01.bvh");
  const Imported& walk = *walk_p;
  CHECK(walk.im->mapping().name == "cmu-3dsmax");
  CHECK(walk.im->scale() == Approx(0.0254 / 0.45));
  check_lengths(walk);
  check_continuity(walk, 10.0);
  CHECK(check_floor(walk, 0.05) > 300);

  const auto hop_p = import("131_03.bvh");
  const Imported& hop = *hop_p;
  check_lengths(hop);
  check_continuity(hop, 10.0);
  CHECK(check_floor(hop, 0.05) > 100);
}

TEST_CASE("bone frames follow the contract: +Z anterior, feet dorsal, world +Z up") {
  REQUIRE_CMU();
  for (const char* file : {"115_02.bvh", "131_01.bvh"}) {
    INFO(file);
    const auto d_p = import(file);
    const Imported& d = *d_p;
    const auto& p = d.bones[0];
    auto axis = [&](Bone b, int k) {
      return Eigen::Vector3d(p[static_cast<int>(b)].orientation.toRotationMatrix().col(k));
    };
    // Standing: torso and head point up, shins down, feet's dorsal axis up.
    CHECK(axis(Bone::torso, 1).z() > 0.8);
    CHECK(axis(Bone::head, 1).z() > 0.8);
    CHECK(axis(Bone::left_shin, 1).z() < -0.8);
    CHECK(axis(Bone::right_foot, 2).z() > 0.7);
    // Anterior axes of torso, thighs and feet (their +Y) agree on the facing direction.
    const Eigen::Vector3d face = axis(Bone::torso, 2);
    CHECK(face.dot(axis(Bone::left_thigh, 2)) > 0.5);
    CHECK(face.dot(axis(Bone::left_foot, 1)) > 0.5);
    CHECK(face.dot(axis(Bone::right_foot, 1)) > 0.5);
    // +X = Y x Z is the subject's left for an upright, forward-facing torso: it points from
    // the right shoulder to the left one (no mirroring in the axis conversion).
    const Eigen::Vector3d l = p[static_cast<int>(Bone::left_upper_arm)].position -
                              p[static_cast<int>(Bone::right_upper_arm)].position;
    CHECK(l.normalized().dot(axis(Bone::torso, 0)) > 0.7);
  }
}
