// The object catalogue of the synthetic dataset: sizes, parts, grasps and sensor placements.
// Sizes are everyday ones (a 55 cm wheelie-less bin, a 72 cm table, ...); see
// docs/synthetic-dataset.md for the table.
#include <bisector/synth/objects.h>

#include <bisector/result.h>

#include <Eigen/Geometry>
#include <map>

namespace bisector::synth {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

Pose at(double x, double y, double z, Quaterniond q = Quaterniond::Identity()) {
  return {Vector3d(x, y, z), q};
}
Quaterniond rot_x(double deg) { return Quaterniond(AngleAxisd(deg * M_PI / 180, Vector3d::UnitX())); }
Quaterniond rot_y(double deg) { return Quaterniond(AngleAxisd(deg * M_PI / 180, Vector3d::UnitY())); }

Primitive box(const Pose& p, double hx, double hy, double hz) {
  return {Primitive::Kind::box, p, Vector3d(hx, hy, hz)};
}
Primitive cylinder(const Pose& p, double r, double hh) {
  return {Primitive::Kind::cylinder, p, Vector3d(r, 0, hh)};
}
Primitive annulus(const Pose& p, double ro, double ri, double hh) {
  return {Primitive::Kind::annulus, p, Vector3d(ro, ri, hh)};
}
Primitive torus(const Pose& p, double big_r, double small_r) {
  return {Primitive::Kind::torus, p, Vector3d(big_r, small_r, 0)};
}
Primitive sphere(const Pose& p, double r) { return {Primitive::Kind::sphere, p, Vector3d(r, 0, 0)}; }

Grasp grasp(Vector3d p, Vector3d n, Vector3d f) { return {p, n.normalized(), f.normalized()}; }
Grasp mirror(const Grasp& g) {
  Grasp m = g;
  m.point.y() = -m.point.y();
  m.normal.y() = -m.normal.y();
  m.fingers.y() = -m.fingers.y();
  return m;
}

// Moves an object designed in a "use" frame (guns: barrel +X, grip -Z) into its resting
// frame by `t` (rest-from-design).
void transform_all(ObjectModel& m, const Pose& t) {
  for (auto& p : m.parts) p.pose = t * p.pose;
  for (Grasp* g : {&m.one_hand, &m.two_left, &m.two_right}) {
    g->point = t.apply(g->point);
    g->normal = t.orientation * g->normal;
    g->fingers = t.orientation * g->fingers;
  }
  for (auto& s : m.sensors) s = t * s;
  m.use_in_rest = t;
}

ObjectModel make_large_bin() {
  ObjectModel m;
  m.name = "large_bin";
  m.parts = {annulus(at(0, 0, 0.28), 0.23, 0.22, 0.27), cylinder(at(0, 0, 0.005), 0.23, 0.005),
             torus(at(0, 0, 0.55), 0.225, 0.012)};
  m.half_extent = {0.237, 0.237, 0.562};
  m.symmetry = 0;
  m.two_right = grasp({0, -0.237, 0.51}, {0, -1, 0}, {0, 0, -1});
  m.two_left = mirror(m.two_right);
  m.one_hand = m.two_right;
  m.sensors = {at(0.23, 0, 0.35), at(-0.163, 0.163, 0.20)};
  return m;
}

ObjectModel make_small_bin() {
  ObjectModel m;
  m.name = "small_bin";
  m.parts = {box(at(0, 0, 0.004), 0.16, 0.13, 0.004), box(at(0.156, 0, 0.146), 0.004, 0.13, 0.138),
             box(at(-0.156, 0, 0.146), 0.004, 0.13, 0.138),
             box(at(0, 0.126, 0.146), 0.152, 0.004, 0.138),
             box(at(0, -0.126, 0.146), 0.152, 0.004, 0.138)};
  m.half_extent = {0.16, 0.13, 0.284};
  m.symmetry = 2;
  m.two_right = grasp({0, -0.13, 0.245}, {0, -1, 0}, {0, 0, -1});
  m.two_left = mirror(m.two_right);
  m.one_hand = m.two_right;
  m.sensors = {at(0.16, 0, 0.2), at(-0.16, 0.05, 0.1)};
  return m;
}

ObjectModel make_box() {
  ObjectModel m;
  m.name = "box";
  m.parts = {box(at(0, 0, 0.14), 0.15, 0.20, 0.14)};
  m.half_extent = {0.15, 0.20, 0.28};
  m.symmetry = 2;
  m.seat_height = 0.28;
  m.two_right = grasp({0, -0.20, 0.215}, {0, -1, 0}, {0, 0, -1});
  m.two_left = mirror(m.two_right);
  m.one_hand = m.two_right;
  m.two_handed_only = true;
  m.sensors = {at(0.1, 0, 0.28), at(-0.1, 0, 0.28)};
  return m;
}

ObjectModel make_chair() {
  ObjectModel m;
  m.name = "chair";
  m.parts = {box(at(0, 0, 0.445), 0.22, 0.22, 0.015)};
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) m.parts.push_back(box(at(sx * 0.195, sy * 0.195, 0.215), 0.0175, 0.0175, 0.215));
  // Backrest at +X (the far side for a subject approaching from -X).
  for (double sy : {-1.0, 1.0}) m.parts.push_back(box(at(0.195, sy * 0.195, 0.69), 0.0175, 0.0175, 0.23));
  m.parts.push_back(box(at(0.195, 0, 0.80), 0.012, 0.18, 0.10));
  m.half_extent = {0.22, 0.22, 0.92};
  m.symmetry = 1;
  m.seat_height = 0.46;
  m.two_right = grasp({-0.02, -0.22, 0.45}, {0, -1, 0}, {0, 0, -1});
  m.two_left = mirror(m.two_right);
  m.one_hand = grasp({0.195, -0.05, 0.92}, {0, 0, 1}, {1, 0, 0});
  m.sensors = {at(0, 0, 0.43), at(0.195, 0, 0.90)};
  return m;
}

