// Props for body-only captures (synth/prop.h) on real CMU clips: a carried box stays between
// the hands while held and rests before and after, nothing goes more than 2 cm into the floor,
// an obstacle lies under the swing foot clear of the body, a seat meets the thighs; the track
// and mesh round-trip through `import bvh`; bad requests are errors that say what is wrong.
#include <bisector/replay/bvh_import.h>
#include <bisector/replay/session.h>
#include <bisector/synth/prop.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <optional>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::replay;
using namespace bisector::synth;

namespace {

std::string cmu(const std::string& file) { return std::string(BISECTOR_SHARED_DATA) + "/cmu/" + file; }
bool have_cmu() { return std::filesystem::exists(cmu("INDEX.tsv")); }
#define REQUIRE_CMU()                                                                \
  if (!have_cmu()) {                                                                 \
    WARN("SKIPPED: CMU data not found at " << cmu("") << " (BISECTOR_SHARED_DATA)"); \
    return;                                                                          \
  }

std::string tmp(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/prop_" + name;
}

// The importer points at its clip: both on the heap, so moving a Loaded moves neither.
struct Loaded {
  std::unique_ptr<BvhClip> clip_ptr;
  std::unique_ptr<BvhImporter> imp;
  const BvhClip& clip_ref() const { return *clip_ptr; }
};
Loaded load(const std::string& name) {
  Loaded l;
  auto c = load_bvh(cmu(name));
  REQUIRE(c.ok());
  l.clip_ptr = std::make_unique<BvhClip>(std::move(*c));
  auto im = BvhImporter::create(*l.clip_ptr, {});
  REQUIRE(im.ok());
  l.imp = std::make_unique<BvhImporter>(std::move(*im));
  return l;
}

std::array<Pose, kBoneCount> bones_at(const BvhImporter& imp, int frame) {
  std::array<Pose, kBoneCount> b;
  std::vector<Pose> scratch;
  imp.bone_poses(frame, b, scratch);
  return b;
}

Eigen::Vector3d centre(const RigConfig& rig, const std::array<Pose, kBoneCount>& b, Bone bone) {
  return b[static_cast<int>(bone)].apply(Eigen::Vector3d(0, 0.5 * rig.bone(bone).length, 0));
}

double lowest(const synth::ObjectModel& m, const Pose& p) {
  double z = 1e9;
  for (const auto& v : synth::object_mesh(m).vertices) z = std::min(z, p.apply(v).z());
  return z;
}

// The prop of `req` on the loaded clip; a failure stops the test with its message.
Prop scripted(const Loaded& l, const PropRequest& req) {
  auto p = make_prop(*l.imp, req);
  INFO((p.ok() ? "" : p.error().to_string()));
  REQUIRE(p.ok());
  return std::move(*p);
}
PropRequest request(PropKind kind, int frame, int release = -1) {
  PropRequest r;
  r.kind = kind;
  r.frame = frame;
  r.release = release;
  return r;
}

bool same_pose(const Pose& a, const Pose& b, double tol = 1e-9) {
  return (a.position - b.position).norm() < tol && a.orientation.angularDistance(b.orientation) < tol;
}

}  // namespace

