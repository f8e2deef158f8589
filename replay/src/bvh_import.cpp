// BvhImporter: a parsed BVH clip resolved against a mapping table into our rig and frame
// contract (metres, world +Z up, floor z = 0, bone frames of sample.h).
#include <bisector/replay/bvh_import.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace bisector::replay {

namespace {

Eigen::Vector3d axis_vector(const std::string& a) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  v[a[1] - 'x'] = a[0] == '-' ? -1.0 : 1.0;
  return v;
}

bool is_foot(Bone b) { return b == Bone::left_foot || b == Bone::right_foot; }

// The largest rotation (rad) of any bone between two sets of poses.
double max_angle_step(const std::array<Pose, kBoneCount>& a,
                      const std::array<Pose, kBoneCount>& b) {
  double m = 0.0;
  for (int i = 0; i < kBoneCount; ++i)
    m = std::max(m, a[i].orientation.angularDistance(b[i].orientation));
  return m;
}

// Units a skeleton's height is commonly given in (m per unit), tried by `auto` scale.
struct Unit {
  const char* name;
  double metres;
};
constexpr Unit kUnits[] = {{"metres", 1.0},
                           {"centimetres", 0.01},
                           {"millimetres", 0.001},
                           {"inches", 0.0254},
                           // CMU's conversions: inches / 0.45 (the ASF "length" factor).
                           {"CMU units (0.0254/0.45 m)", 0.0254 / 0.45}};
constexpr double kTypicalHeight = 1.7;  // m, the prior for an adult's standing height

}  // namespace

