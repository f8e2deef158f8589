// The interaction motions: each variant places the object relative to the subject's stance
// and performs the interaction from there with a ScriptBuilder, recording its segment.
#pragma once

#include "builder.h"

#include <bisector/synth/generator.h>

namespace bisector::synth {

/// The state a motion works on (carried across interactions in continuous sessions).
struct MotionCtx {
  ScriptBuilder& b;
  const ObjectModel& obj;
  ClipSpec spec;
  Rng& rng;
  bool held = false;
  Pose obj_world{};                            ///< where the object is (rest) or was
  std::array<std::optional<Pose>, 2> hio{};    ///< hand-in-object of the holding hands
  int carrier = kRight;                        ///< the hand the object moves with
  int dom = kRight;                            ///< dominant hand
  double spin = 0.0;                           ///< object yaw relative to the stance
  double slack = 0.0;                          ///< extra clearance (grows on retries)
};

/// One interaction variant.
struct MotionVariant {
  std::string name;
  InteractionClass cls;
  bool starts_held = false;
  /// Object pose in the stance frame (heading frame where the interaction starts), for
  /// variants that start with the object at rest. Also sets ctx.spin.
  std::function<Pose(MotionCtx&)> placement;
  /// For variants that start holding: puts the object in the hands at the current time.
  std::function<void(MotionCtx&)> setup_held;
  /// Performs the interaction from the stance (records its segment).
  std::function<void(MotionCtx&)> perform;
};

/// The variant `name` for `object`; throws BisectorError if there is none.
const MotionVariant& motion_variant(const std::string& name);

// Building blocks shared by the motions (synth_motion_common.cpp).
/// Surface point hit by a ray from `origin` along `dir` (world), with the outward normal.
std::optional<Grasp> ray_hit(const ObjectModel& m, const Pose& obj, const Eigen::Vector3d& origin,
                             const Eigen::Vector3d& dir, double max_dist = 2.0);
/// Extent of the object's footprint along the stance's forward axis for a relative yaw.
double depth_along(const ObjectModel& m, double spin);
/// An upper-body pose (pelvis lowered, back bent) from which the wrists reach `targets`
/// within `frac` of the arm's reach, keeping the head and torso out of the object where it
/// will be (`object_at`, world).
UpperKey reach_pose(MotionCtx& c, const std::vector<std::pair<int, Pose>>& targets, bool squat,
                    const Pose& object_at, double frac = 0.93);
/// Whether the head and torso of upper pose `k` (current heading and feet) stay out of the
/// object at `object_at` (world); the second form takes them solved (head, torso).
bool head_and_torso_clear(MotionCtx& c, const UpperKey& k, const Pose& object_at);
bool head_and_torso_clear(MotionCtx& c, const std::array<Pose, 2>& head_torso, const Pose& object_at);
/// Both shoulders (world, left then right) of upper pose `k`, from one solve.
std::array<Eigen::Vector3d, 2> shoulders(MotionCtx& c, const UpperKey& k);
/// How far beyond `frac` of the arm's reach from its shoulder (`sh`) the farthest holding
/// hand's wrist is with the object at `obj` (0 or less: all within).
double reach_excess(MotionCtx& c, const std::array<Eigen::Vector3d, 2>& sh, const Pose& obj,
                    const std::array<std::optional<Pose>, 2>& hio, double frac);
/// The outward surface normal at a hand's contact, from its wrist pose (hand_in_object).
Eigen::Vector3d contact_normal(const Pose& wrist, int side);
/// A wrist pose backed off from its grasp `away` m along the surface normal and `up` m up; a
/// hand under a surface backs off towards the body (`fwd`: the body's forward) and down.
Pose backed_off(const Pose& wrist, int side, double away, double up, const Eigen::Vector3d& fwd);
/// The hands' grasp poses (hand-in-object) for a pick, per the spec and the object.
std::array<std::optional<Pose>, 2> grasp_hands(MotionCtx& c, bool two);
/// How far left of the object's origin the hands' grasps are centred, in the stance frame of
/// an object turned by `spin` (0 for grasps symmetric about the origin).
double grasp_centre_left(const std::array<std::optional<Pose>, 2>& hio, double spin);
/// Where a held object goes in front of the body (world pose at the current heading).
Pose carry_front_pose(MotionCtx& c);
/// Puts the object in the hands at `obj` at the current time, as the first object phase.
void start_held(MotionCtx& c, const Pose& obj, const std::array<std::optional<Pose>, 2>& hio);
/// Adds an attached phase (the object moves with the carrier; other holding hands stay on it).
void attach(MotionCtx& c, const std::array<std::optional<Pose>, 2>& hio,
            ObjectState state = ObjectState::held);
/// Adds a rest phase where the object was left.
void release(MotionCtx& c);
/// Raises the free hands of `k` (not in `targets`, no wrist target) so that, hanging from a
/// low shoulder, they stay above the floor.
void keep_free_hands_up(MotionCtx& c, UpperKey& k, const std::vector<std::pair<int, Pose>>& targets);
/// `from` with its pelvis, spine and head a fraction `t` of the way to `to` (hands of `from`).
UpperKey blend_body(const UpperKey& from, const UpperKey& to, double t);
/// From a pose bent over the object with the hands just off it: half way up with the hands
/// drawn back, then standing with them free.
void stand_up(MotionCtx& c);
/// Reaches, grasps and lifts the resting object to the front carry pose.
void do_pick(MotionCtx& c, bool two, bool lift_to_carry = true);
/// The same with the hands' grasps given, lifting to `carry` (nullptr: stays where grasped).
void do_pick_with(MotionCtx& c, const std::array<std::optional<Pose>, 2>& hio, Pose (*carry)(MotionCtx&));
/// A bin carried at the side like a toolbox (the one-handed carry of CMU 143_10): the dominant
/// hand on the rim of the wall nearest the body, from above, fingers forward, the object
/// hanging outside it. Hand-in-object of that grasp, for an object at spin 0 on the dominant side.
std::array<std::optional<Pose>, 2> side_carry_hands(MotionCtx& c);
/// Where the side-carried object's origin goes sideways from the stance's axis (signed, +left).
double side_carry_offset(MotionCtx& c);
/// Where it hangs: beside the dominant thigh, as low as the arm hanging almost straight holds it.
Pose carry_side_pose(MotionCtx& c);
/// Lowers the held object to `target` (world), lets go and stands up.
void do_place(MotionCtx& c, const Pose& target);
/// Object pose of the stance frame at forward distance `fwd`, side offset, height, yaw.
Pose stance_object(double fwd, double left, double z, double yaw);
/// The broom with its stick end at `end` and its head towards `toward` (its +X), level
/// across (its +Y horizontal).
Pose broom_along(const Eigen::Vector3d& end, const Eigen::Vector3d& toward);
double body_radius(const RigConfig& rig);

}  // namespace bisector::synth
