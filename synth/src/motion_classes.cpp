// The motions of the four classes: pick up, put down, hold/manipulate, step over.
#include "motion.h"

#include <bisector/result.h>

namespace bisector::synth {

void add_other_variants(std::vector<MotionVariant>& out);

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

double deg(double d) { return d * M_PI / 180; }

// The object's yaw relative to the stance: round objects any way (from the spec), two-fold
// ones either way round, the rest the way their grasps were designed.
double spin_for(MotionCtx& c, double designed) {
  const double s = deg(c.spec.object_spin_deg);
  if (c.obj.symmetry == 0) return s;
  if (c.obj.symmetry == 2) return (s >= 0 ? 0.0 : M_PI) + designed;
  return designed;
}
double designed_spin(const std::string& name) {
  if (name == "broom") return deg(-90);
  if (name == "rifle") return deg(90);
  return 0.0;
}

double foot_reach(const RigConfig& rig) {
  return rig.bone(Bone::left_foot).length + rig.bone(Bone::left_foot).radius;
}

// The object on the floor in front of the stance. For a pick or a put-down (`grasped`), the
// hands' grasps are centred in front of the body.
Pose place_floor(MotionCtx& c, double gap, bool grasped = false) {
  // A held object keeps its yaw relative to the body (the hands' grasps depend on it).
  if (!c.held) c.spin = spin_for(c, designed_spin(c.obj.name));
  const double fwd = depth_along(c.obj, c.spin) + gap + c.slack + foot_reach(c.b.rig());
  const double centre = grasped ? grasp_centre_left(c.held ? c.hio : grasp_hands(c, c.spec.two_hands), c.spin) : 0.0;
  return stance_object(fwd, c.spec.object_offset - centre, 0.0, c.spin);
}

constexpr double kTableHeight = 0.73;

void setup_front(MotionCtx& c) {
  c.spin = spin_for(c, designed_spin(c.obj.name));
  c.hio = grasp_hands(c, c.spec.two_hands);
  start_held(c, carry_front_pose(c), c.hio);
}

// Bins carried at the side in one hand (the object square to the body: spin 0).
void setup_side(MotionCtx& c) {
  c.spin = 0.0;
  c.hio = side_carry_hands(c);
  start_held(c, carry_side_pose(c), c.hio);
}
// On the floor beside the dominant foot, a little ahead of it.
Pose beside_foot(MotionCtx& c) {
  c.spin = 0.0;
  return stance_object(0.12 + c.slack, side_carry_offset(c), 0.0, 0.0);
}

// ---- hold variants --------------------------------------------------------------------

void perform_carry_walk(MotionCtx& c, const char* label) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const Vector3d h = b.heading();
  const double yaw = h.z() + deg(c.spec.approach_deg) * 0.5;
  const double dist = 1.2 + 1.2 * (c.spec.amplitude - 0.8) / 0.4;
  b.walk(Vector3d(h.x() + dist * std::cos(yaw), h.y() + dist * std::sin(yaw), yaw));
  b.hold(0.1);
  b.segment(label, t0, b.now());
}

// The tube or broom lying on the dominant shoulder, held in front by the dominant hand.
void setup_shoulder(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const RigConfig& rig = b.rig();
  const bool tube = c.obj.name == "tube";
  // Long axis forward: the tube's is +Y, the broom's +X (head behind).
  const double yaw = tube ? deg(-90) : deg(180);
  const double sign = c.dom == kLeft ? 1.0 : -1.0;
  const double r_obj = tube ? 0.05 : 0.012;
  const double axis_z_local = tube ? 0.05 : 0.035;
  const UpperKey st = b.standing();
  const double top = st.pelvis.z() + rig.bone(Bone::torso).length;
  const double lat = sign * 0.8 * rig.skeleton.shoulder_half_width;
  const double along = tube ? 0.1 : -0.25;  // broom: the stick's end part lies in front
  const Pose H = b.heading_frame();
  Pose obj_h = stance_object(along, lat, top + r_obj + 0.012 - axis_z_local, yaw);
  const Pose obj = H * obj_h;
  // The hand holds the object's outer side 0.3 m in front of the shoulder, fingers forward.
  const double axis_z = top + r_obj + 0.012;
  const Vector3d outside = H.apply(Vector3d(0.30, lat + sign * 0.25, axis_z));
  auto hit = ray_hit(c.obj, obj, outside, H.orientation * Vector3d(0, -sign, 0), 0.5);
  if (!hit) throw BisectorError("synthetic shoulder carry: no surface beside the hand");
  hit->fingers = obj.inverse().orientation * (H.orientation * Vector3d(1, 0, 0));
  std::array<std::optional<Pose>, 2> hio;
  hio[c.dom] = hand_in_object(*hit, c.dom, rig);
  start_held(c, obj, hio);
}

