// The qhull adapter: the Voronoi property of the IBS on real frames, the mid-plane of two
// sampled planes, the shell, and degenerate input.
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/ibs.h>

#include "feature_test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <utility>

using namespace bisector;
using namespace bisector::pipeline;

namespace {

// Every polygon vertex of every ridge is equidistant from the ridge's two sites and no site
// of the diagram is closer, to `rel` relative.
void check_voronoi_property(const IbsSites& sites, const Ibs& ibs, double rel) {
  REQUIRE(!ibs.ridges.empty());
  long checked = 0;
  double worst_eq = 0.0, worst_closer = 0.0;
  for (const IbsRidge& r : ibs.ridges) {
    REQUIRE(r.body_site >= 0);
    REQUIRE(r.body_site < sites.body);
    REQUIRE(r.object_site >= sites.body);
    REQUIRE(r.object_site < sites.body + sites.object);
    for (int k = 0; k < r.count; ++k) {
      const Eigen::Vector3d& v = ibs.vertices[ibs.polygon[r.first + k]];
      const double db = (v - sites.points[r.body_site]).norm();
      const double dobj = (v - sites.points[r.object_site]).norm();
      worst_eq = std::max(worst_eq, std::abs(db - dobj) / db);
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& s : sites.points) nearest = std::min(nearest, (v - s).norm());
      worst_closer = std::max(worst_closer, (db - nearest) / db);
      ++checked;
    }
    CHECK(std::abs(r.normal.norm() - 1.0) < 1e-12);
    // The normal points from the body site to the object site, and the centre lies on the
    // bisector plane.
    const Eigen::Vector3d mid = 0.5 * (sites.points[r.body_site] + sites.points[r.object_site]);
    CHECK(std::abs((r.centre - mid).dot(r.normal)) < 1e-9 * (1.0 + r.distance));
  }
  INFO("vertices checked: " << checked);
  CHECK(worst_eq < rel);
  CHECK(worst_closer < rel);
}

}  // namespace

TEST_CASE("IBS vertices are Voronoi vertices on real CMU frames", "[ibs][real]") {
  auto real = test::cmu_frames("115_02.bvh", 3);
  if (!real) {
    WARN("SKIPPED: " BISECTOR_SHARED_DATA "/cmu/115_02.bvh is absent");
    return;
  }
  PipelineConfig cfg;
  cfg.ibs.cull = false;  // the property holds for the diagram qhull got: check the full one
  FeatureEngine engine(real->rig, cfg, test::box_object({0.2, 0.15, 0.15}, 1000));
  int nonempty = 0;
  for (const RigFrame& f : real->frames) {
    const FrameIbs a = engine.analyse(f);
    INFO("frame " << f.frame_no << ": " << a.feature.invalid_reason);
    if (a.ibs.ridges.empty()) continue;
    ++nonempty;
    check_voronoi_property(a.sites, a.ibs, 1e-9);
  }
  CHECK(nonempty >= 2);
}

TEST_CASE("IBS vertices are Voronoi vertices on a rest pose with a box at the hand", "[ibs]") {
  const RigConfig rig = test::test_rig();
  RigFrame f = test::rest_frame(rig);
  f.object.position = test::bone_tip(rig, f, Bone::right_hand) + Eigen::Vector3d(0.25, 0, 0);
  PipelineConfig cfg;
  FeatureEngine engine(rig, cfg, test::box_object({0.2, 0.15, 0.15}, 1000));
  const FrameIbs a = engine.analyse(f);
  REQUIRE(a.feature.valid);
  check_voronoi_property(a.sites, a.ibs, 1e-9);
  CHECK(a.feature.ibs.culled_sites > 0);
}

TEST_CASE("two parallel sampled planes give the mid-plane", "[ibs]") {
  // Both planes share the same jittered (x, y), so the bisector of every vertical pair is
  // the plane z = 0.1 and the IBS is exactly that plane.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jit(-0.004, 0.004);
  IbsSites s;
  const int n = 24;
  const double spacing = 0.02;
  std::vector<Eigen::Vector2d> xy;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) xy.emplace_back(i * spacing + jit(rng), j * spacing + jit(rng));
  for (const auto& p : xy) s.points.emplace_back(p.x(), p.y(), 0.0);
  for (const auto& p : xy) s.points.emplace_back(p.x(), p.y(), 0.2);
  s.body = s.object = static_cast<int>(xy.size());
  const Eigen::Vector3d centre(0.5 * (n - 1) * spacing, 0.5 * (n - 1) * spacing, 0.1);
  for (const auto& p : fibonacci_shell(centre, 0.6, 300)) s.points.push_back(p);
  auto ibs = compute_ibs(s);
  REQUIRE(ibs.ok());
  REQUIRE(ibs->ridges.size() > 300);
  double area_inner = 0.0;
  for (const IbsRidge& r : ibs->ridges) {
    for (int k = 0; k < r.count; ++k)
      CHECK(std::abs(ibs->vertices[ibs->polygon[r.first + k]].z() - 0.1) < 1e-9);
    CHECK(r.normal.z() > 0.0);
    const Eigen::Vector3d& b = s.points[r.body_site];
    if (b.x() > 3 * spacing && b.x() < (n - 4) * spacing && b.y() > 3 * spacing &&
        b.y() < (n - 4) * spacing)
      area_inner += r.area;
  }
  // The inner body sites' cells tile the inner square (up to the jittered boundary).
  const double side = (n - 4 - 3) * spacing;
  CHECK(area_inner == Approx(side * side).epsilon(0.08));
  check_voronoi_property(s, *ibs, 1e-9);
}

