// The "others": interactions unlike the four classes (sit, push, lean, kick, ride the broom,
// jump into the hoop, read, drink, put on the hat).
#include "motion.h"

#include <bisector/result.h>

#include <algorithm>

namespace bisector::synth {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

double deg(double d) { return d * M_PI / 180; }
double foot_reach(const RigConfig& rig) {
  return rig.bone(Bone::left_foot).length + rig.bone(Bone::left_foot).radius;
}
constexpr double kTableHeight = 0.73;

// ---- sit ------------------------------------------------------------------------------

Pose place_sit(MotionCtx& c) {
  c.spin = 0;
  return stance_object(c.obj.half_extent.x() + 0.08 + foot_reach(c.b.rig()) + c.slack, 0, 0, 0);
}

void perform_sit(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const RigConfig& rig = b.rig();
  const double t0 = b.now();
  // Turn round in front of the seat, heels a few cm from its front edge.
  const Pose o = c.obj_world;
  const double yaw_obj = std::atan2(o.orientation.toRotationMatrix()(1, 0), o.orientation.toRotationMatrix()(0, 0));
  const double edge = c.obj.half_extent.x() + 0.08 + c.slack;
  const Vector3d foot_spot = o.apply(Vector3d(-edge, 0, 0));
  b.walk(Vector3d(foot_spot.x(), foot_spot.y(), yaw_obj + M_PI));
  // Where the pelvis sits: over the seat, a little in from the front edge.
  const double seat_x = c.obj.name == "table" ? -(c.obj.half_extent.x() - 0.14) : -0.02;
  const double back = -(seat_x + edge);  // forward coordinate of the seat point (negative)
  const double z = c.obj.seat_height + rig.bone(Bone::left_thigh).radius + 0.006;
  const double arm = b.arm_reach();
  UpperKey sit = b.standing();
  sit.pelvis = Vector3d(back, 0, z);
  sit.spine = Vector3d(deg(8), 0, 0);
  for (int s = 0; s < 2; ++s) sit.hand[s].free = Vector3d(0.5 * arm, 0, -0.55 * arm);
  UpperKey mid = sit;
  mid.pelvis = Vector3d(0.5 * back, 0, 0.5 * (z + b.stand_height()) + 0.02);
  mid.spine = Vector3d(deg(35), 0, 0);
  b.pose() = mid;
  b.key(0.6);
  b.pose() = sit;
  b.key(0.5);
  b.hold(0.8 + 0.8 * (c.spec.amplitude - 0.8));
  b.pose() = mid;
  b.key(0.6);
  b.pose() = b.standing();
  b.key(0.5);
  b.segment("other", t0, b.now(), "sit");
}

// ---- push, lean -----------------------------------------------------------------------

double spin_near_back(MotionCtx& c) { return c.obj.name == "chair" ? M_PI : 0.0; }

Pose place_close(MotionCtx& c, double gap) {
  c.spin = spin_near_back(c);
  return stance_object(depth_along(c.obj, c.spin) + gap + foot_reach(c.b.rig()) + c.slack,
                       c.spec.object_offset * 0.3, 0, c.spin);
}

// Hands on the object's near face (push) or top (lean), found by ray casts.
std::array<std::optional<Pose>, 2> contact_hands(MotionCtx& c, bool top, double lateral) {
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const double h = c.obj.half_extent.z();
  std::array<std::optional<Pose>, 2> hio;
  const Pose inv = c.obj_world.inverse();
  for (int s = 0; s < 2; ++s) {
    const double sign = s == kLeft ? 1.0 : -1.0;
    std::optional<Grasp> g;
    if (top) {
      // Scan from the near edge inwards for the first top surface under the hand.
      const Vector3d rel = H.inverse().apply(c.obj_world.position);
      for (double d = 0.0; d < 0.3 && !g; d += 0.004) {
        const double fwd = rel.x() - depth_along(c.obj, c.spin) + 0.004 + d;
        g = ray_hit(c.obj, c.obj_world, H.apply(Vector3d(fwd, rel.y() + sign * lateral, h + 0.3)),
                    Vector3d(0, 0, -1), 0.6);
        if (g && g->point.z() < 0.6 * h) g.reset();
      }
      if (g) g->fingers = inv.orientation * (H.orientation * Vector3d(1, 0, 0));
    } else {
      const Vector3d rel = H.inverse().apply(c.obj_world.position);
      const double half_w = std::abs(std::sin(c.spin)) * c.obj.half_extent.x() +
                            std::abs(std::cos(c.spin)) * c.obj.half_extent.y();
      const double lat = std::min(lateral, 0.6 * half_w);
      for (double zf : {0.75, 0.97, 0.85, 0.6, 0.5, 0.4}) {
        const double z = std::min(zf * h, b.stand_height() + 0.05);
        g = ray_hit(c.obj, c.obj_world, H.apply(Vector3d(0, rel.y() + sign * lat, z)),
                    H.orientation * Vector3d(1, 0, 0), 1.5);
        if (g) break;
      }
      if (g) g->fingers = inv.orientation * Vector3d(0, 0, 1);
    }
    if (!g) throw BisectorError("synthetic " + c.obj.name + ": no surface for the hands");
    hio[s] = hand_in_object(*g, s, b.rig());
  }
  return hio;
}

// Hands to the contacts; `frac` of the arm's reach at most (less leaves room for the walk's
// sway when pushing).
void reach_to(MotionCtx& c, const std::array<std::optional<Pose>, 2>& hio, double extra_bend,
              double frac = 0.93) {
  ScriptBuilder& b = c.b;
  std::vector<std::pair<int, Pose>> targets;
  for (int s = 0; s < 2; ++s)
    if (hio[s]) targets.push_back({s, c.obj_world * *hio[s]});
  UpperKey rp = reach_pose(c, targets, false, c.obj_world, frac);
  rp.spine.x() += extra_bend;
  rp.hand = b.pose().hand;
  b.pose() = rp;
  // Through a pre-contact 8 cm off the surface (up from a top, back from a face: raised
  // over a face, the fingers would go through a bin's rim). A top is reached over: up to the
  // pre-contact's height nearer the body first, then out over it (rising and reaching out at
  // once, the fingers would catch a chair's back).
  const Vector3d fwd = b.heading_frame().orientation * Vector3d::UnitX();
  const bool over_top = std::any_of(targets.begin(), targets.end(), [](const auto& t) {
    return contact_normal(t.second, t.first).z() > 0.5;
  });
  if (over_top) {
    for (const auto& [s, w] : targets) {
      Pose near = backed_off(w, s, 0.08, 0.0, fwd);
      near.position -= fwd * 0.15;
      b.hand_to(s, near);
    }
    b.key(0.45);
  }
  for (const auto& [s, w] : targets) b.hand_to(s, backed_off(w, s, 0.08, 0.0, fwd));
  b.key(over_top ? 0.3 : 0.7);
  for (const auto& [s, w] : targets) b.hand_to(s, w);
  b.key(0.25);
}

// Hands off the object (up from a top, back from a face), then standing up.
void let_go_and_stand(MotionCtx& c, bool from_face = false) {
  ScriptBuilder& b = c.b;
  for (int s = 0; s < 2; ++s) {
    if (b.pose().hand[s].w <= 0) continue;
    HandKey& h = b.pose().hand[s];
    h.pos.z() += from_face ? 0.02 : 0.08;
    h.pos.x() -= from_face ? 0.12 : 0.05;
  }
  b.key(0.3);
  stand_up(c);
}

void perform_push(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const auto hio = contact_hands(c, false, 0.13);
  reach_to(c, hio, 0.0, 0.88);
  // The object slides over the floor with the body (the heading frame), the hands on it.
  const Pose obj_in_h = b.heading_frame().inverse() * c.obj_world;
  ObjectPhase slide;
  slide.mode = ObjectPhase::Mode::procedural;
  slide.state = ObjectState::held;
  slide.motion = [obj_in_h](double, const Pose& heading) { return heading * obj_in_h; };
  for (int s = 0; s < 2; ++s) {
    slide.hand_on[s] = true;
    slide.hand_in_object[s] = *hio[s];
    slide.holders |= holder_bit(hand_bone(s));
  }
  b.add_phase(slide);
  c.held = true;
  c.hio = hio;
  const Vector3d h = b.heading();
  const double d = 0.5 + 0.5 * (c.spec.amplitude - 0.8) / 0.4;
  b.walk(Vector3d(h.x() + d * std::cos(h.z()), h.y() + d * std::sin(h.z()), h.z()), 0.25, {}, false);
  b.hold(0.1);
  release(c);
  c.obj_world = b.heading_frame() * obj_in_h;
  let_go_and_stand(c, true);
  b.segment("other", t0, b.now(), "push");
}

void perform_lean(MotionCtx& c, const char* detail, double bend) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const bool bin = c.obj.name.find("bin") != std::string::npos;
  const auto hio = contact_hands(c, true, bin ? 0.6 * c.obj.half_extent.y() : 0.2);
  reach_to(c, hio, bend);
  // The object stays at rest; the hands stay on it.
  ObjectPhase lean;
  lean.mode = ObjectPhase::Mode::rest;
  lean.rest = c.obj_world;
  for (int s = 0; s < 2; ++s) {
    lean.hand_on[s] = true;
    lean.hand_in_object[s] = *hio[s];
  }
  lean.holders = holder_bit(Bone::left_hand) | holder_bit(Bone::right_hand);
  b.add_phase(lean);
  b.pose().head += 0.3;
  b.key(0.5);
  b.hold(0.8 + 0.6 * c.spec.amplitude);
  ObjectPhase free;
  free.mode = ObjectPhase::Mode::rest;
  free.rest = c.obj_world;
  b.add_phase(free);
  let_go_and_stand(c);
  b.segment("other", t0, b.now(), detail);
}

