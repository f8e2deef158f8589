// Props for body-only captures: see prop.h.
#include <bisector/synth/prop.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace bisector::synth {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// How close to the floor an object counts as resting on it, and the step of the checks along
// a bone's axis.
constexpr double kFloorSnap = 0.05;  // m
constexpr double kAxisStep = 0.02;   // m
constexpr double kObstacleMargin = 0.02;  // m, clearance a fitted obstacle keeps from the body

ObjectModel scaled(const ObjectModel& m, double s) {
  ObjectModel o = m;
  for (auto& p : o.parts) {
    p.pose.position *= s;
    p.size *= s;
  }
  for (Grasp* g : {&o.one_hand, &o.two_left, &o.two_right}) g->point *= s;
  if (o.lift) o.lift->point *= s;
  for (auto& sp : o.sensors) sp.position *= s;
  o.use_in_rest.position *= s;
  o.half_extent *= s;
  o.seat_height *= s;
  return o;
}

Quaterniond yaw_rotation(double yaw) {
  return Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
}
double heading(const Vector3d& v) { return std::atan2(v.y(), v.x()); }
Vector3d horizontal(Vector3d v) {
  v.z() = 0;
  return v;
}

struct Body {
  const RigConfig* rig = nullptr;
  std::vector<std::array<Pose, kBoneCount>> frames;  // from first_frame

  const Pose& bone(int i, Bone b) const { return frames[i][static_cast<int>(b)]; }
  double radius(Bone b) const { return rig->bone(b).radius; }
  double length(Bone b) const { return rig->bone(b).length; }
  Vector3d point(int i, Bone b, double along) const {
    return bone(i, b).apply(Vector3d(0, along * length(b), 0));
  }
  Vector3d centre(int i, Bone b) const { return point(i, b, 0.5); }
};

// The lowest point of the object's mesh at pose `p` (z, metres).
double lowest(const TriMesh& mesh, const Pose& p) {
  double z = 1e300;
  for (const auto& v : mesh.vertices) z = std::min(z, p.apply(v).z());
  return z;
}

// Penetration of bone b into the object at pose `obj` (metres, > 0 inside), sampled along the
// bone's axis: radius minus the axis point's distance to the surface.
double bone_depth(const Body& body, int i, Bone b, const ObjectModel& m, const Pose& obj) {
  const Pose inv = obj.inverse();
  const double len = body.length(b);
  const int steps = std::max(2, static_cast<int>(std::ceil(len / kAxisStep)));
  double worst = -1e300;
  for (int k = 0; k <= steps; ++k) {
    const Vector3d p = inv.apply(body.point(i, b, static_cast<double>(k) / steps));
    worst = std::max(worst, body.radius(b) - object_sdf(m, p));
  }
  return worst;
}

// The hands' frame of a two-handed hold: origin between the hand centres, +Y from the right
// hand to the left, +Z the world's up made orthogonal to it.
Pose hands_frame(const Body& body, int i) {
  const Vector3d l = body.centre(i, Bone::left_hand), r = body.centre(i, Bone::right_hand);
  Vector3d y = l - r;
  if (y.norm() < 1e-9) y = Vector3d::UnitY();
  y.normalize();
  Vector3d z = Vector3d::UnitZ() - y.z() * y;
  if (z.norm() < 1e-6) z = Vector3d::UnitX();
  z.normalize();
  Eigen::Matrix3d rot;
  rot.col(0) = y.cross(z);
  rot.col(1) = y;
  rot.col(2) = z;
  return {0.5 * (l + r), Quaterniond(rot).normalized()};
}

// The subject's facing direction at frame i: the torso's anterior axis on the floor.
Vector3d facing(const Body& body, int i) {
  Vector3d f = horizontal(body.bone(i, Bone::torso).orientation * Vector3d::UnitZ());
  if (f.norm() < 1e-6) f = Vector3d::UnitX();
  return f.normalized();
}