// Broom: head on the floor in front, stick up to the hands; strokes from side to side.
Pose sweep_pose(MotionCtx& c, double angle) {
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const double sign = c.dom == kLeft ? -1.0 : 1.0;
  const Vector3d end(0.30, sign * 0.20, b.stand_height() + 0.10);  // stick end, heading frame
  const Vector3d head(0.75 * c.spec.amplitude + 0.1, -sign * 0.05, 0.0);
  Pose obj = broom_along(end, head);
  // Drop it so the bristles touch the floor.
  const double lowest = obj.apply(Vector3d(0.61, 0, 0.0)).z();
  obj.position.z() -= lowest - 0.002;
  // Stroke: turn about the vertical through the stick end.
  const Pose turn{end - AngleAxisd(angle, Vector3d::UnitZ()) * end,
                  Quaterniond(AngleAxisd(angle, Vector3d::UnitZ()))};
  return H * turn * obj;
}

void setup_sweep(MotionCtx& c) {
  c.spin = 0;
  // Top hand (the non-dominant one) near the end, the other a hand's span lower.
  std::array<std::optional<Pose>, 2> hio;
  for (int s = 0; s < 2; ++s) {
    Grasp g;
    g.point = Vector3d(s == c.dom ? -0.36 : -0.58, 0, 0.047);
    g.normal = Vector3d(0, 0, 1);
    g.fingers = Vector3d(0, s == kLeft ? -1.0 : 1.0, 0);
    hio[s] = hand_in_object(g, s, c.b.rig());
  }
  start_held(c, sweep_pose(c, 0.0), hio);
}

void perform_sweep(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const int strokes = 3 + static_cast<int>(c.rng.uniform() * 2);
  const double a = deg(22) * c.spec.amplitude;
  for (int i = 0; i < strokes; ++i) {
    const double ang = (i % 2 == 0 ? a : -a);
    b.pose().spine = Vector3d(deg(12), 0, 0);
    b.object_to(sweep_pose(c, ang), c.hio);
    b.key(0.5);
  }
  b.pose().spine = Vector3d::Zero();
  b.object_to(sweep_pose(c, 0.0), c.hio);
  b.key(0.5);
  b.segment("hold", t0, b.now(), "sweep");
}

// Hula hoop around the waist: held at the waist, let go into a whirl, caught again.
struct HulaPlan {
  double z = 0, e = 0, omega = 0, t_release = 0, t_up = 0, t_const = 0, t_down = 0;
  Pose heading;
  double delay = 0.3;  // the hands get clear before the hips set the hoop going
  double angle(double tau) const {  // whirl angle after release (ramps up and down)
    tau -= delay;
    const double a_up = 0.5 * omega * t_up;
    if (tau <= 0) return 0;
    if (tau < t_up) return 0.5 * omega * tau * tau / t_up;
    if (tau < t_up + t_const) return a_up + omega * (tau - t_up);
    const double td = std::min(tau - t_up - t_const, t_down);
    return a_up + omega * t_const + omega * (td - 0.5 * td * td / t_down);
  }
  Pose at(double tau) const {
    const double a = angle(tau);
    const Vector3d off(e * std::cos(a), e * std::sin(a), z - 0.014);
    return heading * Pose{off, Quaterniond(AngleAxisd(a, Vector3d::UnitZ()))};
  }
};