// ---- kick -----------------------------------------------------------------------------

Pose place_kick(MotionCtx& c) {
  c.spin = 0;
  const double sign = c.dom == kLeft ? 1.0 : -1.0;
  const double fwd = foot_reach(c.b.rig()) + 0.25 + depth_along(c.obj, 0) + c.slack;
  return stance_object(fwd, sign * (c.b.rig().skeleton.hip_half_width + 0.01), 0, 0);
}

void perform_kick(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const RigConfig& rig = b.rig();
  const double t0 = b.now();
  const int f = c.dom;
  const Pose H = b.heading_frame();
  const Vector3d fwd = H.orientation * Vector3d::UnitX();
  const Eigen::Vector4d home = b.foot(f);
  // Toe meets the object's near side low down.
  const double lf = foot_reach(rig);
  const double toe_z = b.ankle_z() + 0.02;
  auto hit = ray_hit(c.obj, c.obj_world,
                     Vector3d(home.x(), home.y(), toe_z) - fwd * 0.0, fwd, 2.0);
  if (!hit) throw BisectorError("synthetic kick: nothing in front of the foot");
  const Vector3d contact = c.obj_world.apply(hit->point);
  const Vector3d ankle_hit = contact - fwd * (lf + 0.006);
  Eigen::Vector4d back = home;
  back.head<3>() -= fwd * 0.25;
  back.z() = b.ankle_z() + 0.12;
  b.pose().spine = Vector3d(-deg(5), 0, 0);
  b.pose().hand[1 - f].free.x() += 0.15;
  b.foot_key(f, home, 0.0);
  b.foot_key(f, back, 0.35);
  b.key(0.35);
  b.foot_key(f, Eigen::Vector4d(ankle_hit.x(), ankle_hit.y(), toe_z, home.w()), 0.18);
  b.key(0.18);
  // The object goes off along the kick, decelerating, rolling if it is round. A rolling
  // object travels whole turns, so that it comes to rest upright as it was (same frame up to
  // the travel): its grasps and stances are planned in that frame by what follows.
  const bool rolls = c.obj.name == "ball" || c.obj.name == "tube";
  const double radius = c.obj.name == "ball" ? 0.11 : 0.05;
  const double a = 2.5;
  double v0 = 2.0 * c.spec.amplitude;
  if (rolls) {
    const double turn = 2 * M_PI * radius;
    const double dist = std::max(1.0, std::round(v0 * v0 / (2 * a) / turn)) * turn;
    v0 = std::sqrt(2 * a * dist);
  }
  const double t_stop = v0 / a;
  const Pose start = c.obj_world;
  const Vector3d axis = Vector3d::UnitZ().cross(fwd).normalized();
  auto motion = [=](double tau) {
    tau = std::clamp(tau, 0.0, t_stop);
    const double d = v0 * tau - 0.5 * a * tau * tau;
    Pose p = start;
    p.position += fwd * d;
    if (rolls) p.orientation = (Quaterniond(AngleAxisd(d / radius, axis)) * start.orientation).normalized();
    return p;
  };
  ObjectPhase fly;
  fly.mode = ObjectPhase::Mode::procedural;
  fly.state = ObjectState::moving;
  const double tk = b.now();
  fly.motion = [motion, tk](double t, const Pose&) { return motion(t - tk); };
  b.add_phase(fly);
  // Follow through, then the foot comes back down beside the other.
  Eigen::Vector4d through(ankle_hit.x(), ankle_hit.y(), toe_z + 0.05, home.w());
  through.head<3>() += fwd * 0.1;
  b.foot_key(f, through, 0.2);
  b.key(0.2);
  b.foot_key(f, home, 0.45);
  b.pose().spine = Vector3d::Zero();
  b.pose().hand[1 - f].free.x() -= 0.15;
  b.key(0.45);
  const double rest_at = tk + t_stop;
  if (b.now() < rest_at) b.key((rest_at - b.now()) * b.speed());
  ObjectPhase still;
  still.mode = ObjectPhase::Mode::rest;
  still.rest = motion(t_stop);
  b.add_phase(still);
  c.obj_world = still.rest;
  b.segment("other", t0, b.now(), "kick");
}