// The object levelled (yaw only) and set down: on the floor if it is within kFloorSnap of it
// (or below it), else on a support at its height. Returns the support height.
double come_to_rest(const TriMesh& mesh, Pose& p) {
  const Vector3d x = horizontal(p.orientation * Vector3d::UnitX());
  p.orientation = yaw_rotation(x.norm() > 1e-9 ? heading(x) : 0.0);
  const double low = lowest(mesh, p);
  if (low < kFloorSnap) {
    p.position.z() -= low;
    return 0.0;
  }
  return low;
}

struct Context {
  const replay::BvhImporter& imp;
  const PropRequest& req;
  Body body;
  int first = 0;
  int count = 0;
  int local(int bvh_frame) const { return bvh_frame - first; }
};

Result<Prop> script_carry(Context& c, const ObjectModel& base) {
  const PropRequest& req = c.req;
  const Body& body = c.body;
  const int g = c.local(req.frame);
  const int r = req.release < 0 ? c.count - 1 : c.local(req.release);
  if (r <= g)
    return Error{fmt::format("the release frame {} must come after the grasp frame {}", req.release,
                             req.frame),
                 {}, {}, {}};
  const bool two = req.hands == PropHands::both;
  if (two && base.one_handed_only)
    return Error{"'" + base.name + "' is held with one hand only: give --hands left or right", {}, {}, {}};
  if (!two && base.two_handed_only)
    return Error{"'" + base.name + "' is held with two hands only: give --hands both", {}, {}, {}};
  const Bone hand = req.hands == PropHands::left ? Bone::left_hand : Bone::right_hand;

  Prop prop;
  PropReport& rep = prop.report;
  double s = req.fit ? 1.0 : req.scale;
  Pose obj;  // at the grasp frame, before scaling is final
  if (two) {
    // Contact points on the hands' inner sides, the object's grasp points onto them.
    const Vector3d cl0 = body.centre(g, Bone::left_hand), cr0 = body.centre(g, Bone::right_hand);
    const Vector3d across = (cl0 - cr0).normalized();
    const Vector3d cl = cl0 - body.radius(Bone::left_hand) * across;
    const Vector3d cr = cr0 + body.radius(Bone::right_hand) * across;
    const Vector3d gl = base.two_left.point, gr = base.two_right.point;
    const double span_g = horizontal(gl - gr).norm();
    if (span_g < 1e-6) return Error{"'" + base.name + "' has no two-handed grasp span", {}, {}, {}};
    if (req.fit) {
      // The hands' span while they hold it: real hands never keep one span, so the box is
      // sized to the middle of its range over the hold (10th to 90th percentile), which keeps
      // the worst gap or squeeze of each hand to a quarter of that range.
      std::vector<double> spans;
      for (int i = g; i <= r; ++i) {
        const Vector3d l = body.centre(i, Bone::left_hand), rr = body.centre(i, Bone::right_hand);
        spans.push_back(horizontal(l - rr).norm() - body.radius(Bone::left_hand) - body.radius(Bone::right_hand));
      }
      std::sort(spans.begin(), spans.end());
      const double lo = spans[spans.size() / 10], hi = spans[spans.size() * 9 / 10];
      rep.span_range = hi - lo;
      s = 0.5 * (lo + hi) / span_g;
      if (s < 0.4 || s > 2.5)
        return Error{fmt::format("while held (frames {}..{}) the hands are {:.2f} m apart, which would "
                                 "make a '{}' {:.2f} times its size: are the grasp and release frames right?",
                                 req.frame, c.first + r, s * span_g, base.name, s),
                     {}, {}, {}};
    }
    const double yaw = heading(cl - cr) - heading(gl - gr);
    obj.orientation = yaw_rotation(yaw);
    obj.position = 0.5 * (cl + cr) - obj.orientation * (s * 0.5 * (gl + gr));
  } else {
    // One hand: a grasp from above (normal up) lies under the palm, the object facing away
    // from the body; a grasp on a side has the object on the far side of the hand from the
    // body's midline (a bin carried by its rim at the side).
    const Grasp& gr = base.one_hand;
    const Vector3d centre = body.centre(g, hand);
    const Vector3d n_h = horizontal(gr.normal);
    double yaw = heading(facing(body, g));
    if (n_h.norm() > 0.5) {
      Vector3d out = horizontal(centre - body.bone(g, Bone::torso).position);
      if (out.norm() < 1e-6) out = facing(body, g);
      yaw = heading(out) - heading(n_h);
    }
    obj.orientation = yaw_rotation(yaw);
    const Vector3d contact = centre - body.radius(hand) * (obj.orientation * gr.normal);
    if (req.fit && gr.point.z() > 1e-6) s = std::clamp(contact.z() / gr.point.z(), 0.4, 1.5);
    obj.position = contact - obj.orientation * (s * gr.point);
  }
  prop.model = scaled(base, s);
  rep.scale = s;
  const TriMesh mesh = object_mesh(prop.model);

  // Before the grasp: at rest where the hands find it (levelled; on the floor or a support).
  Pose rest0 = obj;
  rep.support_before = come_to_rest(mesh, rest0);
  if ((rest0.position - obj.position).norm() > 1e-6)
    rep.notes.push_back(fmt::format("the grasp is {:.3f} m {} the object's grasp height", 
                                    std::abs(rest0.position.z() - obj.position.z()),
                                    rest0.position.z() > obj.position.z() ? "below" : "above"));
  if (rep.support_before > 0)
    rep.notes.push_back(fmt::format("before the grasp the object rests on a support {:.2f} m high",
                                    rep.support_before));

  // Held: rigid with the hands' frame (two hands) or the hand (one).
  auto holder = [&](int i) { return two ? hands_frame(body, i) : body.bone(i, hand); };
  auto script = [&](const Pose& rest) {
    const Pose grip = holder(g).inverse() * rest;
    prop.world.resize(static_cast<size_t>(c.count));
    for (int i = 0; i < c.count; ++i) {
      if (i < g) prop.world[i] = rest;
      else if (i <= r) prop.world[i] = holder(i) * grip;
    }
  };
  script(rest0);
  if (two) {
    // Real hands take a box where it clears the body, not always mid-side: slide the object
    // away from the body (along its depth, the hands staying on its sides) while that lessens
    // how deep the body (other than the holding arms) goes into it while held.
    auto held_depth = [&] {
      double worst = 0.0;
      for (int i = g; i <= r; i += 2)
        for (int k = 0; k < kBoneCount; ++k) {
          const Bone b = static_cast<Bone>(k);
          if (b == Bone::left_hand || b == Bone::right_hand || b == Bone::left_forearm ||
              b == Bone::right_forearm)
            continue;
          worst = std::max(worst, bone_depth(body, i, b, prop.model, prop.world[i]));
        }
      return worst;
    };
    const double reach = std::max(0.0, prop.model.half_extent.x() - 0.02);
    double best = held_depth(), best_slide = 0.0;
    for (double slide = 0.01; slide <= reach + 1e-9 && best > 0.005; slide += 0.01) {
      Pose moved = rest0;
      moved.position += rest0.orientation * Vector3d(slide, 0, 0);
      script(moved);
      const double d = held_depth();
      if (d < best - 1e-4) best = d, best_slide = slide;
    }
    rest0.position += rest0.orientation * Vector3d(best_slide, 0, 0);
    script(rest0);
    if (best_slide > 0)
      rep.notes.push_back(fmt::format("held {:.0f} mm behind its middle, clear of the body", 1000 * best_slide));
  }
  Pose rest1 = prop.world[r];
  rep.support_after = come_to_rest(mesh, rest1);
  rep.release_jump = (rest1.position - prop.world[r].position).norm();
  for (int i = r + 1; i < c.count; ++i) prop.world[i] = rest1;
  if (rep.support_after > 0)
    rep.notes.push_back(fmt::format("after the release the object rests on a support {:.2f} m high",
                                    rep.support_after));

  // How well the hands hold it.
  for (int i = g; i <= r; ++i) {
    const Pose inv = prop.world[i].inverse();
    for (Bone h : {Bone::left_hand, Bone::right_hand}) {
      if (!two && h != hand) continue;
      const double gap = object_sdf(prop.model, inv.apply(body.centre(i, h))) - body.radius(h);
      rep.max_hand_gap = std::max(rep.max_hand_gap, gap);
    }
  }
  return prop;
}

