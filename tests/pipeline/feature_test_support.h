// Frames for the feature-engine tests and benchmark: a standing rest pose, a box object built
// in code, and real CMU motion (BVH, through the replay importer) with a scripted box.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/object_model.h>
#include <bisector/replay/bvh.h>
#include <bisector/replay/bvh_import.h>
#include <bisector/rig.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace bisector::test {

/// An axis-aligned box mesh centred at the origin with half extents h.
inline pipeline::TriangleMesh box_mesh(const Eigen::Vector3d& h) {
  pipeline::TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                            (i & 4) ? h.z() : -h.z());
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

inline std::shared_ptr<const pipeline::ObjectModel> box_object(const Eigen::Vector3d& h,
                                                               int samples, uint64_t seed = 1) {
  auto mesh = box_mesh(h);
  auto pts = pipeline::sample_mesh(mesh, samples, seed);
  return std::make_shared<const pipeline::ObjectModel>(std::move(mesh), std::move(pts));
}

/// A rig in code (the default rig's sizes), with no object.
inline RigConfig test_rig() {
  RigConfig rig;
  rig.name = "test";
  auto set = [&](Bone b, double l, double r) {
    rig.bone(b).length = l;
    rig.bone(b).radius = r;
  };
  set(Bone::head, 0.24, 0.095);
  set(Bone::torso, 0.56, 0.15);
  for (Bone b : {Bone::left_upper_arm, Bone::right_upper_arm}) set(b, 0.30, 0.05);
  for (Bone b : {Bone::left_forearm, Bone::right_forearm}) set(b, 0.26, 0.04);
  for (Bone b : {Bone::left_hand, Bone::right_hand}) set(b, 0.19, 0.035);
  for (Bone b : {Bone::left_thigh, Bone::right_thigh}) set(b, 0.45, 0.08);
  for (Bone b : {Bone::left_shin, Bone::right_shin}) set(b, 0.43, 0.055);
  for (Bone b : {Bone::left_foot, Bone::right_foot}) set(b, 0.22, 0.04);
  return rig;
}

/// Standing, facing world +X, arms hanging, pelvis above the origin.
inline RigFrame rest_frame(const RigConfig& rig) {
  RigFrame f;
  auto rot = [](Eigen::Vector3d x, Eigen::Vector3d y, Eigen::Vector3d z) {
    Eigen::Matrix3d m;
    m.col(0) = x;
    m.col(1) = y;
    m.col(2) = z;
    return Eigen::Quaterniond(m);
  };
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  const auto up = rot(Y, Z, X), down = rot(-Y, -Z, X), foot = rot(-Y, X, Z);
  const double leg = rig.bone(Bone::left_thigh).length + rig.bone(Bone::left_shin).length + 0.06;
  const Eigen::Vector3d pelvis(0, 0, leg);
  const double tl = rig.bone(Bone::torso).length;
  f.bone(Bone::torso) = {pelvis, up};
  f.bone(Bone::head) = {pelvis + tl * Z, up};
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;  // facing +X, the left side is +Y
    const Bone ua = side == 0 ? Bone::left_upper_arm : Bone::right_upper_arm;
    const Bone fa = side == 0 ? Bone::left_forearm : Bone::right_forearm;
    const Bone ha = side == 0 ? Bone::left_hand : Bone::right_hand;
    const Bone th = side == 0 ? Bone::left_thigh : Bone::right_thigh;
    const Bone sh = side == 0 ? Bone::left_shin : Bone::right_shin;
    const Bone ft = side == 0 ? Bone::left_foot : Bone::right_foot;
    Eigen::Vector3d p = pelvis + (tl - 0.06) * Z + s * 0.21 * Y;
    f.bone(ua) = {p, down};
    p -= rig.bone(ua).length * Z;
    f.bone(fa) = {p, down};
    p -= rig.bone(fa).length * Z;
    f.bone(ha) = {p, down};
    Eigen::Vector3d q = pelvis + s * 0.09 * Y;
    f.bone(th) = {q, down};
    q -= rig.bone(th).length * Z;
    f.bone(sh) = {q, down};
    q -= rig.bone(sh).length * Z;
    f.bone(ft) = {q, foot};
  }
  f.bone_valid.fill(true);
  f.object_valid = true;
  return f;
}

/// The tip of a bone (its distal end on the axis), world.
inline Eigen::Vector3d bone_tip(const RigConfig& rig, const RigFrame& f, Bone b) {
  return f.bone(b).apply(Eigen::Vector3d(0, rig.bone(b).length, 0));
}

struct RealFrames {
  RigConfig rig;  ///< the subject's rig (no object: tests use box_object())
  std::vector<RigFrame> frames;
  std::string source;
};

/// `count` frames spread over a CMU clip, with a 0.4 x 0.3 x 0.3 m box standing still where
/// the right hand is at the clip's middle frame, 0.2 m in front of it (nullopt if the data is
/// absent). The box's pose is frame.object; use it with box_object({0.2, 0.15, 0.15}).
inline std::optional<RealFrames> cmu_frames(const std::string& name, int count) {
  const std::string path = std::string(BISECTOR_SHARED_DATA) + "/cmu/" + name;
  if (!std::filesystem::exists(path)) return std::nullopt;
  auto clip = replay::load_bvh(path);
  if (!clip) return std::nullopt;
  auto imp = replay::BvhImporter::create(*clip, replay::BvhImportOptions{});
  if (!imp) return std::nullopt;
  RealFrames out;
  out.rig = imp->rig();
  out.rig.object.reset();
  out.source = path;
  const int first = imp->first_frame();
  const int n = clip->frame_count - first;
  std::vector<Pose> scratch;
  std::array<Pose, kBoneCount> bones;
  imp->bone_poses(first + n / 2, bones, scratch);
  RigFrame mid;
  mid.bones = bones;
  const Eigen::Vector3d hand = bone_tip(out.rig, mid, Bone::right_hand);
  const Eigen::Vector3d fwd = (mid.bone(Bone::torso).orientation * Eigen::Vector3d::UnitZ());
  Pose box{hand + 0.2 * Eigen::Vector3d(fwd.x(), fwd.y(), 0).normalized(),
           Eigen::Quaterniond::Identity()};
  box.position.z() = std::max(box.position.z(), 0.16);
  for (int k = 0; k < count; ++k) {
    const int fr = first + static_cast<int>((static_cast<long>(n - 1) * k) / std::max(1, count - 1));
    imp->bone_poses(fr, bones, scratch);
    RigFrame f;
    f.time = imp->time_of(fr);
    f.frame_no = static_cast<uint64_t>(fr);
    f.bones = bones;
    f.bone_valid.fill(true);
    f.object = box;
    f.object_valid = true;
    out.frames.push_back(f);
  }
  return out;
}

}  // namespace bisector::test