// ---- ride the broom -------------------------------------------------------------------

void setup_ride(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const double pz = b.stand_height();
  const Vector3d crotch(0, 0, pz - 0.10);
  // The hands on the stick near its end; the dominant one further down.
  std::array<std::optional<Pose>, 2> hio;
  for (int s = 0; s < 2; ++s) {
    Grasp g;
    g.point = Vector3d(s == c.dom ? -0.50 : -0.62, 0, 0.047);
    g.normal = Vector3d(0, 0, 1);
    g.fingers = Vector3d(0, s == kLeft ? -1.0 : 1.0, 0);
    hio[s] = hand_in_object(g, s, b.rig());
  }
  // The stick from between the legs up to its end in front of the body: 0.36 m ahead at the
  // pelvis' height, or as much closer and higher as it takes for both hands to hold it
  // comfortably (within 90 % of the arm's reach) on a small subject.
  const auto sh = shoulders(c, b.standing());
  Pose obj;
  double best_excess = 1e9;
  for (int i = 0; i <= 16; ++i) {
    const Vector3d front(0.36 - 0.01 * i, 0, pz + 0.02 + 0.01 * i);
    const Pose o = H * broom_along(front, crotch);
    const double excess = reach_excess(c, sh, o, hio, 0.9);
    if (excess < best_excess) {
      best_excess = excess;
      obj = o;
    }
    if (excess <= 0) break;
  }
  c.spin = 0;
  start_held(c, obj, hio);
}