TEST_CASE("left-out sites cut the ridges back to the full diagram's", "[ibs]") {
  // Two clouds facing each other across a gap, inside a shell; then half of each cloud is
  // left out (every site of the back half and some of the front).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  IbsSites full;
  for (int i = 0; i < 300; ++i) full.points.emplace_back(0.3 * u(rng), 0.4 * u(rng), 0.4 * u(rng));
  for (int i = 0; i < 300; ++i) full.points.emplace_back(0.4 + 0.3 * u(rng), 0.4 * u(rng), 0.4 * u(rng));
  full.body = full.object = 300;
  for (const auto& p : fibonacci_shell({0.35, 0.2, 0.2}, 1.2, 200)) full.points.push_back(p);
  IbsSites cut;
  std::vector<int> orig;  // cut site -> full site
  auto leave_out = [&](int i) {
    const double x = full.points[i].x();
    return i < 300 ? (x < 0.15 || (x < 0.25 && i % 3 == 0)) : (x > 0.55 || (x > 0.45 && i % 3 == 0));
  };
  for (int i = 0; i < 600; ++i) {
    if (leave_out(i)) {
      cut.left_out.push_back(full.points[i]);
    } else {
      cut.points.push_back(full.points[i]);
      orig.push_back(i);
      (i < 300 ? cut.body : cut.object) += 1;
    }
  }
  for (int i = 600; i < static_cast<int>(full.points.size()); ++i) {
    cut.points.push_back(full.points[i]);
    orig.push_back(i);
  }
  REQUIRE(cut.left_out.size() > 200);
  auto a = compute_ibs(full);
  auto b = compute_ibs(cut);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  std::map<std::pair<int, int>, const IbsRidge*> in_full;
  for (const IbsRidge& r : a->ridges) in_full[{r.body_site, r.object_site}] = &r;
  size_t both = 0;
  for (const IbsRidge& r : b->ridges) {
    const auto it = in_full.find({orig[r.body_site], orig[r.object_site]});
    REQUIRE(it != in_full.end());  // no ridge the full diagram does not have
    const IbsRidge& f = *it->second;
    CHECK(r.area == Approx(f.area).epsilon(1e-9));
    CHECK((r.centre - f.centre).norm() < 1e-9);
    CHECK(r.count == f.count);
    // The polygon starts at the same vertex.
    CHECK((b->vertices[b->polygon[r.first]] - a->vertices[a->polygon[f.first]]).norm() < 1e-9);
    ++both;
  }
  // And every ridge of two kept sites is there.
  size_t kept_pairs = 0;
  for (const IbsRidge& f : a->ridges)
    kept_pairs += !leave_out(f.body_site) && !leave_out(f.object_site);
  CHECK(both == kept_pairs);
  CHECK(b->clipped > 0);  // the cut did something
  CHECK(kept_pairs > 50);
}

TEST_CASE("degenerate sites give errors or an empty IBS, never a crash", "[ibs]") {
  SECTION("too few sites: qhull's message") {
    IbsSites s;
    s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    s.body = 1;
    s.object = 2;
    auto r = compute_ibs(s);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("qhull") != std::string::npos);
    CHECK(r.error().message.find("QH") != std::string::npos);
  }
  SECTION("coplanar sites: qhull's flat-simplex error") {
    IbsSites s;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) s.points.emplace_back(i * 0.1 + 0.01 * j * j, j * 0.1, 0.0);
    s.body = 18;
    s.object = 18;
    auto r = compute_ibs(s);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("QH6154") != std::string::npos);
  }
  SECTION("NaN site") {
    IbsSites s;
    s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {std::nan(""), 0, 0}};
    s.body = 2;
    s.object = 3;
    auto r = compute_ibs(s);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("site 4 is not finite") != std::string::npos);
  }
  SECTION("coincident body and object sites, a single object site, inside a shell") {
    IbsSites s;
    s.points = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0.1, 0.1, 0.05}, {0.1, 0, 0}};
    s.body = 4;
    s.object = 1;
    for (const auto& p : fibonacci_shell({0.05, 0.05, 0}, 1.0, 50)) s.points.push_back(p);
    auto r = compute_ibs(s);
    REQUIRE(r.ok());
    for (const IbsRidge& ridge : r->ridges) CHECK(ridge.area >= 0.0);
  }
  SECTION("no object sites: empty, qhull not needed") {
    IbsSites s;
    s.points = {{0, 0, 0}, {1, 0, 0}};
    s.body = 2;
    auto r = compute_ibs(s);
    REQUIRE(r.ok());
    CHECK(r->ridges.empty());
  }
}

