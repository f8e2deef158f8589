// Sensor-to-bone calibration from a known standing pose, as a lab does it: the subject stands
// in the N-pose (arms hanging, the frame contract's rest pose) or the T-pose (arms out
// sideways) for a few seconds; every bone's world orientation then follows from the pose and
// the subject's heading, which gives each sensor's orientation offset exactly. Translations
// come from the skeleton placed in that pose: bone lengths and widths from the input rig (or
// fitted, see fit_lengths), the pelvis height from the floor (feet flat: ankle at the foot's
// radius), the pelvis's horizontal position by least squares against the input rig's offsets.
// The object's sensors are calibrated the same way from the object resting at a known pose
// (a marked spot on the floor or table, measured once in the world frame).
#pragma once

#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace bisector::drivers {

enum class CalibrationPose { n_pose, t_pose };

struct CalibrationOptions {
  CalibrationPose pose = CalibrationPose::n_pose;
  /// Also fit torso, upper arm, forearm, thigh and shin lengths (pulled toward the input
  /// rig's); needs sensors placed near the input rig's offsets to mean anything.
  bool fit_lengths = false;
  double length_prior_weight = 1.0;  ///< weight of the input lengths against sensor residuals
  size_t min_samples = 10;           ///< per sensor
  double max_spread = 0.02;          ///< m; a sensor moving more than this is warned about
  /// World-from-object while the object rests at its known pose (object frame: origin at
  /// the base centre, +Z up); if set, the object sensors are calibrated too.
  std::optional<Pose> object_pose;
  bool object_only = false;  ///< calibrate the object sensors only (no subject in the pose)
};

struct SensorCalibration {
  uint16_t sensor = 0;
  Bone bone = Bone::head;
  Pose sensor_in_bone;  ///< bone-from-sensor
  size_t samples = 0;
  double spread = 0.0;  ///< m, RMS distance of the readings from their mean
};

struct ObjectSensorCalibration {
  uint16_t sensor = 0;
  Pose sensor_in_object;  ///< object-from-sensor
  size_t samples = 0;
  double spread = 0.0;  ///< m, RMS distance of the readings from their mean
};

struct CalibrationResult {
  RigConfig rig;  ///< the input rig with offsets (and lengths) replaced
  std::vector<SensorCalibration> sensors;
  std::vector<ObjectSensorCalibration> object_sensors;  ///< with CalibrationOptions::object_pose
  Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();     ///< where the torso origin was, world
  double heading = 0.0;                                 ///< rad, about +Z; 0 faces +Y
  std::vector<std::string> warnings;
};

/// Calibrates the body sensors of `rig` from samples recorded in the known pose, and its
/// object sensors if `opts.object_pose` is set (else they are left as they are). Errors name
/// the sensor that is missing or has too few good samples, or a rig without an object.
Result<CalibrationResult> calibrate_rig(const std::vector<SensorSample>& samples,
                                        const RigConfig& rig, const CalibrationOptions& opts);

/// World pose of the object resting upright with its base centre at `at` (m), turned `yaw`
/// (rad) about +Z: what `bisector calibrate --object-pose x,y,z,yaw_deg` describes.
Pose object_rest_pose(const Eigen::Vector3d& at, double yaw);

/// World poses of the 14 bones of `rig`'s subject standing in `pose`, pelvis (torso origin)
/// at `pelvis`, facing `heading` (0: +Y). Also what the test generator uses.
std::array<Pose, kBoneCount> known_pose_bones(const RigConfig& rig, CalibrationPose pose,
                                              const Eigen::Vector3d& pelvis, double heading);

/// The pelvis height at which the feet stand flat on the floor (ankle at the foot radius).
double standing_pelvis_height(const RigConfig& rig);

}  // namespace bisector::drivers
