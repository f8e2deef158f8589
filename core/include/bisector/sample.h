// The sample and frame types every stage shares, and the frame contract they obey.
//
// Frame contract (written once, here):
//  - Lengths are metres, angles radians, times seconds.
//  - `device_time` is the tracker's own clock (seconds since its last clock reset, or since
//    the start of the recording for replayed and synthetic data); `host_time` is the host's
//    steady clock, re-based so that replayed sessions keep their recorded host times: every
//    stage runs on host_time, so replayed time is recording time.
//  - Quaternions are Eigen::Quaterniond, stored and serialised in the order w, x, y, z,
//    unit length.
//  - A pose is world-from-local: `world_point = orientation * local_point + position`.
//    A SensorSample's pose is world-from-sensor; a RigFrame's bone pose world-from-bone.
//  - World: right-handed, +Z up, floor at z = 0.
//  - Bone frames: origin at the proximal joint (for the torso the pelvis, for the head the
//    neck), local +Y along the bone from proximal to distal end (torso: pelvis to neck; head:
//    neck to crown; foot: ankle to toes), local +Z anterior in the rest pose (standing,
//    arms hanging; for the foot, dorsal/up), +X = Y x Z. Each bone is a cylinder of the rig's
//    radius about local +Y from y = 0 to y = length.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace bisector {

/// A rigid transform, world-from-local.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return orientation * p + position; }
  Pose operator*(const Pose& rhs) const {
    return {orientation * rhs.position + position, (orientation * rhs.orientation).normalized()};
  }
  Pose inverse() const {
    const Eigen::Quaterniond qi = orientation.conjugate();
    return {-(qi * position), qi};
  }
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = orientation.toRotationMatrix();
    t.translation() = position;
    return t;
  }
  bool finite() const {
    return position.allFinite() && orientation.coeffs().allFinite();
  }
};

/// The fourteen rigid bones of the body model, in a fixed order used for every array.
enum class Bone : uint8_t {
  head = 0,
  torso,
  left_upper_arm,
  left_forearm,
  left_hand,
  right_upper_arm,
  right_forearm,
  right_hand,
  left_thigh,
  left_shin,
  left_foot,
  right_thigh,
  right_shin,
  right_foot,
};
inline constexpr int kBoneCount = 14;
inline constexpr std::array<std::string_view, kBoneCount> kBoneNames = {
    "head",        "torso",      "left_upper_arm", "left_forearm",    "left_hand",
    "right_upper_arm", "right_forearm", "right_hand", "left_thigh", "left_shin",
    "left_foot",   "right_thigh", "right_shin",    "right_foot"};
inline std::string_view bone_name(Bone b) { return kBoneNames[static_cast<int>(b)]; }
/// The bone named `name` (as in kBoneNames), or nullopt.
std::optional<Bone> bone_from_name(std::string_view name);
/// The mirror image bone (left <-> right; head and torso map to themselves).
Bone mirror_bone(Bone b);

/// What a tracker says about one sensor's reading.
enum class SensorStatus : uint8_t {
  ok = 0,
  missing = 1,       ///< no reading this frame (dropout); pose is not meaningful
  out_of_range = 2,  ///< outside the tracker's motion box; pose unreliable
  distorted = 3,     ///< field distortion flagged by the device; pose degraded
  invalid = 4,       ///< rejected (NaN, non-unit quaternion, parse error)
};
std::string_view status_name(SensorStatus s);
/// The worse of two readings' statuses: ok < distorted < out_of_range < invalid < missing.
SensorStatus worse_status(SensorStatus a, SensorStatus b);

/// One six-DoF reading of one sensor at one instant.
struct SensorSample {
  uint16_t sensor_id = 0;     ///< rig-wide sensor id (see the rig config)
  SensorStatus status = SensorStatus::ok;
  float quality = 1.0f;       ///< 0..1, device-specific confidence (1 if none is reported)
  uint64_t frame_no = 0;      ///< device frame counter; samples of one device frame share it
  double device_time = 0.0;   ///< s, device clock
  double host_time = 0.0;     ///< s, host clock (recording time in replay)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();                  ///< m, world
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();     ///< world-from-sensor
};

/// All bone poses and the object pose at one instant, after calibration.
struct RigFrame {
  double time = 0.0;       ///< s, host clock of the device frame
  uint64_t frame_no = 0;
  std::array<Pose, kBoneCount> bones{};
  std::array<bool, kBoneCount> bone_valid{};
  Pose object{};
  bool object_valid = false;
  /// Per part (the 14 bones in Bone order, then the object): what its sensor reported this
  /// frame, the object's the worst of its sensors (see worse_status); `missing` when no reading
  /// came. A valid part whose status is neither ok nor distorted holds its last pose.
  std::array<SensorStatus, kBoneCount + 1> part_status{};

  bool body_valid() const {
    for (bool v : bone_valid)
      if (!v) return false;
    return true;
  }
  const Pose& bone(Bone b) const { return bones[static_cast<int>(b)]; }
  Pose& bone(Bone b) { return bones[static_cast<int>(b)]; }
};

}  // namespace bisector
