// The script builder: key poses, walking (footstep planning over obstacles), phases.
#include "builder.h"

#include <bisector/result.h>

#include <cmath>

namespace bisector::synth {
namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;

}  // namespace

ScriptBuilder::ScriptBuilder(const RigConfig& rig, const Vector3d& heading, double speed)
    : speed_(std::clamp(speed, 0.3, 3.0)), heading_(heading) {
  s_.rig = rig;
  ankle_z_ = ankle_height(rig);
  stand_z_ = standing_pelvis_height(rig);
  cur_ = standing();
  const Pose H = heading_frame();
  const double w = rig.skeleton.hip_half_width + 0.01;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == kLeft ? 1.0 : -1.0;
    const Vector3d p = H.apply(Vector3d(0, sign * w, 0));
    foot_[side] = Vector4d(p.x(), p.y(), ankle_z_, heading_.z());
  }
  mark();
}

UpperKey ScriptBuilder::standing() const {
  UpperKey k;
  k.pelvis = Vector3d(0, 0, stand_z_);
  k.head = 0.05;
  const double arm = rig().bone(Bone::left_upper_arm).length + rig().bone(Bone::left_forearm).length;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == kLeft ? 1.0 : -1.0;
    k.hand[side].free = Vector3d(0.03, sign * 0.035, -0.965 * arm);
  }
  return k;
}

std::array<Pose, 2> ScriptBuilder::head_and_torso(const UpperKey& k) const {
  // The same torso construction as solve(), without the arms.
  Script probe;
  probe.rig = s_.rig;
  probe.heading.key(0, heading_);
  probe.pelvis.key(0, k.pelvis);
  probe.spine.key(0, k.spine);
  probe.head_pitch.key(0, k.head);
  for (int i = 0; i < 2; ++i) probe.feet[i].key(0, foot_[i]);
  const FrameTruth f = solve(probe, 0);
  return {f.bones[static_cast<int>(Bone::head)], f.bones[static_cast<int>(Bone::torso)]};
}

Vector3d ScriptBuilder::shoulder(const UpperKey& k, int side) const {
  return shoulder_of(head_and_torso(k)[1], side);
}

Vector3d ScriptBuilder::shoulder_of(const Pose& torso, int side) const {
  const double sign = side == kLeft ? 1.0 : -1.0;
  return torso.apply(Vector3d(sign * rig().skeleton.shoulder_half_width,
                              rig().bone(Bone::torso).length - rig().skeleton.shoulder_drop, 0));
}

double ScriptBuilder::arm_reach() const {
  return rig().bone(Bone::left_upper_arm).length + rig().bone(Bone::left_forearm).length;
}

void ScriptBuilder::key_upper_at(double t, const UpperKey& k) { upper_keys_.push_back({t, k}); }

void ScriptBuilder::key_feet_at(double t) {
  // Keys planned ahead (a jump's flight) are left alone.
  for (int i = 0; i < 2; ++i)
    if (s_.feet[i].empty() || s_.feet[i].last_time() < t - 1e-9) s_.feet[i].key(t, foot_[i]);
  if (s_.heading.empty() || s_.heading.last_time() < t - 1e-9) s_.heading.key(t, heading_);
}

void ScriptBuilder::move_heading(const Vector3d& h, double nominal) {
  s_.heading.key(t_, heading_);
  heading_ = h;
  s_.heading.key(t_ + dur(nominal), h);
}

void ScriptBuilder::mark() {
  key_upper_at(t_, cur_);
  key_feet_at(t_);
}

void ScriptBuilder::key(double nominal) {
  t_ += dur(nominal);
  mark();
}

void ScriptBuilder::hand_to(int side, const Pose& wrist, double w) {
  const Pose local = heading_frame().inverse() * wrist;
  cur_.hand[side].pos = local.position;
  cur_.hand[side].rot = local.orientation;
  cur_.hand[side].w = w;
}

void ScriptBuilder::hand_free(int side) { cur_.hand[side].w = 0.0; }

void ScriptBuilder::object_to(const Pose& obj, const std::array<std::optional<Pose>, 2>& hio) {
  for (int side = 0; side < 2; ++side)
    if (hio[side]) hand_to(side, obj * *hio[side], 1.0);
}

void ScriptBuilder::foot_key(int side, const Vector4d& v, double dt_nominal) {
  foot_[side] = v;
  s_.feet[side].key(t_ + dur(dt_nominal), v);
}