void perform_hula(MotionCtx& c, HulaPlan plan) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  // Raise the hands out of the way, let go into the whirl.
  b.hold(0.2);
  plan.t_release = b.now();
  ObjectPhase whirl;
  whirl.mode = ObjectPhase::Mode::procedural;
  whirl.state = ObjectState::held;
  whirl.holders = holder_bit(Bone::torso);
  const double tr = plan.t_release;
  whirl.motion = [plan, tr](double t, const Pose&) { return plan.at(t - tr); };
  b.add_phase(whirl);
  // Lift the hands off the ring first (keeping their turn), then raise them.
  for (int s = 0; s < 2; ++s) {
    Pose up = plan.at(0) * *c.hio[s];
    up.position.z() += 0.09;
    b.hand_to(s, up);
  }
  b.key(0.2);
  const double arm = b.arm_reach();
  for (int s = 0; s < 2; ++s) {
    const double sign = s == kLeft ? 1.0 : -1.0;
    b.pose().hand[s].free = Vector3d(0.15, sign * 0.12, 0.35 * arm);
    b.pose().hand[s].w = 0;
  }
  b.key(0.4);
  const double total = plan.delay + plan.t_up + plan.t_const + plan.t_down;
  // Hips circle with the hoop (a few keys per turn).
  const int keys = static_cast<int>(total / 0.12);
  for (int i = 1; i <= keys; ++i) {
    const double tau = (b.now() - tr);
    if (tau >= total - 0.5) break;
    const double a = plan.angle(tau);
    b.pose().pelvis.x() = -0.025 * std::cos(a);
    b.pose().pelvis.y() = -0.025 * std::sin(a);
    b.key(0.12 * b.speed());  // nominal = real here
  }
  b.pose().pelvis.x() = 0;
  b.pose().pelvis.y() = 0;
  // Catch: hands back on the hoop as it comes to rest.
  const double t_catch = tr + total;
  const Pose caught = plan.at(total);
  const double dt = t_catch - b.now();
  if (dt > 0.25) {
    for (int s = 0; s < 2; ++s) {
      Pose up = caught * *c.hio[s];
      up.position.z() += 0.09;
      b.hand_to(s, up);
    }
    b.key((dt - 0.2) * b.speed());
  }
  for (int s = 0; s < 2; ++s) b.hand_to(s, caught * *c.hio[s]);
  b.key(std::min(dt, 0.2) * b.speed());
  attach(c, c.hio);
  b.hold(0.2);
  b.segment("hold", t0, b.now(), "hula");
}

HulaPlan make_hula_plan(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  HulaPlan plan;
  const RigConfig& rig = b.rig();
  plan.z = b.stand_height() + 0.22 * rig.bone(Bone::torso).length;
  plan.e = 0.45 - rig.bone(Bone::torso).radius - 0.014 - 0.004;
  plan.omega = 2 * M_PI * 1.4 * c.spec.speed;
  plan.t_up = 0.5;
  plan.t_down = 0.5;
  // Whole turns, so the hoop is caught where it was let go.
  const double turns = std::round(2.0 + 1.5 * c.spec.amplitude);
  plan.t_const = (turns * 2 * M_PI - 0.5 * plan.omega * (plan.t_up + plan.t_down)) / plan.omega;
  plan.heading = b.heading_frame();
  return plan;
}

void setup_hula(MotionCtx& c) {
  const HulaPlan plan = make_hula_plan(c);
  c.spin = 0;
  // Held at the front of the ring, both hands.
  std::array<std::optional<Pose>, 2> hio;
  for (int s = 0; s < 2; ++s) {
    const double sign = s == kLeft ? 1.0 : -1.0;
    const double ang = sign * deg(100);
    Grasp g;
    g.point = Vector3d(0.45 * std::cos(ang), 0.45 * std::sin(ang), 0.028);
    g.normal = Vector3d(0, 0, 1);
    g.fingers = Vector3d(std::cos(ang), std::sin(ang), 0);
    hio[s] = hand_in_object(g, s, c.b.rig());
  }
  start_held(c, plan.at(0), hio);
}

// Aiming the pistol or rifle.
Pose aim_pose(MotionCtx& c, double sway) {
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const bool rifle = c.obj.name == "rifle";
  const double sign = c.dom == kLeft ? 1.0 : -1.0;
  UpperKey k = b.pose();
  const Vector3d sh = H.inverse().apply(b.shoulder(k, c.dom));
  const Quaterniond r(AngleAxisd(sway, Vector3d::UnitZ()) * AngleAxisd(sway * 0.5, Vector3d::UnitY()));
  Pose use;  // use frame (barrel +X, up +Z) in the heading frame
  use.orientation = r;
  if (rifle) {
    // Butt against the front of the shoulder.
    const Vector3d butt_local(-0.38, 0, -0.02);
    const Vector3d butt(body_radius(b.rig()) + 0.03, sh.y() - sign * 0.03, sh.z() + 0.03);
    use.position = butt - r * butt_local;
  } else {
    const Pose hand_in_use = c.obj.use_in_rest.inverse() * *c.hio[c.dom];
    const Vector3d wrist(0.86 * b.arm_reach(), sh.y() * 0.6, sh.z() - 0.03);
    use.position = wrist - r * hand_in_use.position;
  }
  return H * use * c.obj.use_in_rest.inverse();
}