ObjectModel make_table() {
  ObjectModel m;
  m.name = "table";
  m.parts = {box(at(0, 0, 0.715), 0.30, 0.50, 0.015)};
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) m.parts.push_back(box(at(sx * 0.26, sy * 0.46, 0.35), 0.02, 0.02, 0.35));
  m.half_extent = {0.30, 0.50, 0.73};
  m.symmetry = 2;
  m.seat_height = 0.73;
  m.two_right = grasp({-0.24, -0.30, 0.70}, {0, 0, -1}, {1, 0, 0});
  m.two_left = mirror(m.two_right);
  m.one_hand = m.two_right;
  m.two_handed_only = true;
  m.sensors = {at(0.2, 0.3, 0.70), at(-0.2, -0.3, 0.70)};
  return m;
}

ObjectModel make_broom() {
  ObjectModel m;
  m.name = "broom";
  // Lying on the floor: stick along X, head (with bristles) at +X.
  m.parts = {cylinder(at(-0.04, 0, 0.035, rot_y(90)), 0.012, 0.62),
             box(at(0.61, 0, 0.045), 0.03, 0.15, 0.025), box(at(0.61, 0, 0.01), 0.028, 0.14, 0.01)};
  m.half_extent = {0.66, 0.15, 0.07};
  m.symmetry = 1;
  m.one_hand = grasp({-0.35, 0, 0.047}, {0, 0, 1}, {0, 1, 0});
  m.two_left = grasp({-0.55, 0, 0.047}, {0, 0, 1}, {0, -1, 0});
  m.two_right = grasp({-0.15, 0, 0.047}, {0, 0, 1}, {0, 1, 0});
  m.sensors = {at(-0.5, 0, 0.047), at(0.61, 0, 0.07)};
  return m;
}

ObjectModel make_tube() {
  ObjectModel m;
  m.name = "tube";
  // A cardboard tube lying along Y (across the approach direction).
  m.parts = {annulus(at(0, 0, 0.05, rot_x(90)), 0.05, 0.044, 0.5)};
  m.half_extent = {0.05, 0.5, 0.10};
  m.symmetry = 2;
  m.two_right = grasp({0, -0.28, 0.10}, {0, 0, 1}, {1, 0, 0});
  m.two_left = mirror(m.two_right);
  m.one_hand = grasp({0, 0.0, 0.10}, {0, 0, 1}, {1, 0, 0});
  m.sensors = {at(0, 0.45, 0.10), at(0, -0.45, 0.05)};
  return m;
}

ObjectModel make_hula_hoop() {
  ObjectModel m;
  m.name = "hula_hoop";
  m.parts = {torus(at(0, 0, 0.014), 0.45, 0.014)};
  m.half_extent = {0.464, 0.464, 0.028};
  m.symmetry = 0;
  // Two hands on the near side of the ring, 40 degrees either side of the subject's line,
  // fingers over the tube towards the centre.
  const double a = -140 * M_PI / 180;
  m.two_right = grasp({0.45 * std::cos(a), 0.45 * std::sin(a), 0.028}, {0, 0, 1}, {-std::cos(a), -std::sin(a), 0});
  m.two_left = mirror(m.two_right);
  m.one_hand = grasp({-0.45, 0, 0.028}, {0, 0, 1}, {1, 0, 0});
  m.sensors = {at(0.45, 0, 0.028), at(0, 0.45, 0.028)};
  return m;
}

