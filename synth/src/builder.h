// Builds a motion script step by step: key poses of the upper body, footsteps of walks, the
// object's phases and the labelled segments. Motions (synth_motion_*.cpp) are written with it.
#pragma once

#include "rng.h"
#include "script.h"

#include <bisector/synth/generator.h>

namespace bisector::synth {

/// An angle wrapped to [-pi, pi].
inline double wrap_pi(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a < -M_PI) a += 2 * M_PI;
  return a;
}

/// One hand in a key pose: `free` is the wrist offset from the shoulder (heading axes) used
/// with weight 1 - w; `pos`/`rot` the wrist pose in the heading frame used with weight w.
struct HandKey {
  Eigen::Vector3d free = Eigen::Vector3d::Zero();
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rot = Eigen::Quaterniond::Identity();
  double w = 0.0;
};
/// The upper body (and pelvis) at one key time.
struct UpperKey {
  Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();  ///< forward, left, height
  Eigen::Vector3d spine = Eigen::Vector3d::Zero();   ///< bend, roll, twist
  double head = 0.0;
  std::array<HandKey, 2> hand;
};

/// A stretch of floor a foot must not land on while walking (along the walking line, m from
/// the walk's start) and how high it is.
struct Obstacle {
  double from = 0, to = 0, height = 0;
};

class ScriptBuilder {
 public:
  ScriptBuilder(const RigConfig& rig, const Eigen::Vector3d& heading, double speed);

  const RigConfig& rig() const { return s_.rig; }
  double now() const { return t_; }
  double speed() const { return speed_; }
  /// Seconds of motion at this subject's speed for `nominal` seconds at speed 1.
  double dur(double nominal) const { return nominal / speed_; }

  Eigen::Vector3d heading() const { return heading_; }
  Pose heading_frame() const { return heading_pose(heading_); }
  /// The neutral standing pose: upright, hands hanging free.
  UpperKey standing() const;
  double stand_height() const { return stand_z_; }
  double ankle_z() const { return ankle_z_; }
  /// Shoulder position (world) for an upper pose at the current heading.
  Eigen::Vector3d shoulder(const UpperKey& k, int side) const;
  /// The shoulder of a solved torso pose (world).
  Eigen::Vector3d shoulder_of(const Pose& torso, int side) const;
  /// The head and torso (world) for an upper pose at the current heading and feet.
  std::array<Pose, 2> head_and_torso(const UpperKey& k) const;
  double arm_reach() const;

  /// The pose being edited; key() records it.
  UpperKey& pose() { return cur_; }
  /// Advances time by `nominal` seconds (scaled by speed) and keys the current pose there.
  void key(double nominal);
  /// Keys the current pose at the current time (the start of a movement).
  void mark();
  /// Holds everything still for `nominal` seconds.
  void hold(double nominal) { key(nominal); }

  /// Sets hand `side` to the world wrist pose `wrist` (as a heading-frame target, weight w).
  void hand_to(int side, const Pose& wrist, double w = 1.0);
  void hand_free(int side);
  /// Wrist poses that put `obj_world` where `hand_in_obj` says, for the hands that hold it.
  void object_to(const Pose& obj_world, const std::array<std::optional<Pose>, 2>& hand_in_obj);

  /// Walks (or turns on the spot) to `target` (x, y, yaw) with steps of about `step` m,
  /// lifting the feet over `obstacles`. Returns the times each foot crossed obstacles.
  struct WalkResult {
    double first_lift = -1, last_land = -1;  ///< first/last footfall that crossed an obstacle
  };
  WalkResult walk(const Eigen::Vector3d& target, double step = 0.0,
                  const std::vector<Obstacle>& obstacles = {}, bool swing_arms = true);
  /// Moves both feet to a stance `width` wide (ankle to ankle) turned out by `toe_out` rad,
  /// over `nominal` seconds (no stepping: small shuffles only).
  void set_stance(double width, double toe_out, double nominal);
  /// Keys one foot's world ankle position and yaw at the current time + dt (nominal s).
  void foot_key(int side, const Eigen::Vector4d& v, double dt_nominal = 0.0);
  Eigen::Vector4d foot(int side) const { return foot_[side]; }
  /// Moves the heading frame (and so the body) to `h` over `nominal` seconds, feet untouched.
  void move_heading(const Eigen::Vector3d& h, double nominal);

  void add_phase(ObjectPhase p);
  void segment(const std::string& label, double start, double end, const std::string& detail = "");

  Script finish(double lead_out_nominal);

 private:
  void key_upper_at(double t, const UpperKey& k);
  void key_feet_at(double t);

  Script s_;
  double t_ = 0.0;
  double speed_ = 1.0;
  double stand_z_ = 0.0, ankle_z_ = 0.0;
  Eigen::Vector3d heading_;
  UpperKey cur_;
  std::array<Eigen::Vector4d, 2> foot_;
  std::vector<std::pair<double, UpperKey>> upper_keys_;
};

}  // namespace bisector::synth