void perform_aim(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const double t0 = b.now();
  const bool rifle = c.obj.name == "rifle";
  const double sign = c.dom == kLeft ? -1.0 : 1.0;
  const Pose low = c.obj_world;
  b.pose().spine = Vector3d(deg(4), 0, rifle ? -sign * deg(25) : 0.0);
  b.pose().head = rifle ? 0.25 : 0.1;
  b.object_to(aim_pose(c, 0.0), c.hio);
  b.key(0.7);
  const int n = 3 + static_cast<int>(c.rng.uniform() * 3);
  for (int i = 0; i < n; ++i) {
    b.object_to(aim_pose(c, deg(c.rng.uniform(-2.0, 2.0))), c.hio);
    b.key(0.35);
  }
  b.pose().spine = Vector3d(0, 0, rifle ? -sign * deg(25) : 0.0);
  b.pose().head = 0.05;
  b.object_to(low, c.hio);
  b.key(0.7);
  b.segment("hold", t0, b.now(), "aim");
}

void setup_aim(MotionCtx& c) {
  c.spin = spin_for(c, designed_spin(c.obj.name));
  const bool rifle = c.obj.name == "rifle";
  c.hio = grasp_hands(c, rifle || c.spec.two_hands);
  if (rifle) {
    // The support hand under the forend, as far forward as it comfortably reaches (within
    // 90 % of the arm) with the butt at the shoulder: closer to the grip for short arms.
    ScriptBuilder& b = c.b;
    const int sup = 1 - c.dom;
    const double sign = c.dom == kLeft ? -1.0 : 1.0;
    // A rifle shooter stands bladed: the torso turned (support shoulder forward) throughout.
    b.pose().spine = Vector3d(deg(4), 0, -sign * deg(25));  // as perform_aim has it
    const Pose aim = aim_pose(c, 0.0);
    const Vector3d shoulder = b.shoulder(b.pose(), sup);
    b.pose().spine = Vector3d(0, 0, -sign * deg(25));
    const Grasp g0 = grasp_for(c.obj, true, sup, c.spec.subject.left_handed);
    for (int i = 0; i <= 12; ++i) {
      Grasp g = g0;
      g.point.x() -= 0.01 * i;  // the gun's axis is +X at rest and in use
      c.hio[sup] = hand_in_object(g, sup, b.rig());
      if (((aim * *c.hio[sup]).position - shoulder).norm() <= 0.9 * b.arm_reach()) break;
    }
  }
  // Low ready: the aim pose lowered and pointed at the floor ahead, by 40 degrees or as much
  // less as keeps the hands within reach (90 %) of the standing shoulders.
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const Pose aim = aim_pose(c, 0.0);
  const Pose pivot = H * Pose{Vector3d(0, 0, b.stand_height() + 0.3), Quaterniond::Identity()};
  const Vector3d lat_axis = H.orientation * Vector3d::UnitY();
  const auto sh = shoulders(c, b.pose());
  Pose low;
  for (int i = 0; i <= 8; ++i) {
    const Quaterniond down(AngleAxisd(deg(40 - 5 * i), lat_axis));
    low = Pose{pivot.position + down * (aim.position - pivot.position), down * aim.orientation};
    if (reach_excess(c, sh, low, c.hio, 0.9) <= 0) break;
  }
  start_held(c, low, c.hio);
}

// ---- step over ------------------------------------------------------------------------