void perform_ride(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const Vector3d h = b.heading();
  const double d = 1.6 + 1.2 * (c.spec.amplitude - 0.8) / 0.4;
  b.walk(Vector3d(h.x() + d * std::cos(h.z()), h.y() + d * std::sin(h.z()), h.z()), 0.22, {}, false);
  b.hold(0.1);
  b.segment("other", t0, b.now(), "ride");
}

// ---- jump into the hoop ---------------------------------------------------------------

Pose place_jump(MotionCtx& c) {
  c.spin = 0;
  return stance_object(0.464 + 0.12 + foot_reach(c.b.rig()) + 0.25 + c.slack, 0, 0, 0);
}

void jump_to(MotionCtx& c, double dist) {
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const Vector3d fwd = H.orientation * Vector3d::UnitX();
  UpperKey crouch = b.pose();
  crouch.pelvis.z() = b.stand_height() - 0.12;
  crouch.spine.x() = deg(25);
  for (int s = 0; s < 2; ++s) crouch.hand[s].free.x() -= 0.15;
  b.pose() = crouch;
  b.key(0.35);
  // Flight: both feet together, the heading frame (and so the body) travels with them.
  for (int s = 0; s < 2; ++s) {
    const Eigen::Vector4d from = b.foot(s);
    Eigen::Vector4d mid = from, to = from;
    mid.head<3>() += fwd * dist * 0.5;
    mid.z() = b.ankle_z() + 0.14;
    to.head<3>() += fwd * dist;
    b.foot_key(s, from, 0.0);
    b.foot_key(s, mid, 0.2);
    b.foot_key(s, to, 0.4);
  }
  Vector3d h = b.heading();
  h += Vector3d(fwd.x() * dist, fwd.y() * dist, 0);
  b.move_heading(h, 0.4);
  UpperKey air = crouch;
  air.pelvis.z() = b.stand_height() + 0.05;
  air.spine.x() = deg(8);
  for (int s = 0; s < 2; ++s) air.hand[s].free.x() += 0.3;
  b.pose() = air;
  b.key(0.2);
  b.pose() = crouch;
  b.key(0.2);
  b.pose() = b.standing();
  b.key(0.35);
}

void perform_jump_in(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const Pose H = b.heading_frame();
  const Vector3d rel = H.inverse().apply(c.obj_world.position);
  const double lf = foot_reach(b.rig());
  // Into the middle, then out beyond the far side.
  const double in = rel.x() - 0.5 * lf;
  jump_to(c, in);
  jump_to(c, 0.464 + 0.12);
  b.segment("other", t0, b.now(), "jump_in");
}

// ---- small objects from the table: read, drink, put on -------------------------------

Pose place_table(MotionCtx& c) {
  c.spin = 0;
  return stance_object(depth_along(c.obj, 0) + 0.42 + c.slack, c.dom == kLeft ? 0.12 : -0.12,
                       kTableHeight, 0);
}