Result<Prop> script_obstacle(Context& c, const ObjectModel& base) {
  const Body& body = c.body;
  const int f = c.local(c.req.frame);
  const Vector3d la = body.bone(f, Bone::left_foot).position;
  const Vector3d ra = body.bone(f, Bone::right_foot).position;
  Bone foot = c.req.foot == PropFoot::left    ? Bone::left_foot
              : c.req.foot == PropFoot::right ? Bone::right_foot
              : la.z() > ra.z()               ? Bone::left_foot
                                              : Bone::right_foot;
  // Direction of travel: the pelvis over +-0.25 s around the crossing.
  const int dt = std::max(1, static_cast<int>(0.25 / c.imp.clip().frame_time));
  const int a = std::max(0, f - dt), b = std::min(c.count - 1, f + dt);
  Vector3d travel = horizontal(body.bone(b, Bone::torso).position - body.bone(a, Bone::torso).position);
  if (travel.norm() < 0.05) travel = facing(body, f);
  Pose obj;
  obj.orientation = yaw_rotation(heading(travel));
  obj.position = horizontal(body.centre(f, foot));
  Prop prop;

  struct Approach {
    double gap = 1e300;
    Bone bone = Bone::head;
    int frame = 0;
  };
  // Frames whose pelvis is this far (horizontally) from the obstacle cannot touch it.
  const double reach = 1.3 + base.half_extent.head<2>().norm();
  auto clearance = [&](const ObjectModel& m, const Pose& at) {
    Approach a;
    for (int i = 0; i < c.count; ++i) {
      if (horizontal(body.bone(i, Bone::torso).position - at.position).norm() > reach) continue;
      for (int k = 0; k < kBoneCount; ++k) {
        const double gap = -bone_depth(body, i, static_cast<Bone>(k), m, at);
        if (gap < a.gap) a = {gap, static_cast<Bone>(k), c.first + i};
      }
    }
    return a;
  };
  double s = c.req.fit ? 1.0 : c.req.scale;
  if (c.req.fit && clearance(base, obj).gap < kObstacleMargin) {
    // The largest obstacle the whole body clears by the margin: along the walk within 0.4 m of
    // the swing foot (at its highest the foot is often beside the stance foot, not yet over
    // the obstacle), the scale by bisection at each place.
    const Vector3d dir = travel.normalized();
    const Pose at_foot = obj;
    double best = 0.0;
    Approach worst_at_foot = clearance(scaled(base, 0.1), at_foot);
    for (int k = 0; k <= 20; ++k) {
      const double along = (k % 2 ? 1 : -1) * 0.04 * ((k + 1) / 2);  // 0, +-4 cm, ...
      Pose at = at_foot;
      at.position += along * dir;
      double lo = 0.1, hi = 1.0;
      if (clearance(scaled(base, lo), at).gap < kObstacleMargin) continue;
      if (clearance(base, at).gap >= kObstacleMargin) lo = 1.0;
      for (int it = 0; it < 10 && lo < 1.0; ++it) {
        const double mid = 0.5 * (lo + hi);
        (clearance(scaled(base, mid), at).gap >= kObstacleMargin ? lo : hi) = mid;
      }
      if (lo > best + 1e-6) best = lo, obj = at;
    }
    if (best == 0.0)
      return Error{fmt::format("no '{}' fits under the {} near frame {}: the {} comes within {:.0f} mm "
                               "of even a tenth of it at frame {}",
                               base.name, bone_name(foot), c.req.frame, bone_name(worst_at_foot.bone),
                               std::max(0.0, worst_at_foot.gap) * 1000, worst_at_foot.frame),
                   {}, {}, {}};
    s = best;
    const double moved = (obj.position - at_foot.position).norm();
    if (moved > 1e-6)
      prop.report.notes.push_back(fmt::format("{:.0f} mm {} along the walk from under the foot", 1000 * moved,
                                              (obj.position - at_foot.position).dot(dir) > 0 ? "further" : "back"));
  }
  prop.model = scaled(base, s);
  prop.report.scale = s;
  prop.report.clearance = clearance(prop.model, obj).gap;
  prop.world.assign(static_cast<size_t>(c.count), obj);
  prop.report.notes.push_back(fmt::format("for the {}'s crossing at frame {}", bone_name(foot), c.req.frame));
  return prop;
}