void ScriptBuilder::set_stance(double width, double toe_out, double nominal) {
  const Pose H = heading_frame();
  const double t0 = t_, t1 = t_ + dur(nominal);
  for (int side = 0; side < 2; ++side) {
    const double sign = side == kLeft ? 1.0 : -1.0;
    const Vector3d p = H.apply(Vector3d(0, sign * width / 2, 0));
    const Vector4d from = foot_[side];
    const Vector4d to(p.x(), p.y(), ankle_z_, heading_.z() + sign * toe_out);
    // One foot after the other, each with a small lift.
    const double a = t0 + (t1 - t0) * (side == kLeft ? 0.0 : 0.5);
    const double b = a + (t1 - t0) * 0.5;
    s_.feet[side].key(a, from);
    Vector4d mid = 0.5 * (from + to);
    mid.z() = ankle_z_ + 0.03;
    s_.feet[side].key(0.5 * (a + b), mid);
    s_.feet[side].key(b, to);
    foot_[side] = to;
  }
  t_ = t1;
  mark();
}

ScriptBuilder::WalkResult ScriptBuilder::walk(const Vector3d& target_in, double step,
                                              const std::vector<Obstacle>& obstacles,
                                              bool swing_arms) {
  WalkResult res;
  const Vector3d h0 = heading_;
  Vector3d h1 = target_in;
  h1.z() = h0.z() + wrap_pi(target_in.z() - h0.z());
  const Eigen::Vector2d d = (h1 - h0).head<2>();
  double dist = d.norm();
  const Eigen::Vector2d dir = dist > 1e-6 ? Eigen::Vector2d(d / dist)
                                          : Eigen::Vector2d(std::cos(h0.z()), std::sin(h0.z()));
  const double dyaw = h1.z() - h0.z();
  if (dist < 0.03 && std::abs(dyaw) < 0.05) return res;

  const double leg = rig().bone(Bone::left_thigh).length + rig().bone(Bone::left_shin).length;
  const double lf = rig().bone(Bone::left_foot).length, rf = rig().bone(Bone::left_foot).radius;
  const double s_nom = step > 0 ? step : 0.36 * leg;
  // Footfall positions along the walking line (m from the start).
  std::vector<double> u = {0.0};
  if (obstacles.empty()) {
    const int n = std::max({1, static_cast<int>(std::ceil(dist / s_nom)),
                            static_cast<int>(std::ceil(std::abs(dyaw) / 0.9))});
    for (int i = 1; i <= n; ++i) u.push_back(dist * i / n);
  } else {
    const double margin = 0.05;
    while (u.back() < dist - 1e-6) {
      double next = std::min(u.back() + s_nom, dist);
      for (const Obstacle& o : obstacles) {
        const double before = o.from - lf - rf - margin, after = o.to + rf + margin;
        if (next > before && next < after) {
          if (before - u.back() >= 0.12)
            next = before;
          else
            next = std::max(after, u.back() + 0.05);
        }
      }
      u.push_back(next);
      if (u.size() > 200) throw BisectorError("synthetic walk: footstep planning did not converge");
    }
    dist = u.back();
  }
  const int n = static_cast<int>(u.size()) - 1;
  const double T = dur(0.55);
  const Vector3d start_xyz(h0.x(), h0.y(), h0.z());
  auto heading_at = [&](double uu, double frac) {
    return Vector3d(h0.x() + dir.x() * uu, h0.y() + dir.y() * uu, h0.z() + dyaw * frac);
  };
  auto foot_at = [&](int side, const Vector3d& h) {
    const double sign = side == kLeft ? 1.0 : -1.0;
    const Vector3d p = heading_pose(h).apply(Vector3d(0, sign * (rig().skeleton.hip_half_width + 0.01), 0));
    return Vector4d(p.x(), p.y(), ankle_z_, h.z());
  };
  int swing = dyaw < 0 ? kRight : kLeft;
  // Both feet swing in turn; after the last footfall the other foot closes up.
  std::vector<std::pair<int, double>> plan;  // (foot, its new u)
  for (int i = 1; i <= n; ++i) {
    plan.push_back({swing, u[i]});
    swing = 1 - swing;
  }
  plan.push_back({swing, u[n]});
  std::array<double, 2> foot_u = {0.0, 0.0};
  mark();
  for (size_t k = 0; k < plan.size(); ++k) {
    // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
    const int side = plan[k].first;
    const double nu = plan[k].second;
    const double pu = foot_u[side];
    // Obstacles this swing passes over.
    std::vector<const Obstacle*> over;
    for (const Obstacle& o : obstacles)
      if (pu < o.from && nu > o.to) over.push_back(&o);
    const double step_t = over.empty() ? T : T * 1.7;
    const double ts = t_;
    const double frac_total = static_cast<double>(std::min<size_t>(k + 1, n)) / n;
    const Vector3d h_land = heading_at(nu, frac_total);
    const Vector4d from = foot_[side];
    const Vector4d to = foot_at(side, h_land);
    s_.feet[0].key(ts, foot_[0]);
    s_.feet[1].key(ts, foot_[1]);
    const double land = ts + 0.8 * step_t;
    if (over.empty()) {
      Vector4d mid = 0.5 * (from + to);
      mid.z() = ankle_z_ + 0.05;
      s_.feet[side].key(ts + 0.4 * step_t, mid);
    } else {
      double top = 0, lo = 1e9, hi = -1e9;
      for (const Obstacle* o : over) {
        top = std::max(top, o->height);
        lo = std::min(lo, o->from);
        hi = std::max(hi, o->to);
      }
      const double z = top + rf + 0.10;
      const double ua = std::max(pu + 0.02, lo - lf - rf - 0.06);
      const double ub = std::min(nu - 0.02, hi + rf + 0.06);
      auto at_u = [&](double uu) {
        const double f = (uu - pu) / std::max(nu - pu, 1e-6);
        Vector4d v = from + f * (to - from);
        v.z() = z;
        return v;
      };
      s_.feet[side].key(ts + 0.25 * step_t, at_u(ua));
      s_.feet[side].key(ts + 0.6 * step_t, at_u(ub));
      if (res.first_lift < 0) res.first_lift = ts;
      res.last_land = land;
    }
    s_.feet[side].key(land, to);
    foot_[side] = to;
    foot_u[side] = nu;
    // The pelvis sits over the middle of the feet, lower for long strides, and sways
    // towards the standing foot while the other swings. A body walking bent over (pushing)
    // keeps its pelvis that much lower.
    const double mid_u = 0.5 * (foot_u[0] + foot_u[1]);
    const double stride = std::abs(foot_u[0] - foot_u[1]);
    const double reach = 0.985 * leg;
    const double z_land = std::min(stand_z_ - 0.01, ankle_z_ + std::sqrt(std::max(0.0, reach * reach - 0.25 * stride * stride)));
    UpperKey k_mid = cur_, k_land = cur_;
    const double sway = (side == kLeft ? -1.0 : 1.0) * 0.02;
    const double lowered = std::min(0.0, cur_.pelvis.z() - stand_z_);
    k_mid.pelvis.y() += sway;
    k_mid.pelvis.z() = std::min(stand_z_, z_land + 0.01) + lowered;
    k_land.pelvis.z() = z_land + lowered;
    if (swing_arms && k + 1 < plan.size()) {
      for (int a = 0; a < 2; ++a) {
        if (cur_.hand[a].w > 0) continue;
        const double fwd = (a == side ? -1.0 : 1.0) * 0.10;
        k_mid.hand[a].free.x() += fwd;
      }
    }
    // Heading: the pelvis travels over the midpoint of the feet.
    const Vector3d hm = heading_at(mid_u, frac_total);
    key_upper_at(ts + 0.4 * step_t, k_mid);
    s_.heading.key(land, hm);
    key_upper_at(land, k_land);
    heading_ = hm;
    t_ = ts + step_t;
  }
  heading_ = heading_at(dist, 1.0);
  s_.heading.key(t_, heading_);
  key_feet_at(t_);
  key_upper_at(t_, cur_);
  (void)start_xyz;
  return res;
}

