// Building blocks of the motions: ray casts onto objects, reach poses, grasping, carrying,
// picking up and putting down.
#include "motion.h"

#include <bisector/result.h>

#include <algorithm>
#include <tuple>

namespace bisector::synth {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

std::optional<Grasp> ray_hit(const ObjectModel& m, const Pose& obj, const Vector3d& origin,
                             const Vector3d& dir_w, double max_dist) {
  const Pose inv = obj.inverse();
  const Vector3d o = inv.apply(origin), d = (inv.orientation * dir_w).normalized();
  double t = 0;
  while (t < max_dist) {
    const Vector3d p = o + d * t;
    const double s = object_sdf(m, p);
    if (s < 0.001) {
      const double e = 1e-4;
      Vector3d n(object_sdf(m, p + Vector3d(e, 0, 0)) - object_sdf(m, p - Vector3d(e, 0, 0)),
                 object_sdf(m, p + Vector3d(0, e, 0)) - object_sdf(m, p - Vector3d(0, e, 0)),
                 object_sdf(m, p + Vector3d(0, 0, e)) - object_sdf(m, p - Vector3d(0, 0, e)));
      if (n.norm() < 1e-12) n = -d;
      Grasp g;
      g.point = p;
      g.normal = n.normalized();
      return g;
    }
    t += std::max(s, 0.002);
  }
  return std::nullopt;
}

double depth_along(const ObjectModel& m, double spin) {
  return std::abs(std::cos(spin)) * m.half_extent.x() + std::abs(std::sin(spin)) * m.half_extent.y();
}

double body_radius(const RigConfig& rig) { return rig.bone(Bone::torso).radius; }

Pose stance_object(double fwd, double left, double z, double yaw) {
  return {Vector3d(fwd, left, z), Quaterniond(AngleAxisd(yaw, Vector3d::UnitZ()))};
}

Pose broom_along(const Vector3d& end, const Vector3d& toward) {
  const Vector3d x = (toward - end).normalized();
  const Vector3d y = Vector3d::UnitZ().cross(x).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  Pose obj{Vector3d::Zero(), Quaterniond(r)};
  obj.position = end - obj.orientation * Vector3d(-0.66, 0, 0.035);  // the stick's end
  return obj;
}

bool head_and_torso_clear(MotionCtx& c, const UpperKey& k, const Pose& object_at) {
  return head_and_torso_clear(c, c.b.head_and_torso(k), object_at);
}

bool head_and_torso_clear(MotionCtx& c, const std::array<Pose, 2>& ht, const Pose& object_at) {
  FrameTruth f;
  f.bones[static_cast<int>(Bone::head)] = ht[0];
  f.bones[static_cast<int>(Bone::torso)] = ht[1];
  f.object = object_at;
  return bone_penetration(c.b.rig(), c.obj, f, Bone::head) < 0.005 &&
         bone_penetration(c.b.rig(), c.obj, f, Bone::torso) < 0.005;
}

UpperKey reach_pose(MotionCtx& c, const std::vector<std::pair<int, Pose>>& targets, bool squat,
                    const Pose& object_at, double frac) {
  ScriptBuilder& b = c.b;
  const double stand = b.stand_height(), ankle = b.ankle_z();
  const double leg = b.rig().bone(Bone::left_thigh).length + b.rig().bone(Bone::left_shin).length;
  const double reach = b.arm_reach();
  UpperKey best = b.standing();
  best.hand = b.pose().hand;
  double best_excess = 1e9;
  // The least effort that brings every wrist target within `frac` of the arm's reach: first
  // the plain bend (or squat) deepened step by step; if that is not enough, with more effort
  // (`e`): a bend with the knees giving and the hips less far back, a squat leaning further
  // forward over the knees.
  for (int ie = 0; ie <= 4; ++ie) {
    const double e = ie / 4.0;
    for (int i = 0; i <= 40; ++i) {
      const double q = i / 40.0;
      UpperKey k = best;
      if (squat) {
        k.pelvis = Vector3d(-0.10 * q + 0.10 * e * q, 0, stand - 0.02 - q * (stand - ankle - 0.36 * leg));
        k.spine = Vector3d((10 + 45 * q + 25 * e * q) * M_PI / 180, 0, 0);
      } else {
        const double bend = 115 * q * M_PI / 180;
        k.pelvis = Vector3d(-0.14 * std::sin(bend) * (1 - 0.5 * e), 0, stand - 0.02 - 0.10 * q - 0.22 * leg * e * q);
        k.spine = Vector3d(bend, 0, 0);
      }
      k.head = 0.15 + 0.35 * q;
      const auto ht = b.head_and_torso(k);  // one solve for the shoulders and the check
      double excess = 0;
      for (const auto& [side, w] : targets)
        excess = std::max(excess, (w.position - b.shoulder_of(ht[1], side)).norm() - frac * reach);
      if (!head_and_torso_clear(c, ht, object_at)) continue;  // bent over onto the object
      if (excess <= 0) return k;
      if (excess < best_excess) {
        best_excess = excess;
        best = k;
      }
    }
  }
  return best;
}

std::array<std::optional<Pose>, 2> grasp_hands(MotionCtx& c, bool two) {
  std::array<std::optional<Pose>, 2> hio;
  // A gun not being aimed is held by one hand from above (it lies on its side at rest).
  if (c.obj.lift && c.spec.variant != "aim") {
    hio[c.dom] = hand_in_object(*c.obj.lift, c.dom, c.b.rig());
    return hio;
  }
  two = (two && !c.obj.one_handed_only) || c.obj.two_handed_only;
  const bool lefty = c.spec.subject.left_handed;
  // The grasps turn with the object only by a turn that maps it onto itself (any angle for
  // round objects, a half turn for two-fold ones): an object without symmetry (broom, guns)
  // lies the way its grasps were designed for, and turning them would take them off it.
  const double turn = c.obj.symmetry == 1 ? 0.0 : c.spin;
  for (int side = 0; side < 2; ++side) {
    if (!two && side != c.dom) continue;
    hio[side] = hand_in_object(grasp_for(c.obj, two, side, lefty, turn), side, c.b.rig());
  }
  return hio;
}

std::array<Vector3d, 2> shoulders(MotionCtx& c, const UpperKey& k) {
  const Pose torso = c.b.head_and_torso(k)[1];
  return {c.b.shoulder_of(torso, kLeft), c.b.shoulder_of(torso, kRight)};
}

double reach_excess(MotionCtx& c, const std::array<Vector3d, 2>& sh, const Pose& obj,
                    const std::array<std::optional<Pose>, 2>& hio, double frac) {
  double excess = 0;
  for (int s = 0; s < 2; ++s)
    if (hio[s]) excess = std::max(excess, ((obj * *hio[s]).position - sh[s]).norm() - frac * c.b.arm_reach());
  return excess;
}

double grasp_centre_left(const std::array<std::optional<Pose>, 2>& hio, double spin) {
  double sum = 0;
  int n = 0;
  for (const auto& h : hio)
    if (h) {
      sum += (AngleAxisd(spin, Vector3d::UnitZ()) * h->position).y();
      ++n;
    }
  return n ? sum / n : 0.0;
}

namespace {
// The first candidate object pose (heights `iz` outer, forward steps `ix` inner) whose holding
// wrists are all within `frac` of the arm's reach from `sh`; if none is, the closest one.
template <class Candidate>
Pose first_within_reach(MotionCtx& c, const std::array<Vector3d, 2>& sh, int nz, int nx, double frac,
                        Candidate&& candidate) {
  Pose best;
  double best_excess = 1e9;
  for (int iz = 0; iz <= nz; ++iz)
    for (int ix = 0; ix <= nx; ++ix) {
      const std::optional<Pose> obj = candidate(iz, ix);
      if (!obj) continue;
      const double excess = reach_excess(c, sh, *obj, c.hio, frac);
      if (excess <= 0) return *obj;
      if (excess < best_excess) {
        best_excess = excess;
        best = *obj;
      }
    }
  return best;
}
}  // namespace

Pose carry_front_pose(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const UpperKey st = b.standing();
  const Pose H = b.heading_frame();
  const double depth = depth_along(c.obj, c.spin);
  const auto sh = shoulders(c, st);
  const int n_hands = (c.hio[0] ? 1 : 0) + (c.hio[1] ? 1 : 0);
  // The hands in front of their own shoulders: one hand a little to its side, two hands
  // centred (grasps need not be symmetric about the object's origin: the broom's are not).
  const double side = (n_hands == 2 ? 0.0 : (c.dom == kLeft ? 0.10 : -0.10)) - grasp_centre_left(c.hio, c.spin);
  double gz = 0;
  for (int s = 0; s < 2; ++s)
    if (c.hio[s]) gz = std::max(gz, c.hio[s]->position.z());
  const double fwd0 = body_radius(b.rig()) + 0.06 + depth + c.slack;
  return first_within_reach(c, sh, 12, 4, 0.9, [&](int iz, int ix) -> std::optional<Pose> {
    const double z = st.pelvis.z() + 0.05 + 0.035 * iz - gz;
    if (z < 0.08) return std::nullopt;
    return H * stance_object(fwd0 + 0.03 * ix, side, z, c.spin);
  });
}

void start_held(MotionCtx& c, const Pose& obj, const std::array<std::optional<Pose>, 2>& hio) {
  c.hio = hio;
  c.held = true;
  c.carrier = hio[c.dom] ? c.dom : 1 - c.dom;
  c.b.object_to(obj, hio);
  c.b.mark();
  ObjectPhase p;
  p.mode = ObjectPhase::Mode::attached;
  p.bone = hand_bone(c.carrier);
  p.offset_given = true;
  p.object_in_bone = hio[c.carrier]->inverse();
  for (int s = 0; s < 2; ++s) {
    if (!hio[s]) continue;
    p.holders |= holder_bit(hand_bone(s));
    if (s != c.carrier) {
      p.hand_on[s] = true;
      p.hand_in_object[s] = *hio[s];
    }
  }
  p.state = ObjectState::held;
  c.b.add_phase(p);
  c.obj_world = obj;
}

void attach(MotionCtx& c, const std::array<std::optional<Pose>, 2>& hio, ObjectState state) {
  c.hio = hio;
  c.held = true;
  c.carrier = hio[c.dom] ? c.dom : 1 - c.dom;
  ObjectPhase p;
  p.mode = ObjectPhase::Mode::attached;
  p.bone = hand_bone(c.carrier);
  p.carrier_grasp = hio[c.carrier];
  for (int s = 0; s < 2; ++s) {
    if (!hio[s]) continue;
    p.holders |= holder_bit(hand_bone(s));
    if (s != c.carrier) {
      p.hand_on[s] = true;
      p.hand_in_object[s] = *hio[s];
    }
  }
  p.state = state;
  c.b.add_phase(p);
}

void release(MotionCtx& c) {
  ObjectPhase p;
  p.mode = ObjectPhase::Mode::rest;
  p.rest_from_previous = true;
  c.b.add_phase(p);
  c.held = false;
  c.hio = {};
}

Vector3d contact_normal(const Pose& wrist, int side) {
  const Vector3d x = wrist.orientation * Vector3d::UnitX();
  return side == kRight ? x : Vector3d(-x);  // hand_in_object: the palm faces the surface
}

Pose backed_off(const Pose& wrist, int side, double away, double up, const Vector3d& fwd) {
  const Vector3d n = contact_normal(wrist, side);
  if (n.z() < -0.5) return {wrist.position - fwd * (away + 0.08) - Vector3d(0, 0, 0.04), wrist.orientation};
  return {wrist.position + n * away + Vector3d(0, 0, up), wrist.orientation};
}

void keep_free_hands_up(MotionCtx& c, UpperKey& k, const std::vector<std::pair<int, Pose>>& targets) {
  ScriptBuilder& b = c.b;
  const double knee = b.rig().bone(Bone::left_shin).length + b.ankle_z();
  const double reach = b.arm_reach();
  for (int s = 0; s < 2; ++s) {
    const bool targeted = std::any_of(targets.begin(), targets.end(), [s](const auto& t) { return t.first == s; });
    if (k.hand[s].w > 0 || targeted) continue;
    // Hanging from a shoulder lower than the arm is long, the hand would go through the floor
    // (or onto the object below the shoulders): it rests back by the knee instead.
    const double drop = b.shoulder(k, s).z() - knee - 0.10;
    if (drop >= 0.965 * reach) continue;
    const double sign = s == kLeft ? 1.0 : -1.0;
    k.hand[s].free = Vector3d(-0.30, sign * 0.06, -std::max(drop, 0.05));
  }
}

UpperKey blend_body(const UpperKey& from, const UpperKey& to, double t) {
  UpperKey k = from;
  k.pelvis = (1 - t) * from.pelvis + t * to.pelvis;
  k.spine = (1 - t) * from.spine + t * to.spine;
  k.head = (1 - t) * from.head + t * to.head;
  return k;
}

void stand_up(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  // Half way up with the hands still drawn back towards the body: letting them fall free at
  // once from a body bent over the object would swing them through it.
  UpperKey st = b.standing();
  UpperKey half = blend_body(b.pose(), st, 0.5);
  for (int s = 0; s < 2; ++s)
    if (half.hand[s].w > 0) {
      half.hand[s].pos.x() -= 0.12;
      half.hand[s].pos.z() += 0.05;
    }
  b.pose() = half;
  b.key(0.35);
  st.hand = b.pose().hand;
  for (int s = 0; s < 2; ++s) st.hand[s].w = 0;
  b.pose() = st;
  b.key(0.5);
}

std::array<std::optional<Pose>, 2> side_carry_hands(MotionCtx& c) {
  // The rim of the wall nearest the body: a ray straight down just inside the object's
  // footprint on the body's side finds it (the wall's top for a bin, the rim's torus for a tub).
  const double s = c.dom == kLeft ? 1.0 : -1.0;
  const Vector3d he = c.obj.half_extent;
  const Vector3d from(0.0, -s * (he.y() - 0.006), he.z() + 0.1);
  auto hit = ray_hit(c.obj, Pose{}, from, -Vector3d::UnitZ(), he.z() + 0.2);
  if (!hit) throw BisectorError("synthetic side carry: no rim under the hand on " + c.obj.name);
  hit->fingers = Vector3d::UnitX();
  std::array<std::optional<Pose>, 2> hio;
  hio[c.dom] = hand_in_object(*hit, c.dom, c.b.rig());
  return hio;
}

double side_carry_offset(MotionCtx& c) {
  const RigConfig& rig = c.b.rig();
  const double s = c.dom == kLeft ? 1.0 : -1.0;
  // The near wall a hand's width outside the thigh; the object's origin half its width further.
  const double inner = rig.skeleton.hip_half_width + rig.bone(Bone::left_thigh).radius + 0.05 + c.slack;
  return s * (inner + c.obj.half_extent.y());
}

Pose carry_side_pose(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const UpperKey st = b.standing();
  const Pose H = b.heading_frame();
  const auto sh = shoulders(c, st);
  const double side = side_carry_offset(c);
  // Lowest first: the first height the hand reaches is the arm hanging almost straight.
  return first_within_reach(c, sh, 40, 3, 0.97, [&](int iz, int ix) -> std::optional<Pose> {
    return H * stance_object(0.02 + 0.04 * ix, side, 0.05 + 0.02 * iz, 0.0);
  });
}

void do_pick(MotionCtx& c, bool two, bool lift_to_carry) {
  do_pick_with(c, grasp_hands(c, two), lift_to_carry ? carry_front_pose : nullptr);
}

void do_pick_with(MotionCtx& c, const std::array<std::optional<Pose>, 2>& hio, Pose (*carry_pose)(MotionCtx&)) {
  ScriptBuilder& b = c.b;
  std::vector<std::pair<int, Pose>> targets;
  for (int s = 0; s < 2; ++s)
    if (hio[s]) targets.push_back({s, c.obj_world * *hio[s]});
  const bool squat = c.spec.squat;
  UpperKey rp = reach_pose(c, targets, squat, c.obj_world);
  if (squat) b.set_stance(2 * b.rig().skeleton.hip_half_width + 0.16, 0.35, 0.35);
  rp.hand = b.pose().hand;
  keep_free_hands_up(c, rp, targets);
  b.pose() = rp;
  for (const auto& [s, w] : targets) b.hand_to(s, backed_off(w, s, 0.07, 0.06, b.heading_frame().orientation * Vector3d::UnitX()));
  b.key(0.75 * std::sqrt(c.spec.amplitude));
  for (const auto& [s, w] : targets) b.hand_to(s, w);
  b.key(0.3);
  b.hold(0.12);
  attach(c, hio);
  if (!carry_pose) return;
  const Pose carry = carry_pose(c);
  UpperKey st = b.standing();
  st.hand = b.pose().hand;
  b.pose() = st;
  b.object_to(carry, hio);
  b.key(0.85);
  if (squat) b.set_stance(2 * b.rig().skeleton.hip_half_width + 0.02, 0.0, 0.35);
  c.obj_world = carry;
}

void do_place(MotionCtx& c, const Pose& target_in) {
  ScriptBuilder& b = c.b;
  const auto hio = c.hio;
  // Where the body bending over the object on its way down would meet it (the head onto a
  // ball lowered in front), squat instead of bending (or bend instead of squatting), then
  // put it down a little further out.
  const UpperKey from = b.pose();
  const HandKey& ch = from.hand[c.carrier];
  const Pose obj_now = b.heading_frame() * Pose{ch.pos, ch.rot} * hio[c.carrier]->inverse();
  const Vector3d fwd = b.heading_frame().orientation * Vector3d::UnitX();
  auto plan = [&](const Pose& target, bool squat, std::vector<std::pair<int, Pose>>& targets, UpperKey& rp) {
    targets.clear();
    for (int s = 0; s < 2; ++s)
      if (hio[s]) targets.push_back({s, target * *hio[s]});
    rp = reach_pose(c, targets, squat, target);
    // The way down: bending (to rp) while the object goes to 7 cm above its target.
    const Vector3d above = target.position + Vector3d(0, 0, 0.07);
    for (double tau : {0.25, 0.5, 0.75, 1.0}) {
      const Pose o{obj_now.position + tau * (above - obj_now.position),
                   obj_now.orientation.slerp(tau, target.orientation)};
      if (!head_and_torso_clear(c, blend_body(from, rp, tau), o)) return false;
    }
    return true;
  };
  // Tries: as planned, the other posture, then each 5 cm further out; none clear: as planned.
  Pose target = target_in;
  bool squat = c.spec.squat;
  std::vector<std::pair<int, Pose>> targets;
  UpperKey rp;
  if (!plan(target, squat, targets, rp)) {
    const auto first = std::make_tuple(target, squat, targets, rp);
    bool found = false;
    for (int i = 1; i < 6 && !found; ++i) {
      target = target_in;
      target.position += fwd * (0.05 * (i / 2));
      squat = (i % 2 == 0) == c.spec.squat;
      found = plan(target, squat, targets, rp);
    }
    if (!found) std::tie(target, squat, targets, rp) = first;
  }
  if (squat) b.set_stance(2 * b.rig().skeleton.hip_half_width + 0.16, 0.35, 0.35);
  rp.hand = b.pose().hand;
  keep_free_hands_up(c, rp, targets);
  b.pose() = rp;
  Pose above = target;
  above.position.z() += 0.07;
  b.object_to(above, hio);
  b.key(0.8 * std::sqrt(c.spec.amplitude));
  b.object_to(target, hio);
  b.key(0.3);
  b.hold(0.1);
  release(c);
  c.obj_world = target;
  for (const auto& [s, w] : targets) b.hand_to(s, backed_off(w, s, 0.08, 0.05, b.heading_frame().orientation * Vector3d::UnitX()));
  b.key(0.3);
  stand_up(c);
  if (squat) b.set_stance(2 * b.rig().skeleton.hip_half_width + 0.02, 0.0, 0.35);
}

}  // namespace bisector::synth