Result<Prop> script_seat(Context& c, const ObjectModel& base) {
  const Body& body = c.body;
  const int f = c.local(c.req.frame);
  if (!(base.seat_height > 0))
    return Error{"'" + base.name + "' has no seat: use a box or a chair", {}, {}, {}};
  // The seat's top meets the thighs' undersides over their proximal halves.
  double top = 1e300;
  Vector3d under = Vector3d::Zero();
  for (Bone t : {Bone::left_thigh, Bone::right_thigh}) {
    for (double u : {0.1, 0.25, 0.4}) top = std::min(top, body.point(f, t, u).z() - body.radius(t));
    under += 0.5 * body.point(f, t, 0.3);
  }
  // Seated: both thighs closer to horizontal than to vertical, above the floor.
  double steepest = 0.0;
  for (Bone t : {Bone::left_thigh, Bone::right_thigh})
    steepest = std::max(steepest, std::abs((body.bone(f, t).orientation * Vector3d::UnitY()).z()));
  if (!(top > 0.1) || steepest > std::sqrt(0.5))
    return Error{fmt::format("at frame {} the thighs are {:.2f} m above the floor and {:.0f} degrees from "
                             "horizontal: not seated",
                             c.req.frame, top, std::asin(std::min(1.0, steepest)) * 180 / M_PI),
                 {}, {}, {}};
  const double s = c.req.fit ? std::clamp(top / base.seat_height, 0.4, 2.5) : c.req.scale;
  Pose obj;
  // Seated, the subject faces the seat's -X (a chair's back is at +X).
  obj.orientation = yaw_rotation(heading(-facing(body, f)));
  obj.position = horizontal(under);
  Prop prop;
  prop.model = scaled(base, s);
  prop.report.scale = s;
  prop.world.assign(static_cast<size_t>(c.count), obj);
  prop.report.notes.push_back(fmt::format("seat top {:.2f} m", s * base.seat_height));
  return prop;
}

}  // namespace