void ScriptBuilder::add_phase(ObjectPhase p) {
  p.start = t_;
  s_.phases.push_back(std::move(p));
}

void ScriptBuilder::segment(const std::string& label, double start, double end,
                            const std::string& detail) {
  s_.segments.push_back({start, end, label, detail});
}

Script ScriptBuilder::finish(double lead_out_nominal) {
  key(lead_out_nominal);
  // Hands: where a key has no target (w = 0), give it the nearest target so the blend
  // towards a target moves along a straight path.
  for (int side = 0; side < 2; ++side) {
    const size_t n = upper_keys_.size();
    for (size_t i = 0; i < n; ++i) {
      HandKey& h = upper_keys_[i].second.hand[side];
      if (h.w > 0) continue;
      const HandKey* best = nullptr;
      for (size_t j = i + 1; j < n && !best; ++j)
        if (upper_keys_[j].second.hand[side].w > 0) best = &upper_keys_[j].second.hand[side];
      for (size_t j = i; j-- > 0 && !best;)
        if (upper_keys_[j].second.hand[side].w > 0) best = &upper_keys_[j].second.hand[side];
      if (best) {
        h.pos = best->pos;
        h.rot = best->rot;
      }
    }
  }
  std::stable_sort(upper_keys_.begin(), upper_keys_.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [t, k] : upper_keys_) {
    s_.pelvis.key(t, k.pelvis);
    s_.spine.key(t, k.spine);
    s_.head_pitch.key(t, k.head);
    for (int side = 0; side < 2; ++side) {
      s_.hands[side].free.key(t, k.hand[side].free);
      s_.hands[side].pos.key(t, k.hand[side].pos);
      s_.hands[side].rot.key(t, k.hand[side].rot);
      s_.hands[side].w.key(t, k.hand[side].w);
    }
  }
  s_.duration = t_;
  if (s_.phases.empty()) throw BisectorError("synthetic script without object phases");
  finalize(s_);
  return std::move(s_);
}

}  // namespace bisector::synth