void bring_to(MotionCtx& c, const Pose& obj_h, double nominal) {
  c.b.object_to(c.b.heading_frame() * obj_h, c.hio);
  c.b.key(nominal);
}

void perform_use(MotionCtx& c, const std::string& what) {
  ScriptBuilder& b = c.b;
  const RigConfig& rig = b.rig();
  const double t0 = b.now();
  c.spec.squat = false;
  const Pose table_spot = c.obj_world;
  do_pick(c, false, false);
  const double neck = b.stand_height() + rig.bone(Bone::torso).length;
  const double lh = rig.bone(Bone::head).length, rh = rig.bone(Bone::head).radius;
  const double sign = c.dom == kLeft ? 1.0 : -1.0;
  UpperKey st = b.standing();
  st.hand = b.pose().hand;
  b.pose() = st;
  if (what == "drink") {
    // Rim at the mouth, tilted towards the face.
    const double mouth_z = neck + 0.3 * lh;
    Pose cup = stance_object(rh + 0.05, sign * 0.02, mouth_z - 0.09, 0);
    bring_to(c, cup, 0.8);
    cup.orientation = Quaterniond(AngleAxisd(deg(40), Vector3d::UnitY()));
    cup.position.x() += 0.015;
    b.pose().head = -0.15;
    bring_to(c, cup, 0.5);
    b.hold(0.6 * c.spec.amplitude);
    b.pose().head = 0.05;
    do_place(c, table_spot);
  } else if (what == "read") {
    Pose book = stance_object(0.32 + rh, sign * 0.04, neck - 0.18,
                              0);
    book.orientation = Quaterniond(AngleAxisd(deg(-55), Vector3d::UnitY()));
    b.pose().head = 0.35;
    bring_to(c, book, 0.9);
    b.hold(1.2 * c.spec.amplitude);
    b.pose().head = 0.05;
    do_place(c, table_spot);
  } else {  // put on the hat
    const double crown = neck + lh;
    Pose hat = stance_object(0.0, 0.0, crown + 0.12, 0);
    Pose above = hat;
    above.position.x() = 0.25;
    bring_to(c, above, 0.7);
    bring_to(c, hat, 0.4);
    hat.position.z() = crown - 0.118;
    bring_to(c, hat, 0.4);
    // The head carries it from now on.
    ObjectPhase worn;
    worn.mode = ObjectPhase::Mode::attached;
    worn.bone = Bone::head;
    worn.state = ObjectState::held;
    worn.holders = holder_bit(Bone::head);
    b.add_phase(worn);
    c.hio = {};
    for (int s = 0; s < 2; ++s) {
      HandKey& h = b.pose().hand[s];
      if (h.w <= 0) continue;
      h.pos.z() += 0.02;
      h.pos.y() += (s == kLeft ? 1.0 : -1.0) * 0.08;
    }
    b.key(0.3);
    UpperKey down = b.standing();
    down.hand = b.pose().hand;
    for (int s = 0; s < 2; ++s) down.hand[s].w = 0;
    b.pose() = down;
    b.key(0.7);
  }
  b.segment("other", t0, b.now(), what);
}

}  // namespace

void add_other_variants(std::vector<MotionVariant>& v) {
  const auto o = InteractionClass::other;
  v.push_back({"sit", o, false, place_sit, {}, perform_sit});
  v.push_back({"push", o, false, [](MotionCtx& c) { return place_close(c, 0.10); }, {}, perform_push});
  v.push_back({"lean_on", o, false, [](MotionCtx& c) { return place_close(c, 0.08); }, {},
               [](MotionCtx& c) { perform_lean(c, "lean_on", deg(10)); }});
  v.push_back({"lean_into", o, false, [](MotionCtx& c) { return place_close(c, 0.06); }, {},
               [](MotionCtx& c) { perform_lean(c, "lean_into", deg(30)); }});
  v.push_back({"kick", o, false, place_kick, {}, perform_kick});
  v.push_back({"ride", o, true, {}, setup_ride, perform_ride});
  v.push_back({"jump_in", o, false, place_jump, {}, perform_jump_in});
  v.push_back({"read", o, false, place_table, {}, [](MotionCtx& c) { perform_use(c, "read"); }});
  v.push_back({"drink", o, false, place_table, {}, [](MotionCtx& c) { perform_use(c, "drink"); }});
  v.push_back({"put_on", o, false, place_table, {}, [](MotionCtx& c) { perform_use(c, "put_on"); }});
}

}  // namespace bisector::synth