ObjectModel make_pistol() {
  ObjectModel m;
  m.name = "pistol";
  // Designed upright (barrel +X, grip down), then laid on its side.
  m.parts = {box(at(0.02, 0, 0.0175), 0.09, 0.015, 0.0175),
             box(at(-0.045, 0, -0.05, rot_y(-15)), 0.016, 0.0125, 0.05)};
  m.one_hand = grasp({-0.05, -0.0125, -0.045}, {0, -1, 0}, {1, 0, -0.25});
  m.two_right = m.one_hand;
  m.two_left = mirror(m.one_hand);  // (mirrored in the use frame, before the rest transform)
  m.sensors = {at(0.0, 0, 0.035), at(-0.05, 0.0125, -0.06)};
  transform_all(m, Pose{Vector3d(0, -0.03, 0.015), rot_x(90)});
  // At rest: the palm on the slide's upper side, fingers along the barrel.
  m.lift = grasp({0.0, -0.0475, 0.03}, {0, 0, 1}, {1, 0, 0});
  m.half_extent = {0.11, 0.07, 0.03};
  m.symmetry = 1;
  m.one_handed_only = false;
  return m;
}

ObjectModel make_rifle() {
  ObjectModel m;
  m.name = "rifle";
  m.parts = {box(at(-0.23, 0, -0.02), 0.15, 0.022, 0.055), box(at(0.07, 0, 0.0), 0.15, 0.022, 0.035),
             cylinder(at(0.40, 0, 0.01, rot_y(90)), 0.012, 0.18),
             box(at(-0.07, 0, -0.075), 0.015, 0.015, 0.045)};
  m.two_right = grasp({-0.07, -0.015, -0.075}, {0, -1, 0}, {1, 0, -0.2});
  m.two_left = grasp({0.09, 0, -0.035}, {0, 0, -1}, {0.3, -1, 0});
  m.one_hand = m.two_right;
  m.sensors = {at(-0.3, 0, 0.035), at(0.2, 0, 0.035)};
  transform_all(m, Pose{Vector3d(0.0, -0.04, 0.022), rot_x(90)});
  // At rest: the palm on the receiver's upper side at the balance point, fingers across it
  // (away from a subject in front of the gun, which lies across the stance).
  m.lift = grasp({0.05, -0.04, 0.044}, {0, 0, 1}, {0, -1, 0});
  m.half_extent = {0.58, 0.08, 0.044};
  m.symmetry = 1;
  return m;
}

ObjectModel make_ball() {
  ObjectModel m;
  m.name = "ball";
  m.parts = {sphere(at(0, 0, 0.11), 0.11)};
  m.half_extent = {0.11, 0.11, 0.22};
  m.symmetry = 0;
  m.two_right = grasp({0, -0.11, 0.11}, {0, -1, 0}, {0.3, 0, 1});
  m.two_left = mirror(m.two_right);
  m.one_hand = m.two_right;
  m.two_handed_only = true;
  m.sensors = {at(0, 0, 0.22), at(0.11, 0, 0.11)};
  return m;
}

ObjectModel make_book() {
  ObjectModel m;
  m.name = "book";
  m.parts = {box(at(0, 0, 0.015), 0.085, 0.12, 0.015)};
  m.half_extent = {0.085, 0.12, 0.03};
  m.symmetry = 2;
  m.two_right = grasp({0, -0.12, 0.015}, {0, -1, 0}, {1, 0, 0});
  m.two_left = mirror(m.two_right);
  m.one_hand = grasp({-0.06, 0, 0.03}, {0, 0, 1}, {1, 0, 0});
  m.sensors = {at(0.05, 0.05, 0.03), at(-0.05, -0.05, 0.03)};
  return m;
}

ObjectModel make_cup() {
  ObjectModel m;
  m.name = "cup";
  m.parts = {annulus(at(0, 0, 0.05), 0.04, 0.036, 0.05), cylinder(at(0, 0, 0.003), 0.04, 0.003),
             torus(at(0.058, 0, 0.05, rot_x(90)), 0.022, 0.006)};
  m.half_extent = {0.086, 0.04, 0.10};
  m.symmetry = 1;
  m.one_hand = grasp({0, -0.04, 0.05}, {0, -1, 0}, {1, 0, 0});
  m.two_right = m.one_hand;
  m.two_left = mirror(m.one_hand);
  m.one_handed_only = true;
  m.sensors = {at(0.04, 0, 0.02), at(-0.04, 0, 0.08)};
  return m;
}