Result<Prop> make_prop(const replay::BvhImporter& imp, const PropRequest& req) {
  const ObjectModel* base = nullptr;
  try {
    base = &object_model(req.object);
  } catch (const BisectorError&) {
    std::string names;
    for (const auto& n : object_names()) names += (names.empty() ? "" : ", ") + n;
    return Error{"unknown object '" + req.object + "' (one of " + names + ")", {}, {}, {}};
  }
  if (!req.fit && !(req.scale > 0)) return Error{"the object scale must be positive", {}, {}, {}};
  Context c{imp, req, {}, imp.first_frame(), imp.clip().frame_count - imp.first_frame()};
  auto in_clip = [&](int f) { return f >= c.first && f < imp.clip().frame_count; };
  if (!in_clip(req.frame))
    return Error{fmt::format("frame {} is outside the clip's frames {}..{}", req.frame, c.first,
                             imp.clip().frame_count - 1),
                 {}, {}, {}};
  if (req.release >= 0 && !in_clip(req.release))
    return Error{fmt::format("release frame {} is outside the clip's frames {}..{}", req.release,
                             c.first, imp.clip().frame_count - 1),
                 {}, {}, {}};
  c.body.rig = &imp.rig();
  c.body.frames.resize(static_cast<size_t>(c.count));
  std::vector<Pose> scratch;
  for (int i = 0; i < c.count; ++i) imp.bone_poses(c.first + i, c.body.frames[i], scratch);

  Result<Prop> made = req.kind == PropKind::carry      ? script_carry(c, *base)
                      : req.kind == PropKind::obstacle ? script_obstacle(c, *base)
                                                       : script_seat(c, *base);
  if (!made) return made;
  Prop& p = *made;
  p.first_frame = c.first;

  // Checks over the whole clip: the lowest object point, and the body inside the object.
  const TriMesh mesh = object_mesh(p.model);
  p.report.lowest_point = 1e300;
  const int g = c.local(req.frame);
  const int r = req.release < 0 ? c.count - 1 : c.local(req.release);
  for (int i = 0; i < c.count; ++i) {
    p.report.lowest_point = std::min(p.report.lowest_point, lowest(mesh, p.world[i]));
    const bool holding = req.kind == PropKind::carry && i >= g && i <= r;
    for (int k = 0; k < kBoneCount; ++k) {
      const Bone b = static_cast<Bone>(k);
      const bool left = b == Bone::left_hand || b == Bone::left_forearm;
      const bool right = b == Bone::right_hand || b == Bone::right_forearm;
      if (holding && ((left && req.hands != PropHands::right) || (right && req.hands != PropHands::left)))
        continue;
      const double d = bone_depth(c.body, i, b, p.model, p.world[i]);
      if (d > p.report.max_penetration) {
        p.report.max_penetration = d;
        p.report.penetration_bone = std::string(bone_name(b));
        p.report.penetration_frame = c.first + i;
      }
    }
  }
  return made;
}

