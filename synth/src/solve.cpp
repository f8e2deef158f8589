// The body solver: heading frame -> pelvis and torso -> two-bone IK for legs and arms -> the
// object's pose from its phase (rigid with the carrying bone, at rest, or procedural).
#include "script.h"

#include <bisector/result.h>

namespace bisector::synth {
namespace {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// A bone frame whose +Y is `y` and whose +Z is as close to `z_hint` as possible.
Quaterniond frame_yz(const Vector3d& y, const Vector3d& z_hint) {
  const Vector3d Y = y.normalized();
  Vector3d Z = z_hint - Y * Y.dot(z_hint);
  if (Z.norm() < 1e-9) Z = Y.unitOrthogonal();
  Z.normalize();
  Matrix3d m;
  m.col(0) = Y.cross(Z);
  m.col(1) = Y;
  m.col(2) = Z;
  return Quaterniond(m).normalized();
}

struct Chain {
  Pose upper, lower;
  Vector3d end;
};

// Two-bone IK: root `a` (upper length la), target `t` (lower length lb), the middle joint
// bent towards `pole`. `anterior_sign` says which way the limb's +Z points relative to the
// pole (+1 legs: knee forward = anterior; -1 arms: elbow back, forearm folds forward).
Chain two_bone(const Vector3d& a, const Vector3d& t, double la, double lb, const Vector3d& pole,
               double anterior_sign) {
  Vector3d d = t - a;
  double dist = d.norm();
  const Vector3d dir = dist > 1e-9 ? Vector3d(d / dist) : Vector3d(0, 0, -1);
  dist = std::clamp(dist, std::abs(la - lb) + 1e-4, (la + lb) * 0.99999);
  const double x = (la * la - lb * lb + dist * dist) / (2 * dist);
  const double h = std::sqrt(std::max(0.0, la * la - x * x));
  Vector3d p = pole - dir * dir.dot(pole);
  if (p.norm() < 1e-6) p = dir.unitOrthogonal();
  p.normalize();
  const Vector3d mid = a + dir * x + p * h;
  const Vector3d end = a + dir * dist;
  Chain c;
  c.upper = {a, frame_yz(mid - a, anterior_sign * p)};
  c.lower = {mid, frame_yz(end - mid, anterior_sign * p)};
  c.end = end;
  return c;
}

// Rest orientations in heading axes (x forward, y left, z up).
Quaterniond torso_rest() {
  Matrix3d m;
  m.col(0) = Vector3d(0, 1, 0);  // +X left
  m.col(1) = Vector3d(0, 0, 1);  // +Y up
  m.col(2) = Vector3d(1, 0, 0);  // +Z forward
  return Quaterniond(m);
}
Quaterniond foot_rest() {
  Matrix3d m;
  m.col(0) = Vector3d(0, -1, 0);  // +X right
  m.col(1) = Vector3d(1, 0, 0);   // +Y forward (to the toes)
  m.col(2) = Vector3d(0, 0, 1);   // +Z up (dorsal)
  return Quaterniond(m);
}

int phase_at(const Script& s, double t) {
  int k = -1;
  for (size_t i = 0; i < s.phases.size(); ++i)
    if (s.phases[i].start <= t + 1e-12) k = static_cast<int>(i);
  return std::max(k, 0);
}

}  // namespace

Pose heading_pose(const Vector3d& h) {
  return {Vector3d(h.x(), h.y(), 0.0), Quaterniond(AngleAxisd(h.z(), Vector3d::UnitZ()))};
}

Pose hand_in_object(const Grasp& g, int side, const RigConfig& rig) {
  const BoneSpec& hb = rig.bone(hand_bone(side));
  const Vector3d n = g.normal.normalized();
  Vector3d y = g.fingers - n * n.dot(g.fingers);
  y.normalize();
  // Right hand: palm is -X, so +X points away from the surface; left hand the opposite.
  const Vector3d x = side == kRight ? n : Vector3d(-n);
  Matrix3d m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = x.cross(y);
  const Vector3d origin = g.point + n * (hb.radius + 0.004) - y * (0.45 * hb.length);
  return {origin, Quaterniond(m).normalized()};
}

FrameTruth solve(const Script& s, double t, int phase) {
  const RigConfig& rig = s.rig;
  FrameTruth f;
  f.time = t;
  const Pose H = heading_pose(s.heading.at(t));
  const Vector3d pv = s.pelvis.at(t);
  const Vector3d sp = s.spine.at(t);
  const Vector3d pelvis = H.apply(Vector3d(pv.x(), pv.y(), 0)) + Vector3d(0, 0, pv.z());
  const Quaterniond torso_q =
      (H.orientation * AngleAxisd(sp.z(), Vector3d::UnitZ()) * torso_rest() *
       AngleAxisd(sp.x(), Vector3d::UnitX()) * AngleAxisd(sp.y(), Vector3d::UnitZ()))
          .normalized();
  const Pose torso{pelvis, torso_q};
  f.bones[static_cast<int>(Bone::torso)] = torso;
  const double lt = rig.bone(Bone::torso).length;
  f.bones[static_cast<int>(Bone::head)] = {
      torso.apply(Vector3d(0, lt, 0)),
      (torso_q * AngleAxisd(s.head_pitch.empty() ? 0.0 : s.head_pitch.at(t), Vector3d::UnitX()))
          .normalized()};

  // Legs.
  for (int side = 0; side < 2; ++side) {
    const double sign = side == kLeft ? 1.0 : -1.0;  // torso +X is left
    const Vector3d hip = torso.apply(Vector3d(sign * rig.skeleton.hip_half_width, 0, 0));
    const Eigen::Vector4d ft = s.feet[side].at(t);
    const Quaterniond yaw(AngleAxisd(ft.w(), Vector3d::UnitZ()));
    const Vector3d fwd = yaw * Vector3d::UnitX(), left = yaw * Vector3d::UnitY();
    const Vector3d pole = fwd + sign * 0.15 * left;
    const Bone thigh = side == kLeft ? Bone::left_thigh : Bone::right_thigh;
    const Bone shin = side == kLeft ? Bone::left_shin : Bone::right_shin;
    const Bone foot = side == kLeft ? Bone::left_foot : Bone::right_foot;
    const Chain c = two_bone(hip, ft.head<3>(), rig.bone(thigh).length, rig.bone(shin).length,
                             pole, 1.0);
    f.bones[static_cast<int>(thigh)] = c.upper;
    f.bones[static_cast<int>(shin)] = c.lower;
    const double pitch = s.foot_pitch[side].empty() ? 0.0 : s.foot_pitch[side].at(t);
    f.bones[static_cast<int>(foot)] = {
        c.end, (yaw * foot_rest() * AngleAxisd(pitch, Vector3d::UnitX())).normalized()};
  }

  // Arms, one at a time so a hand carrying the object can place it before the other hand
  // reaches for it.
  const int k = phase >= 0 ? phase : phase_at(s, t);
  const ObjectPhase* ph = s.phases.empty() ? nullptr : &s.phases[k];
  auto solve_arm = [&](int side, const std::optional<Pose>& override_target) {
    const double sign = side == kLeft ? 1.0 : -1.0;
    const Vector3d shoulder = torso.apply(
        Vector3d(sign * rig.skeleton.shoulder_half_width, lt - rig.skeleton.shoulder_drop, 0));
    const HandChannels& hc = s.hands[side];
    const double w = override_target ? 1.0 : (hc.w.empty() ? 0.0 : hc.w.at(t));
    Vector3d target = shoulder + H.orientation * (hc.free.empty() ? Vector3d(0, 0, -0.5) : hc.free.at(t));
    Quaterniond target_q = Quaterniond::Identity();
    if (override_target) {
      target = override_target->position;
      target_q = override_target->orientation;
    } else if (w > 0 && !hc.pos.empty()) {
      target = (1 - w) * target + w * H.apply(hc.pos.at(t));
      target_q = H.orientation * hc.rot.at(t);
    }
    const Vector3d pole = torso_q * Vector3d(sign * 0.5, -0.4, -0.6);
    const Bone ua = side == kLeft ? Bone::left_upper_arm : Bone::right_upper_arm;
    const Bone fa = side == kLeft ? Bone::left_forearm : Bone::right_forearm;
    const Chain c = two_bone(shoulder, target, rig.bone(ua).length, rig.bone(fa).length, pole, -1.0);
    f.bones[static_cast<int>(ua)] = c.upper;
    f.bones[static_cast<int>(fa)] = c.lower;
    f.bones[static_cast<int>(hand_bone(side))] = {
        c.end, w >= 1.0 ? target_q : c.lower.orientation.slerp(w, target_q).normalized()};
  };

  if (!ph) {
    solve_arm(kLeft, std::nullopt);
    solve_arm(kRight, std::nullopt);
    return f;
  }
  auto hand_target = [&](int side) -> std::optional<Pose> {
    if (!ph->hand_on[side]) return std::nullopt;
    return f.object * ph->hand_in_object[side];
  };
  f.state = ph->state;
  f.holders = ph->holders;
  f.grip_miss = ph->carrier_miss;
  switch (ph->mode) {
    case ObjectPhase::Mode::attached: {
      const Bone b = ph->bone;
      const int carrier = b == Bone::left_hand ? kLeft : b == Bone::right_hand ? kRight : -1;
      if (carrier >= 0) {
        solve_arm(carrier, std::nullopt);
        f.object = f.bones[static_cast<int>(b)] * ph->object_in_bone;
        solve_arm(1 - carrier, hand_target(1 - carrier));
      } else {
        f.object = f.bones[static_cast<int>(b)] * ph->object_in_bone;
        solve_arm(kLeft, hand_target(kLeft));
        solve_arm(kRight, hand_target(kRight));
      }
      break;
    }
    case ObjectPhase::Mode::rest:
      f.object = ph->rest;
      solve_arm(kLeft, hand_target(kLeft));
      solve_arm(kRight, hand_target(kRight));
      break;
    case ObjectPhase::Mode::procedural:
      f.object = ph->motion(t, H);
      solve_arm(kLeft, hand_target(kLeft));
      solve_arm(kRight, hand_target(kRight));
      break;
  }
  for (int side = 0; side < 2; ++side)
    if (const auto target = hand_target(side))
      f.grip_miss = std::max(f.grip_miss, (target->position - f.bones[static_cast<int>(hand_bone(side))].position).norm());
  return f;
}

void finalize(Script& s) {
  for (size_t i = 0; i < s.phases.size(); ++i) {
    ObjectPhase& ph = s.phases[i];
    if (i == 0) {
      const bool ok = ph.mode == ObjectPhase::Mode::rest
                          ? !ph.rest_from_previous
                          : ph.mode == ObjectPhase::Mode::attached && ph.offset_given;
      if (!ok)
        throw BisectorError("synthetic script: the first object phase must be a rest pose");
      continue;
    }
    const FrameTruth before = solve(s, ph.start, static_cast<int>(i) - 1);
    if (ph.mode == ObjectPhase::Mode::attached && !ph.offset_given) {
      const Pose& bone = before.bones[static_cast<int>(ph.bone)];
      ph.object_in_bone = bone.inverse() * before.object;
      if (ph.carrier_grasp) ph.carrier_miss = ((before.object * *ph.carrier_grasp).position - bone.position).norm();
    }
    if (ph.mode == ObjectPhase::Mode::rest && ph.rest_from_previous) ph.rest = before.object;
  }
}

namespace {
// Radius of a sphere about the object origin that holds the whole object.
double object_bound(const ObjectModel& m) {
  return std::sqrt(m.half_extent.x() * m.half_extent.x() + m.half_extent.y() * m.half_extent.y() +
                   m.half_extent.z() * m.half_extent.z()) + 0.05;
}
}  // namespace

double bone_object_gap(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f, Bone b) {
  const BoneSpec& spec = rig.bone(b);
  const Pose obj_inv = f.object.inverse();
  const Pose& bp = f.bones[static_cast<int>(b)];
  const int n = std::max(2, static_cast<int>(spec.length / 0.01) + 1);
  double best = 1e9;
  for (int i = 0; i < n; ++i) {
    const Vector3d p = bp.apply(Vector3d(0, spec.length * i / (n - 1), 0));
    best = std::min(best, object_sdf(m, obj_inv.apply(p)) - spec.radius);
  }
  return best;
}

double bone_penetration(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f, Bone b) {
  const BoneSpec& spec = rig.bone(b);
  const Pose& bp = f.bones[static_cast<int>(b)];
  // Object coordinates of the bone frame.
  const Pose in_obj = f.object.inverse() * bp;
  const Vector3d mid = in_obj.apply(Vector3d(0, spec.length / 2, 0));
  const Vector3d c(0, 0, m.half_extent.z() / 2);
  if ((mid - c).norm() > object_bound(m) + spec.length / 2 + spec.radius) return 0.0;
  const int n = std::max(2, static_cast<int>(spec.length / 0.015) + 1);
  constexpr int kAround = 12;
  double pen = 0.0;
  for (int i = 0; i < n; ++i) {
    const double y = spec.length * i / (n - 1);
    const Vector3d axis = in_obj.apply(Vector3d(0, y, 0));
    const double da = object_sdf(m, axis);
    if (da < 0) pen = std::max(pen, spec.radius - da);
    if (da > spec.radius + 0.02) continue;  // the whole ring is clear
    for (int k = 0; k < kAround; ++k) {
      const double a = 2 * M_PI * k / kAround;
      for (double rr : {1.0, (i == 0 || i == n - 1) ? 0.5 : -1.0}) {
        if (rr < 0) continue;
        const Vector3d q = in_obj.apply(
            Vector3d(rr * spec.radius * std::cos(a), y, rr * spec.radius * std::sin(a)));
        pen = std::max(pen, -object_sdf(m, q));
      }
    }
  }
  return pen;
}

double script_penetration(const Script& s, const ObjectModel& m, double t0, double t1, double rate) {
  double pen = 0.0;
  const int n = static_cast<int>(std::floor((t1 - t0) * rate));
  for (int i = 0; i <= n; ++i) pen = std::max(pen, body_penetration(s.rig, m, solve(s, t0 + i / rate)));
  return pen;
}

double body_penetration(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f,
                        Bone* worst) {
  double pen = 0.0;
  for (int i = 0; i < kBoneCount; ++i) {
    const double p = bone_penetration(rig, m, f, static_cast<Bone>(i));
    if (p > pen) {
      pen = p;
      if (worst) *worst = static_cast<Bone>(i);
    }
  }
  return pen;
}

}  // namespace bisector::synth