Result<BvhImporter> BvhImporter::create(const BvhClip& clip, const BvhImportOptions& opt) {
  BvhImporter im;
  im.clip_ = &clip;
  const BvhSkeleton& skel = clip.skeleton;
  if (opt.map) {
    im.map_ = *opt.map;
  } else {
    auto m = detect_bvh_map(skel, clip.source);
    if (!m) return m.error();
    im.map_ = *m;
  }
  if (clip.frame_count < 1) return Error{"the clip has no frames", clip.source, {}, {}};
  if (opt.up != 'y' && opt.up != 'z') return Error{"up axis must be y or z", clip.source, {}, {}};
  im.up_ = opt.up == 'y' ? 1 : 2;
  // Y up: rotate +90 deg about X, so file +Y becomes world +Z (and file +Z becomes -Y).
  if (im.up_ == 1)
    im.to_z_up_ = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));

  // Resolve the mapping's joint names.
  const std::string map_desc = "mapping '" + im.map_.name + "' (" + im.map_.source + ")";
  for (int b = 0; b < kBoneCount; ++b) {
    const BvhBoneMap& bm = im.map_.bones[b];
    const std::string* names[3] = {&bm.proximal, &bm.distal, &bm.orient};
    const char* roles[3] = {"proximal", "distal", "orient"};
    for (int r = 0; r < 3; ++r) {
      const std::string& n = r == 2 && bm.orient.empty() ? bm.proximal : *names[r];
      const int idx = skel.find(n);
      if (idx < 0)
        return Error{"joint '" + n + "' (" + roles[r] + " of bone " + std::string(kBoneNames[b]) +
                         " in " + map_desc + ") is not in the skeleton",
                     clip.source,
                     {},
                     {}};
      im.nodes_[b][r] = idx;
    }
    im.aim_[b] = bm.aim;
  }

  // Rest pose: all channels zero.
  std::vector<Pose> rest;
  bvh_forward_kinematics(clip, -1, rest);
  double lo = 1e300, hi = -1e300;
  for (const Pose& p : rest) {
    lo = std::min(lo, p.position[im.up_]);
    hi = std::max(hi, p.position[im.up_]);
  }
  const double height_units = hi - lo;
  if (!(height_units > 0.0))
    return Error{"the skeleton has no height along the up axis (" + std::string(1, opt.up) +
                     "); wrong --up?",
                 clip.source,
                 {},
                 {}};

  // Scale: given, or the common unit that makes the rest skeleton an adult's height.
  if (opt.scale) {
    if (!(*opt.scale > 0.0) || !std::isfinite(*opt.scale))
      return Error{"scale must be a positive number", clip.source, {}, {}};
    im.scale_ = *opt.scale;
    im.scale_reason_ = "given";
  } else {
    const Unit* best = nullptr;
    double best_d = 1e300;
    for (const Unit& u : kUnits) {
      const double h = height_units * u.metres;
      const double d = std::abs(std::log(h / kTypicalHeight));
      if (h >= 1.0 && h <= 2.3 && d < best_d) {
        best = &u;
        best_d = d;
      }
    }
    if (best) {
      im.scale_ = best->metres;
      im.scale_reason_ = std::string("auto: ") + best->name + ", rest height " +
                         std::to_string(height_units) + " units";
    } else {
      im.scale_ = kTypicalHeight / height_units;
      im.scale_reason_ = "auto: no common unit fits, scaled to 1.7 m standing height";
    }
  }

  // Rest bone frames: +Y proximal->distal, +Z the anterior axis (feet: up), made orthogonal.
  const Eigen::Vector3d anterior = axis_vector(im.map_.anterior);
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[im.up_] = 1.0;
  if (std::abs(anterior.dot(up)) > 0.5)
    return Error{
        "mapping's anterior axis " + im.map_.anterior + " is the up axis", clip.source, {}, {}};
  std::array<Eigen::Matrix3d, kBoneCount> rest_frames;
  for (int b = 0; b < kBoneCount; ++b) {
    const auto [p, d, o] = im.nodes_[b];
    const Eigen::Vector3d v = rest[d].position - rest[p].position;
    if (v.norm() < 1e-9)
      return Error{"bone " + std::string(kBoneNames[b]) + ": joints '" + skel.joints[p].name +
                       "' and '" + skel.joints[d].name + "' coincide in the rest pose",
                   clip.source,
                   {},
                   skel.joints[d].line};
    const Eigen::Vector3d y = v.normalized();
    const Eigen::Vector3d a = is_foot(static_cast<Bone>(b)) ? up : anterior;
    Eigen::Vector3d z = a - a.dot(y) * y;
    if (z.norm() < 1e-3)
      return Error{
          "bone " + std::string(kBoneNames[b]) + " points along its anterior axis in the rest pose",
          clip.source,
          {},
          skel.joints[d].line};
    z.normalize();
    rest_frames[b].col(0) = y.cross(z);
    rest_frames[b].col(1) = y;
    rest_frames[b].col(2) = z;
    im.align_[b] =
        (rest[o].orientation.conjugate() * Eigen::Quaterniond(rest_frames[b])).normalized();
  }

  // The subject's rig: default_rig() with this skeleton's proportions.
  const RigConfig def = default_rig();
  im.rig_ = def;
  const std::string stem = std::filesystem::path(clip.source).stem().string();
  im.rig_.name = "bvh:" + stem;
  im.rig_.subject = stem;
  im.rig_.height = height_units * im.scale_;
  im.rig_.source = "imported from " + clip.source;
  im.rig_.object.reset();
  const double body_ratio = im.rig_.height / def.height;
  for (int b = 0; b < kBoneCount; ++b) {
    const auto [p, d, o] = im.nodes_[b];
    BoneSpec& bs = im.rig_.bones[b];
    const BoneSpec& db = def.bones[b];
    bs.length = (rest[d].position - rest[p].position).norm() * im.scale_;
    bs.radius = db.radius * body_ratio;
    // Keep the sensor at the same relative place on the (resized) bone.
    if (db.length > 0) bs.sensor_in_bone.position.y() *= bs.length / db.length;
    bs.sensor_in_bone.position.x() *= body_ratio;
    bs.sensor_in_bone.position.z() *= body_ratio;
  }
  {
    const int t = static_cast<int>(Bone::torso);
    const Eigen::Vector3d pelvis = rest[im.nodes_[t][0]].position;
    const Eigen::Vector3d lateral = rest_frames[t].col(0), axis = rest_frames[t].col(1);
    auto node_pos = [&](Bone b) { return rest[im.nodes_[static_cast<int>(b)][0]].position; };
    double sw = 0, sd = 0, hw = 0;
    for (Bone b : {Bone::left_upper_arm, Bone::right_upper_arm}) {
      const Eigen::Vector3d v = node_pos(b) - pelvis;
      sw += std::abs(v.dot(lateral)) / 2;
      sd += (im.rig_.bones[t].length / im.scale_ - v.dot(axis)) / 2;
    }
    for (Bone b : {Bone::left_thigh, Bone::right_thigh})
      hw += std::abs((node_pos(b) - pelvis).dot(lateral)) / 2;
    im.rig_.skeleton.shoulder_half_width = sw * im.scale_;
    im.rig_.skeleton.shoulder_drop = sd * im.scale_;
    im.rig_.skeleton.hip_half_width = hw * im.scale_;
  }

  // A leading rest/T-pose frame (common in CMU conversions) jumps to the motion: drop it.
  std::vector<Pose> scratch;
  if (!opt.keep_first && clip.frame_count >= 3) {
    std::array<Pose, kBoneCount> f0, f1, f2;
    im.bone_poses(0, f0, scratch);
    im.bone_poses(1, f1, scratch);
    im.bone_poses(2, f2, scratch);
    const double s01 = max_angle_step(f0, f1), s12 = max_angle_step(f1, f2);
    if (s01 > 30.0 * M_PI / 180.0 && s01 > 3.0 * s12) im.first_frame_ = 1;
  }

  // Floor: where the feet rest. A foot is planted in a frame when all its nodes (ankle, toes,
  // toe tip) move slower than 0.15 m/s over +-2 frames; its foot cylinder (radius r) then
  // touches the floor, so the floor is the median over planted foot-frames of the lowest foot
  // node, minus r. Clips with too few planted frames fall back to the 2nd percentile of the
  // lowest foot node over all frames (minus r). On the CMU clips this lands within ~2 cm of
  // the file's own y = 0 (tests/replay/test_bvh_cmu.cpp).
  if (opt.floor) {
    im.floor_ = *opt.floor;
    im.floor_reason_ = "given";
  } else {
    const int first = im.first_frame_, n_frames = clip.frame_count - first;
    std::array<std::vector<int>, 2> foot_nodes;
    for (int side = 0; side < 2; ++side) {
      const Bone fb = side == 0 ? Bone::left_foot : Bone::right_foot;
      std::vector<int> todo = {im.nodes_[static_cast<int>(fb)][0]};
      while (!todo.empty()) {
        const int n = todo.back();
        todo.pop_back();
        foot_nodes[side].push_back(n);
        for (int c : skel.joints[n].children) todo.push_back(c);
      }
    }
    // Per frame and foot: node positions (file units) and the lowest node's height.
    std::array<std::vector<Eigen::Vector3d>, 2> pos;
    std::array<std::vector<double>, 2> low;
    for (int f = first; f < clip.frame_count; ++f) {
      bvh_forward_kinematics(clip, f, scratch);
      for (int side = 0; side < 2; ++side) {
        double l = 1e300;
        for (int n : foot_nodes[side]) {
          pos[side].push_back(scratch[n].position);
          l = std::min(l, scratch[n].position[im.up_]);
        }
        low[side].push_back(l);
      }
    }
    const double max_move = 0.15 * 4 * clip.frame_time / im.scale_;  // units over 4 frames
    std::vector<double> planted, all;
    for (int side = 0; side < 2; ++side) {
      const size_t k = foot_nodes[side].size();
      for (int i = 0; i < n_frames; ++i) {
        all.push_back(low[side][i]);
        if (i < 2 || i + 2 >= n_frames) continue;
        bool still = true;
        for (size_t j = 0; j < k && still; ++j)
          still = (pos[side][(i + 2) * k + j] - pos[side][(i - 2) * k + j]).norm() < max_move;
        if (still) planted.push_back(low[side][i]);
      }
    }
    const double foot_r = im.rig_.bone(Bone::left_foot).radius / im.scale_;  // units
    std::vector<double>& use = planted.size() >= all.size() / 20 + 1 ? planted : all;
    const size_t k = &use == &planted ? use.size() / 2 : use.size() * 2 / 100;
    std::nth_element(use.begin(), use.begin() + static_cast<long>(k), use.end());
    im.floor_ = use[k] - foot_r;
    im.floor_reason_ = &use == &planted
                           ? "auto: " + std::to_string(planted.size()) + " planted foot-frames"
                           : "auto: few planted foot-frames, 2nd percentile of the lowest foot";
  }
  return im;
}