std::string prop_track_csv(const replay::BvhImporter& imp, const Prop& p) {
  std::string out = "frame,x,y,z,qw,qx,qy,qz\n";
  for (size_t i = 0; i < p.world.size(); ++i) {
    const Pose f = imp.to_file(p.world[i]);
    const Quaterniond& q = f.orientation;
    out += fmt::format("{},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.9f}\n",
                       p.first_frame + static_cast<int>(i), f.position.x(), f.position.y(),
                       f.position.z(), q.w(), q.x(), q.y(), q.z());
  }
  return out;
}

std::string prop_mesh_obj(const replay::BvhImporter& imp, const Prop& p) {
  // The object frame is the world frame's orientation up to the BVH's axes: the mesh is written
  // in object coordinates, so only the unit changes.
  ObjectModel m = scaled(p.model, 1.0 / imp.scale());
  m.name = p.model.name;
  return object_obj_text(m);
}

Result<PropKind> parse_prop_kind(const std::string& s) {
  if (s == "carry") return PropKind::carry;
  if (s == "obstacle") return PropKind::obstacle;
  if (s == "seat") return PropKind::seat;
  return Error{"prop kind must be carry, obstacle or seat, not '" + s + "'", {}, {}, {}};
}
Result<PropHands> parse_prop_hands(const std::string& s) {
  if (s == "both") return PropHands::both;
  if (s == "left") return PropHands::left;
  if (s == "right") return PropHands::right;
  return Error{"hands must be both, left or right, not '" + s + "'", {}, {}, {}};
}
Result<PropFoot> parse_prop_foot(const std::string& s) {
  if (s == "auto") return PropFoot::automatic;
  if (s == "left") return PropFoot::left;
  if (s == "right") return PropFoot::right;
  return Error{"foot must be auto, left or right, not '" + s + "'", {}, {}, {}};
}

}  // namespace bisector::synth