ObjectModel make_hat() {
  ObjectModel m;
  m.name = "hat";
  m.parts = {annulus(at(0, 0, 0.003), 0.17, 0.105, 0.003), annulus(at(0, 0, 0.063), 0.11, 0.105, 0.06),
             cylinder(at(0, 0, 0.1245), 0.11, 0.0025)};
  m.half_extent = {0.17, 0.17, 0.127};
  m.symmetry = 0;
  m.one_hand = grasp({0, -0.145, 0.006}, {0, 0, 1}, {1, 0, 0});
  m.two_right = m.one_hand;
  m.two_left = mirror(m.one_hand);
  m.one_handed_only = true;
  m.sensors = {at(0, 0, 0.127), at(0.11, 0, 0.06)};
  return m;
}

const std::map<std::string, ObjectModel, std::less<>>& catalogue() {
  static const auto* c = [] {
    auto* m = new std::map<std::string, ObjectModel, std::less<>>;
    for (auto f : {make_large_bin, make_small_bin, make_box, make_chair, make_table, make_broom,
                   make_tube, make_hula_hoop, make_pistol, make_rifle, make_ball, make_book,
                   make_cup, make_hat}) {
      ObjectModel o = f();
      (*m)[o.name] = std::move(o);
    }
    return m;
  }();
  return *c;
}

double length2(double x, double y) { return std::sqrt(x * x + y * y); }
// Signed distance of a 2-D point to the origin-centred rectangle of half sizes (a, b).
double rect_sdf(double x, double y, double a, double b) {
  const double qx = std::abs(x) - a, qy = std::abs(y) - b;
  return length2(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0);
}

}  // namespace

Grasp mirror_grasp(const Grasp& g) { return mirror(g); }

Grasp grasp_for(const ObjectModel& m, bool two_hands, int side, bool left_handed, double spin) {
  // Mirror images are taken in the object's use frame (guns lie on their side at rest).
  auto mir = [&](const Grasp& r) {
    const Pose u = m.use_in_rest.inverse();
    Grasp d{u.apply(r.point), u.orientation * r.normal, u.orientation * r.fingers};
    d = mirror(d);
    return Grasp{m.use_in_rest.apply(d.point), m.use_in_rest.orientation * d.normal,
                 m.use_in_rest.orientation * d.fingers};
  };
  Grasp g;
  if (!left_handed)
    g = two_hands ? (side == 1 ? m.two_right : m.two_left) : m.one_hand;
  else
    g = two_hands ? (side == 0 ? mir(m.two_right) : mir(m.two_left)) : mir(m.one_hand);
  const Eigen::AngleAxisd r(-spin, Vector3d::UnitZ());
  g.point = r * g.point;
  g.normal = r * g.normal;
  g.fingers = r * g.fingers;
  return g;
}

const std::vector<std::string>& object_names() {
  static const std::vector<std::string> names = {
      "large_bin", "small_bin", "box",    "chair", "table", "broom", "tube",
      "hula_hoop", "pistol",    "rifle",  "ball",  "book",  "cup",   "hat"};
  return names;
}

const ObjectModel& object_model(std::string_view name) {
  const auto& c = catalogue();
  auto it = c.find(name);
  if (it == c.end()) throw BisectorError("unknown synthetic object '" + std::string(name) + "'");
  return it->second;
}

double primitive_sdf(const Primitive& p, const Vector3d& q_obj) {
  const Vector3d q = p.pose.inverse().apply(q_obj);
  const Vector3d& s = p.size;
  switch (p.kind) {
    case Primitive::Kind::box: {
      const Vector3d d = q.cwiseAbs() - s;
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
    case Primitive::Kind::cylinder:
      return rect_sdf(length2(q.x(), q.y()), q.z(), s.x(), s.z()) ;
    case Primitive::Kind::annulus: {
      const double rho = length2(q.x(), q.y());
      const double mid = 0.5 * (s.x() + s.y()), half = 0.5 * (s.x() - s.y());
      return rect_sdf(rho - mid, q.z(), half, s.z());
    }
    case Primitive::Kind::torus:
      return length2(length2(q.x(), q.y()) - s.x(), q.z()) - s.y();
    case Primitive::Kind::sphere:
      return q.norm() - s.x();
  }
  return 1e9;
}

double object_sdf(const ObjectModel& m, const Vector3d& p) {
  double d = 1e9;
  for (const auto& part : m.parts) d = std::min(d, primitive_sdf(part, p));
  return d;
}

ObjectSpec object_spec(const ObjectModel& m, uint16_t first_id) {
  ObjectSpec spec;
  spec.name = m.name;
  spec.mesh = m.name + ".obj";
  spec.mesh_scale = 1.0;
  for (int i = 0; i < 2; ++i) spec.sensors.push_back({static_cast<uint16_t>(first_id + i), m.sensors[i]});
  return spec;
}

}  // namespace bisector::synth