void perform_step_over(MotionCtx& c) {
  ScriptBuilder& b = c.b;
  const Pose H = b.heading_frame();
  const Vector3d rel = H.inverse().apply(c.obj_world.position);
  const double depth = depth_along(c.obj, c.spin);
  std::vector<Obstacle> obs;
  if (c.obj.name == "hula_hoop") {
    const double r = 0.464, w = 0.028;
    obs.push_back({rel.x() - r, rel.x() - r + w, 0.028});
    obs.push_back({rel.x() + r - w, rel.x() + r, 0.028});
  } else {
    obs.push_back({rel.x() - depth, rel.x() + depth, c.obj.half_extent.z()});
  }
  const double end = rel.x() + depth + 0.8;
  const Vector3d h = b.heading();
  const auto res = b.walk(Vector3d(h.x() + end * std::cos(h.z()), h.y() + end * std::sin(h.z()), h.z()),
                          0.0, obs);
  b.hold(0.1);
  b.segment("step_over", res.first_lift, res.last_land);
}

}  // namespace

const MotionVariant& motion_variant(const std::string& name) {
  static const std::vector<MotionVariant>* all = [] {
    auto* v = new std::vector<MotionVariant>;
    v->push_back({"pick_floor", InteractionClass::pick_up, false,
                  [](MotionCtx& c) { return place_floor(c, c.spec.squat ? 0.16 : 0.07, true); }, {},
                  [](MotionCtx& c) {
                    const double t0 = c.b.now();
                    do_pick(c, c.spec.two_hands);
                    c.b.segment("pick_up", t0, c.b.now(), "floor");
                  }});
    v->push_back({"pick_table", InteractionClass::pick_up, false,
                  [](MotionCtx& c) {
                    c.spin = spin_for(c, designed_spin(c.obj.name));
                    return stance_object(depth_along(c.obj, c.spin) + 0.42 + c.slack,
                                         c.spec.object_offset, kTableHeight, c.spin);
                  },
                  {},
                  [](MotionCtx& c) {
                    const double t0 = c.b.now();
                    c.spec.squat = false;
                    do_pick(c, c.spec.two_hands);
                    c.b.segment("pick_up", t0, c.b.now(), "table");
                  }});
    v->push_back({"put_floor", InteractionClass::put_down, true, {}, setup_front, [](MotionCtx& c) {
                    ScriptBuilder& b = c.b;
                    const double gap = c.spec.squat ? 0.16 : 0.07;
                    const Pose target = b.heading_frame() *
                                        place_floor(c, gap, true);
                    const double t0 = b.now();
                    do_place(c, target);
                    b.segment("put_down", t0, b.now(), "floor");
                  }});
    v->push_back({"pick_side", InteractionClass::pick_up, false, beside_foot, {}, [](MotionCtx& c) {
                    const double t0 = c.b.now();
                    c.spec.two_hands = false;
                    do_pick_with(c, side_carry_hands(c), carry_side_pose);
                    c.b.segment("pick_up", t0, c.b.now(), "side");
                  }});
    v->push_back({"put_side", InteractionClass::put_down, true, {}, setup_side, [](MotionCtx& c) {
                    const Pose target = c.b.heading_frame() * beside_foot(c);
                    const double t0 = c.b.now();
                    do_place(c, target);
                    c.b.segment("put_down", t0, c.b.now(), "side");
                  }});
    v->push_back({"carry_side", InteractionClass::hold, true, {}, setup_side,
                  [](MotionCtx& c) { perform_carry_walk(c, "hold"); }});
    v->push_back({"carry_front", InteractionClass::hold, true, {}, setup_front,
                  [](MotionCtx& c) { perform_carry_walk(c, "hold"); }});
    v->push_back({"carry_shoulder", InteractionClass::hold, true, {}, setup_shoulder,
                  [](MotionCtx& c) { perform_carry_walk(c, "hold"); }});
    v->push_back({"sweep", InteractionClass::hold, true, {}, setup_sweep, perform_sweep});
    v->push_back({"hula", InteractionClass::hold, true, {}, setup_hula,
                  [](MotionCtx& c) { perform_hula(c, make_hula_plan(c)); }});
    v->push_back({"aim", InteractionClass::hold, true, {}, setup_aim, perform_aim});
    v->push_back({"step_over", InteractionClass::step_over, false,
                  [](MotionCtx& c) {
                    c.spin = spin_for(c, 0.0);
                    const double fwd = 0.9 + depth_along(c.obj, c.spin) + c.slack;
                    return stance_object(fwd, 0.0, 0.0, c.spin);
                  },
                  {}, perform_step_over});
    add_other_variants(*v);
    return v;
  }();
  for (const auto& m : *all)
    if (m.name == name) return m;
  throw BisectorError("unknown synthetic motion variant '" + name + "'");
}

}  // namespace bisector::synth
