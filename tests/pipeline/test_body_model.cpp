// The labelled body samples: density, the five label levels, mirror maps, determinism.
#include <bisector/pipeline/body_model.h>
#include <bisector/pipeline/feature.h>

#include "feature_test_support.h"

#include <cmath>
#include <catch2/catch.hpp>

#include <map>
#include <set>

using namespace bisector;
using namespace bisector::pipeline;

TEST_CASE("body samples follow the density and carry consistent labels", "[body]") {
  const RigConfig rig = test::test_rig();
  SamplingConfig s;
  const double jitter = 1e-6;
  BodyModel body(rig, s, jitter);
  double area = 0.0;
  for (const auto& b : rig.bones) area += 2 * M_PI * b.radius * b.length;
  CHECK(static_cast<double>(body.size()) == Approx(area * s.body_samples_per_m2).epsilon(0.06));

  std::array<std::set<int>, kLevelCount> seen;
  std::array<std::map<int, int>, kLevelCount> parent;  // label -> label one level up
  for (size_t i = 0; i < body.size(); ++i) {
    const Bone b = body.bone_of(i);
    REQUIRE(i >= body.bone_begin(b));
    REQUIRE(i < body.bone_end(b));
    const Eigen::Vector3d& p = body.local_points()[i];
    const BoneSpec& spec = rig.bone(b);
    CHECK(std::hypot(p.x(), p.z()) == Approx(spec.radius).margin(2 * jitter));
    CHECK(p.y() > 0.0);
    CHECK(p.y() < spec.length);
    // Front is z >= 0 on the grid: the samples on the symmetry plane (z = 0 up to the
    // jitter) are front, whatever the sign of their jitter.
    const bool front = p.z() > -1e-5;
    CHECK(body.label(3, i) == 2 * static_cast<int>(b) + (front ? 0 : 1));
    CHECK(body.label(2, i) == static_cast<int>(b));
    for (int lv = 0; lv < kLevelCount; ++lv) {
      REQUIRE(body.label(lv, i) < kLevelSizes[lv]);
      seen[lv].insert(body.label(lv, i));
      if (lv > 0) {
        auto [it, fresh] = parent[lv].emplace(body.label(lv, i), body.label(lv - 1, i));
        CHECK(it->second == body.label(lv - 1, i));  // the hierarchy nests
      }
    }
    // Samples on the split ring itself (y = length/2, up to jitter) may go either way.
    if (split_along_axis(b) && std::abs(p.y() - 0.5 * spec.length) > 1e-3) {
      const bool proximal = p.y() < 0.5 * spec.length;
      CHECK(body.label(4, i) == BodyModel::fine_label(b, front, proximal));
    }
  }
  for (int lv = 0; lv < kLevelCount; ++lv)
    CHECK(static_cast<int>(seen[lv].size()) == kLevelSizes[lv]);  // every region has samples
  CHECK(body.label(0, body.bone_begin(Bone::left_hand)) == 0);
  CHECK(body.label(0, body.bone_begin(Bone::right_foot)) == 1);
  CHECK(body.label(1, body.bone_begin(Bone::right_forearm)) == 3);
  CHECK(body.label(1, body.bone_begin(Bone::left_shin)) == 4);
}

TEST_CASE("mirror maps swap left and right at every level", "[body]") {
  const RigConfig rig = test::test_rig();
  BodyModel body(rig, SamplingConfig{}, 1e-6);
  for (int lv = 0; lv < kLevelCount; ++lv) {
    std::set<std::string> names;
    for (int i = 0; i < kLevelSizes[lv]; ++i) {
      const int m = BodyModel::mirror_label(lv, i);
      CHECK(BodyModel::mirror_label(lv, m) == i);
      std::string n = BodyModel::label_name(lv, i), mn = BodyModel::label_name(lv, m);
      names.insert(n);
      if (n.find("left") != std::string::npos) {
        CHECK(mn.find("right") != std::string::npos);
        CHECK(n.substr(n.find("left") + 4) == mn.substr(mn.find("right") + 5));
      } else if (n.find("right") == std::string::npos) {
        CHECK(m == i);
      }
    }
    CHECK(static_cast<int>(names.size()) == kLevelSizes[lv]);
  }
  CHECK(BodyModel::label_name(4, BodyModel::fine_label(Bone::left_thigh, false, false)) ==
        "left_thigh_back_distal");
  // Sample-level mirror: the image of a sample (local x negated) is its mirror sample.
  for (size_t i = 0; i < body.size(); ++i) {
    const size_t m = body.mirror_sample(i);
    CHECK(body.bone_of(m) == mirror_bone(body.bone_of(i)));
    const Eigen::Vector3d p = body.local_points()[i];
    CHECK((body.local_points()[m] - Eigen::Vector3d(-p.x(), p.y(), p.z())).norm() < 4e-6);
    // Every sample, those on the front/back boundary too (their half is decided on the grid,
    // not by the jitter, which is not mirrored).
    for (int lv = 0; lv < kLevelCount; ++lv)
      CHECK(body.label(lv, m) == BodyModel::mirror_label(lv, body.label(lv, i)));
  }
}

TEST_CASE("body sampling is deterministic and transforms by the bone poses", "[body]") {
  const RigConfig rig = test::test_rig();
  BodyModel a(rig, SamplingConfig{}, 1e-6), b(rig, SamplingConfig{}, 1e-6);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) CHECK(a.local_points()[i] == b.local_points()[i]);
  SamplingConfig other;
  other.seed = 2;
  BodyModel c(rig, other, 1e-6);
  CHECK(c.local_points()[5] != a.local_points()[5]);

  RigFrame f = test::rest_frame(rig);
  std::vector<Eigen::Vector3d> w;
  a.transform(f, w);
  REQUIRE(w.size() == a.size());
  for (size_t i = 0; i < a.size(); i += 17)
    CHECK((w[i] - f.bone(a.bone_of(i)).apply(a.local_points()[i])).norm() < 1e-12);
}

TEST_CASE("a bone without size is a construction error", "[body]") {
  RigConfig rig = test::test_rig();
  rig.bone(Bone::left_foot).radius = 0.0;
  CHECK_THROWS_WITH(BodyModel(rig, SamplingConfig{}, 1e-6), Catch::Contains("left_foot"));
  SamplingConfig s;
  s.body_samples_per_m2 = 0;
  CHECK_THROWS_AS(BodyModel(test::test_rig(), s, 1e-6), BisectorError);
}
