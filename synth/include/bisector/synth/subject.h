// The synthetic subject: a 14-bone body sized from a standing height, and the noise-free
// per-frame ground truth the generator produces (what the sensors then report).
#pragma once

#include <bisector/rig.h>
#include <bisector/sample.h>

#include <array>
#include <cstdint>
#include <string>

namespace bisector::synth {

/// One synthetic subject.
struct SubjectSpec {
  std::string name = "synth-subject";
  double height = 1.75;      ///< m, 1.50..1.95 in the default dataset
  double build = 1.0;        ///< multiplies every bone radius (0.9..1.1): slim to stocky
  bool left_handed = false;  ///< the dominant hand does one-handed grasps and leads
  /// Segment proportions: lengths of the torso, upper arms, forearms, thighs and shins relative
  /// to the height-scaled default rig (1 = the default's). Torso, thighs and shins are then
  /// renormalised together so that the standing height stays `height`: they vary the build's
  /// proportions, not its size. The default dataset draws each from N(1, 0.04) per subject
  /// (adults' segment-length ratios vary by 3-5%; real CMU skeletons, docs/real-motion.md,
  /// differ from the default rig by more in the torso).
  std::array<double, 5> proportions{1.0, 1.0, 1.0, 1.0, 1.0};
  /// Girth of the torso, arms and legs relative to `build` (1 = uniform); N(1, 0.08) per subject.
  std::array<double, 3> girth{1.0, 1.0, 1.0};
};

/// The subject's rig: the default rig (config/rig/default.toml, a 1.75 m subject) with every
/// length, radius, skeleton width and sensor offset scaled by height / 1.75 (radii also by
/// `build`), plus `object` (may be empty). Sensor ids are the default rig's.
RigConfig subject_rig(const SubjectSpec& s, const std::optional<ObjectSpec>& object);

/// Ankle height above the floor when the foot is flat (foot radius plus a 4 mm sole).
double ankle_height(const RigConfig& rig);
/// The standing pelvis height (knees very slightly bent).
double standing_pelvis_height(const RigConfig& rig);

/// Which parts of the body hold the object at one instant (bit i = Bone i).
using HolderMask = uint16_t;
inline constexpr HolderMask holder_bit(Bone b) { return static_cast<HolderMask>(1u << static_cast<int>(b)); }

/// What the object is doing.
enum class ObjectState : uint8_t {
  rest = 0,    ///< resting on its support; does not move
  held = 1,    ///< moves rigidly with the holder bones
  moving = 2,  ///< moves on its own (a kicked ball rolling, a hoop rolling)
};

/// The true state of one frame (before sensor noise).
struct FrameTruth {
  double time = 0.0;
  std::array<Pose, kBoneCount> bones{};
  Pose object;
  ObjectState state = ObjectState::rest;
  HolderMask holders = 0;
  /// m: how far the holding hands are from their planned grasps (a hand kept on the object
  /// whose target is out of the arm's reach; a carrying hand that closed short of its grasp).
  double grip_miss = 0.0;
};

}  // namespace bisector::synth