TEST_CASE("the Fibonacci shell is on the sphere and mirror-symmetric", "[ibs]") {
  const Eigen::Vector3d c(0.3, -0.2, 1.0);
  for (int n : {1, 2, 7, 200, 333}) {
    const auto pts = fibonacci_shell(c, 2.0, n);
    REQUIRE(static_cast<int>(pts.size()) == n);
    for (const auto& p : pts) {
      CHECK((p - c).norm() == Approx(2.0));
      const Eigen::Vector3d m(2 * c.x() - p.x(), p.y(), p.z());
      double best = 1e9;
      for (const auto& q : pts) best = std::min(best, (q - m).norm());
      CHECK(best < 1e-12);
    }
  }
  // Evenly spread: no two sites much closer than the mean spacing sqrt(4 pi / n), mirror
  // images included (a plain Fibonacci sphere keeps 0.87 of it; ours about 0.8, where the
  // spiral meets the ring of self-mirrored sites on the plane of symmetry).
  for (int n : {50, 200, 201, 400, 1000, 2000}) {
    const auto pts = fibonacci_shell(c, 1.0, n);
    double closest = 1e9;
    for (size_t i = 0; i < pts.size(); ++i)
      for (size_t j = i + 1; j < pts.size(); ++j) closest = std::min(closest, (pts[i] - pts[j]).norm());
    INFO("n = " << n);
    CHECK(closest > 0.75 * std::sqrt(4 * M_PI / n));
  }
}

namespace {
// Per (body sample, object sample) pair, the weight of its ridge.
std::map<std::pair<int, int>, double> ridge_weights(const FrameIbs& a) {
  std::map<std::pair<int, int>, double> out;
  for (size_t k = 0; k < a.ibs.ridges.size(); ++k) {
    const auto& r = a.ibs.ridges[k];
    out[{a.site_sample[r.body_site], a.site_sample[r.object_site]}] = a.weights[k];
  }
  return out;
}
}  // namespace

TEST_CASE("the bounding shell loses no weighted ridge of a floor contact (far-shell reference)", "[ibs]") {
  // A low box (0.4 x 0.3 x 0.1 m) on the floor beside the right foot: the scene's bounding box
  // reaches out to it, so a shell sphere of half the diagonal passes just round its far corners
  // and shell sites become Delaunay neighbours of the foot-box contact (issue 13 measured 8.7%
  // of a real step-over frame's weight lost that way).
  const RigConfig rig = test::test_rig();
  RigFrame f = test::rest_frame(rig);
  const Eigen::Vector3d foot = f.bone(Bone::right_foot).position;
  f.object.position = Eigen::Vector3d(foot.x(), foot.y() - 0.30, 0.05);
  auto box = test::box_object({0.2, 0.15, 0.05}, 1000);
  auto analyse = [&](double factor) {
    PipelineConfig cfg;
    cfg.ibs.shell_radius_factor = factor;
    return FeatureEngine(rig, cfg, box).analyse(f);
  };
  const PipelineConfig defaults = default_pipeline_config();
  const FrameIbs ref = analyse(20.0);  // far shell: the reference
  const FrameIbs cur = analyse(defaults.ibs.shell_radius_factor);
  REQUIRE(ref.feature.valid);
  REQUIRE(cur.feature.valid);
  const auto rw = ridge_weights(ref), cw = ridge_weights(cur);
  double top = 0;
  for (const auto& [k, w] : rw) top = std::max(top, w);
  // Every ridge of the reference with weight is in the default shell's IBS, with its weight.
  int weighted = 0;
  for (const auto& [k, w] : rw) {
    if (w < 1e-9 * top) continue;
    ++weighted;
    auto it = cw.find(k);
    INFO("ridge of body sample " << k.first << " and object sample " << k.second << ", weight " << w / top
                                 << " of the largest");
    REQUIRE(it != cw.end());
    CHECK(it->second == Approx(w).epsilon(1e-9));
  }
  CHECK(weighted > 100);
  CHECK(cur.feature.ibs.weight == Approx(ref.feature.ibs.weight).epsilon(1e-9));
  for (int r = 0; r < pipeline::kLevelCount; ++r)
    for (size_t i = 0; i < ref.feature.V[r].size(); ++i)
      CHECK(cur.feature.V[r][i] == Approx(ref.feature.V[r][i]).margin(1e-6));
  // The frame is one that tells: the old shell (0.5 of the diagonal) dropped weighted ridges
  // (4.7% of the weight here).
  const FrameIbs old = analyse(0.5);
  CHECK(old.feature.ibs.weight < ref.feature.ibs.weight * (1 - 0.01));
}