TEST_CASE("prop carry: the box rests, is taken between the hands, held, and let go") {
  REQUIRE_CMU();
  auto l = load("115_02.bvh");
  PropRequest req;
  req.kind = PropKind::carry;
  req.object = "box";
  req.frame = 100;
  req.release = 285;
  auto p = make_prop(*l.imp, req);
  INFO((p.ok() ? "" : p.error().to_string()));
  REQUIRE(p.ok());
  const int first = p->first_frame;
  REQUIRE(p->world.size() == static_cast<size_t>(l.clip_ref().frame_count - first));
  const RigConfig& rig = l.imp->rig();
  double worst_gap = 0;
  int worst_frame = -1;
  for (int f = first; f < l.clip_ref().frame_count; ++f) {
    const Pose& o = p->world[f - first];
    // Nothing goes more than 2 cm into the floor, ever.
    CHECK(lowest(p->model, o) > -0.02);
    if (f < req.frame) CHECK(same_pose(o, p->world[0]));                    // at rest before
    if (f > req.release) CHECK(same_pose(o, p->world.back()));             // at rest after
    if (f < req.frame || f > req.release) continue;
    // Held: both hands on it (surface within 2 cm) and the object between them.
    const auto b = bones_at(*l.imp, f);
    const Eigen::Vector3d lh = centre(rig, b, Bone::left_hand), rh = centre(rig, b, Bone::right_hand);
    // Each hand is off the surface by no more than its share of the span's excess over the
    // object's grasp width (a rigid object cannot follow a span that varies), plus 1 cm.
    const double span = (lh - rh).norm() - rig.bone(Bone::left_hand).radius - rig.bone(Bone::right_hand).radius;
    const double width = (p->model.two_left.point - p->model.two_right.point).norm();
    for (Bone h : {Bone::left_hand, Bone::right_hand}) {
      const double gap = synth::object_sdf(p->model, o.inverse().apply(centre(rig, b, h))) - rig.bone(h).radius;
      if (gap > worst_gap) worst_frame = f;
      worst_gap = std::max(worst_gap, gap);
      INFO("BVH frame " << f << ", " << bone_name(h) << ", span " << span << ", width " << width);
      CHECK(gap < std::max(0.0, span - width) / 2 + 0.01);
    }
    const Eigen::Vector3d mid = o.apply(Eigen::Vector3d(0, 0, 0.5 * p->model.half_extent.z()));
    const double t = (mid - rh).dot(lh - rh) / (lh - rh).squaredNorm();
    CHECK(t > 0.0);
    CHECK(t < 1.0);
  }
  // The object's width is in the middle of the hands' span over the hold.
  CHECK(p->report.span_range < 0.12);
  INFO("worst hand gap at BVH frame " << worst_frame);
  CHECK(p->report.max_hand_gap == Approx(worst_gap).margin(1e-9));
  // Before the grasp it rests level: on the floor or on a support, whichever the report says.
  CHECK(lowest(p->model, p->world[0]) == Approx(p->report.support_before).margin(1e-9));
  CHECK(std::abs(p->world[0].orientation.x()) + std::abs(p->world[0].orientation.y()) < 1e-9);
  // Fitted to the hands' span: a box the subject could have held.
  CHECK(p->report.scale > 0.5);
  CHECK(p->report.scale < 1.5);
  // The body (other than the holding arms while they hold) stays out of it within 2 cm.
  CHECK(p->report.max_penetration < 0.02);
}

TEST_CASE("prop carry: the track and mesh round-trip through import bvh") {
  REQUIRE_CMU();
  auto l = load("115_02.bvh");
  PropRequest req;
  req.frame = 100;
  req.release = 285;
  auto p = make_prop(*l.imp, req);
  REQUIRE(p.ok());
  const std::string csv = tmp("115_02.track.csv"), obj = tmp("115_02.obj"), out = tmp("115_02.bsn");
  std::ofstream(csv) << prop_track_csv(*l.imp, *p);
  std::ofstream(obj) << prop_mesh_obj(*l.imp, *p);
  auto track = load_object_track(csv, l.clip_ref().frame_count);
  REQUIRE(track.ok());
  for (int f = p->first_frame; f < l.clip_ref().frame_count; f += 17) {
    const Pose w = l.imp->to_world(track->poses.at(f));
    CHECK((w.position - p->world[f - p->first_frame].position).norm() < 1e-4);
    CHECK(w.orientation.angularDistance(p->world[f - p->first_frame].orientation) < 1e-6);
  }
  BvhImportRequest ir;
  ir.bvh_path = cmu("115_02.bvh");
  ir.output = out;
  ir.object_track = csv;
  ir.object_mesh = obj;
  ir.object_name = "box";
  ir.labels = {"pick_up:40-205"};
  auto rep = import_bvh_session(ir);
  REQUIRE(rep.ok());
  // The mesh is in the BVH's units, so the default mesh scale is the BVH's.
  CHECK(rep->mesh_scale == Approx(l.imp->scale()));
  auto s = read_session(out);
  REQUIRE(s.ok());
  REQUIRE(s->session.rig.object.has_value());
  CHECK(s->session.rig.object->name == "box");
}

