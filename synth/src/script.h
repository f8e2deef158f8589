// The motion script of one synthetic clip (key-framed task channels and the object's phases)
// and the solver that turns it into bone poses at any instant (inverse kinematics for arms
// and legs). Private to the generator.
#pragma once

#include "track.h"

#include <bisector/rig.h>
#include <bisector/synth/objects.h>
#include <bisector/synth/subject.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace bisector::synth {

inline constexpr int kLeft = 0, kRight = 1;
inline Bone hand_bone(int side) { return side == kLeft ? Bone::left_hand : Bone::right_hand; }

/// Per hand: where the wrist goes and how the hand is turned. `w` blends between hanging
/// free (`free`: wrist offset from the shoulder, heading axes) and the target (`pos`, `rot`:
/// wrist pose in the heading frame).
struct HandChannels {
  Track<Eigen::Vector3d> free;
  Track<Eigen::Vector3d> pos;
  QuatTrack rot;
  Track<double> w;
};

/// What the object does from `start` until the next phase.
struct ObjectPhase {
  enum class Mode { rest, attached, procedural };
  double start = 0.0;
  Mode mode = Mode::rest;
  Pose rest;                    ///< rest: world pose
  bool rest_from_previous = false;  ///< rest: where the previous phase left it
  Bone bone = Bone::right_hand; ///< attached: the bone it moves rigidly with
  Pose object_in_bone;          ///< attached: computed by finalize() at `start`
  bool offset_given = false;    ///< attached: object_in_bone set by the motion (first phase)
  std::array<bool, 2> hand_on{};          ///< hands kept on the object by IK
  std::array<Pose, 2> hand_in_object{};   ///< their hand poses in object coordinates
  std::optional<Pose> carrier_grasp;      ///< attached: the carrying hand's planned grasp
  double carrier_miss = 0.0;              ///< attached: its distance from it at contact
  std::function<Pose(double t, const Pose& heading)> motion;  ///< procedural: world pose
  ObjectState state = ObjectState::rest;
  HolderMask holders = 0;
};

/// A labelled interval of the script.
struct ScriptSegment {
  double start = 0.0, end = 0.0;
  std::string label, detail;
};

struct Script {
  RigConfig rig;
  Track<Eigen::Vector3d> heading;  ///< world x, y, yaw of the heading frame (floor level)
  Track<Eigen::Vector3d> pelvis;   ///< pelvis in the heading frame: forward, left, height
  Track<Eigen::Vector3d> spine;    ///< torso bend (forward), roll (to the right), twist (left)
  Track<double> head_pitch;        ///< head nod, forward positive
  std::array<HandChannels, 2> hands;
  std::array<Track<Eigen::Vector4d>, 2> feet;  ///< ankle world x, y, z and foot yaw
  std::array<Track<double>, 2> foot_pitch;     ///< toes up positive
  std::vector<ObjectPhase> phases;
  std::vector<ScriptSegment> segments;
  double duration = 0.0;
};

/// The heading frame of a (x, y, yaw) channel value.
Pose heading_pose(const Eigen::Vector3d& h);
/// The hand bone's pose in object coordinates for `g` (palm on the surface point).
Pose hand_in_object(const Grasp& g, int side, const RigConfig& rig);

/// Bone and object poses at time t. `phase` forces which object phase applies (-1: the one
/// in force at t).
FrameTruth solve(const Script& s, double t, int phase = -1);
/// Computes attachment offsets and rest poses that depend on earlier phases.
void finalize(Script& s);

/// Largest penetration (m) of any body cylinder into the object at one frame (0 if none).
double body_penetration(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f,
                        Bone* worst = nullptr);
/// The planner's check: the largest body_penetration over the frames of a grid at `rate`
/// from `t0` to `t1` (s). A plan over kReplanPenetration is tried again with more room.
double script_penetration(const Script& s, const ObjectModel& m, double t0, double t1,
                          double rate = 30.0);
inline constexpr double kReplanPenetration = 0.012;
/// Penetration (m) of bone `b`'s cylinder into the object: sampled on its surface (rings
/// and end caps) and along its axis.
double bone_penetration(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f, Bone b);
/// Distance (m) from the object's surface to the surface of bone `b` (negative: inside).
double bone_object_gap(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f, Bone b);

}  // namespace bisector::synth