Pose BvhImporter::to_world(const Pose& file_pose) const {
  Pose w;
  w.position = to_z_up_ * (file_pose.position * scale_);
  w.position.z() -= floor_ * scale_;
  w.orientation = (to_z_up_ * file_pose.orientation).normalized();
  return w;
}

Pose BvhImporter::to_file(const Pose& world_pose) const {
  Eigen::Vector3d p = world_pose.position;
  p.z() += floor_ * scale_;
  const Eigen::Quaterniond from_z_up = to_z_up_.conjugate();
  return {from_z_up * p / scale_, (from_z_up * world_pose.orientation).normalized()};
}

void BvhImporter::bone_poses(int frame, std::array<Pose, kBoneCount>& out,
                             std::vector<Pose>& scratch) const {
  bvh_forward_kinematics(*clip_, frame, scratch);
  for (int b = 0; b < kBoneCount; ++b) {
    const auto [p, d, o] = nodes_[b];
    Pose bone;
    bone.position = scratch[p].position;
    // The bone turns with its joint's rotation (a stable anterior axis, never a cross
    // product of moving vectors); aimed bones then swing minimally onto the distal joint.
    bone.orientation = scratch[o].orientation * align_[b];
    if (aim_[b]) {
      const Eigen::Vector3d to = scratch[d].position - scratch[p].position;
      if (to.squaredNorm() > 1e-18) {
        const Eigen::Vector3d y = bone.orientation * Eigen::Vector3d::UnitY();
        bone.orientation = Eigen::Quaterniond::FromTwoVectors(y, to) * bone.orientation;
      }
    }
    out[b] = to_world(bone);
  }
}

void BvhImporter::body_samples(int frame, const std::array<Pose, kBoneCount>& bones,
                               std::vector<SensorSample>& out) const {
  const double t = time_of(frame);
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& bs = rig_.bones[b];
    if (!bs.sensor) continue;
    const Pose sp = sensor_pose_for(bones[b], bs.sensor_in_bone);
    SensorSample s;
    s.sensor_id = *bs.sensor;
    s.frame_no = static_cast<uint64_t>(frame);
    s.device_time = t;
    s.host_time = t;
    s.position = sp.position;
    s.orientation = sp.orientation;
    out.push_back(s);
  }
}

}  // namespace bisector::replay