TEST_CASE("prop obstacle: on the floor under the crossing, clear of the body") {
  REQUIRE_CMU();
  auto l = load("141_09.bvh");
  const auto p = std::make_optional(scripted(l, request(PropKind::obstacle, 85)));
  CHECK(p->report.clearance >= 0.02 - 1e-9);  // the fitted obstacle keeps a 2 cm margin
  CHECK(p->report.max_penetration == 0.0);
  CHECK(std::abs(p->report.lowest_point) < 1e-6);
  for (const Pose& o : p->world) CHECK(same_pose(o, p->world[0]));
  // The higher foot at the crossing frame is the left one: above the obstacle, near it.
  const auto b = bones_at(*l.imp, 85);
  const Eigen::Vector3d foot = centre(l.imp->rig(), b, Bone::left_foot);
  const Eigen::Vector3d local = p->world[0].inverse().apply(foot);
  CHECK(Eigen::Vector2d(local.x(), local.y()).norm() < 0.45);
  CHECK(local.z() > p->model.half_extent.z());
  // The whole clip, checked independently: every bone's axis stays outside the obstacle by
  // more than its radius.
  const RigConfig& rig = l.imp->rig();
  for (int f = p->first_frame; f < l.clip_ref().frame_count; f += 3) {
    const auto bf = bones_at(*l.imp, f);
    for (int k = 0; k < kBoneCount; ++k)
      for (double u = 0; u <= 1.0; u += 0.1) {
        const Eigen::Vector3d q = bf[k].apply(Eigen::Vector3d(0, u * rig.bones[k].length, 0));
        REQUIRE(synth::object_sdf(p->model, p->world[0].inverse().apply(q)) > rig.bones[k].radius);
      }
  }
}

TEST_CASE("prop seat: its top meets the thighs of the seated subject") {
  REQUIRE_CMU();
  auto l = load("143_18.bvh");
  const auto p = std::make_optional(scripted(l, request(PropKind::seat, 251)));
  const auto b = bones_at(*l.imp, 251);
  const RigConfig& rig = l.imp->rig();
  const Bone t = Bone::left_thigh;
  const double under = b[static_cast<int>(t)].apply(Eigen::Vector3d(0, 0.25 * rig.bone(t).length, 0)).z() -
                       rig.bone(t).radius;
  CHECK(p->model.seat_height == Approx(under).margin(0.03));
  CHECK(std::abs(p->report.lowest_point) < 1e-6);
}

TEST_CASE("prop: bad requests are errors that say what is wrong") {
  REQUIRE_CMU();
  auto l = load("115_02.bvh");
  PropRequest req;
  req.frame = 100;
  SECTION("unknown object") {
    req.object = "piano";
    auto p = make_prop(*l.imp, req);
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().message.find("piano") != std::string::npos);
    CHECK(p.error().message.find("box") != std::string::npos);
  }
  SECTION("frame outside the clip") {
    req.frame = 100000;
    auto p = make_prop(*l.imp, req);
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().message.find("100000") != std::string::npos);
  }
  SECTION("release before grasp") {
    req.release = 50;
    auto p = make_prop(*l.imp, req);
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().message.find("after the grasp") != std::string::npos);
  }
  SECTION("a two-handed object with one hand") {
    req.hands = PropHands::left;
    auto p = make_prop(*l.imp, req);
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().message.find("two hands") != std::string::npos);
  }
  SECTION("not seated") {
    req.kind = PropKind::seat;
    req.frame = 10;  // standing
    auto p = make_prop(*l.imp, req);
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().message.find("not seated") != std::string::npos);
  }
}

TEST_CASE("prop kind, hands and foot names parse, and bad ones say the choices") {
  CHECK(*parse_prop_kind("obstacle") == PropKind::obstacle);
  CHECK(*parse_prop_hands("left") == PropHands::left);
  CHECK(*parse_prop_foot("auto") == PropFoot::automatic);
  auto k = parse_prop_kind("throw");
  REQUIRE_FALSE(k.ok());
  CHECK(k.error().message.find("carry, obstacle or seat") != std::string::npos);
  CHECK_FALSE(parse_prop_hands("three").ok());
  CHECK_FALSE(parse_prop_foot("middle").ok());
}
