// The feature engine: normalisation and distance ranges, determinism and thread safety,
// the mirrored scene, culled against full input on real frames, invalid frames.
#include <bisector/pipeline/feature.h>

#include "feature_test_support.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

using namespace bisector;
using namespace bisector::pipeline;

namespace {

// The 0.4 x 0.3 x 0.3 m box (box_object({0.2, 0.15, 0.15})) beside the right hand, turned
// 0.3 rad about the vertical, a few centimetres from the hand and clear of the body. (It used
// to sit 0.22 m in front of the hand's tip, where it held the front of the right thigh and
// the hand itself: an IBS through interpenetrating shapes, whose weight went to the thigh.)
RigFrame box_at_right_hand(const RigConfig& rig) {
  RigFrame f = test::rest_frame(rig);
  f.object.position = test::bone_tip(rig, f, Bone::right_hand) + Eigen::Vector3d(0.04, -0.25, 0.03);
  f.object.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  return f;
}

// The least distance from a body sample to the inside of the box of half extents h at `pose`
// (negative: the sample is inside).
double clearance(const FeatureEngine& engine, const RigFrame& f, const Eigen::Vector3d& h) {
  std::vector<Eigen::Vector3d> w;
  engine.body().transform(f, w);
  double least = std::numeric_limits<double>::infinity();
  for (const auto& p : w) {
    const Eigen::Vector3d q = f.object.orientation.inverse() * (p - f.object.position);
    const Eigen::Vector3d out = (q.cwiseAbs() - h).cwiseMax(0.0);
    least = std::min(least, out.norm() > 0.0 ? out.norm() : (q.cwiseAbs() - h).maxCoeff());
  }
  return least;
}

double level_l1(const FrameFeature& a, const FrameFeature& b, int lv) {
  double s = 0.0;
  for (int i = 0; i < kLevelSizes[lv]; ++i) s += std::fabs(a.V[lv][i] - b.V[lv][i]);
  return s;
}

bool same(const FrameFeature& a, const FrameFeature& b) {
  return a.valid == b.valid && a.V == b.V && a.pfh == b.pfh && a.ibs.ridges == b.ibs.ridges;
}

}  // namespace

TEST_CASE("features are normalised per level and distances stay in range", "[feature]") {
  const RigConfig rig = test::test_rig();
  PipelineConfig cfg;
  FeatureEngine engine(rig, cfg, test::box_object({0.2, 0.15, 0.15}, 1000));
  // The scene is what it says: the box is near the hand and no body sample is inside it.
  const double gap = clearance(engine, box_at_right_hand(rig), {0.2, 0.15, 0.15});
  CHECK(gap > 0.01);
  CHECK(gap < 0.08);
  const FrameFeature a = engine.compute(box_at_right_hand(rig));
  REQUIRE(a.valid);
  for (int lv = 0; lv < kLevelCount; ++lv) {
    REQUIRE(static_cast<int>(a.V[lv].size()) == kLevelSizes[lv]);
    double s = 0.0;
    for (float v : a.V[lv]) {
      CHECK(v >= 0.0f);
      s += v;
    }
    CHECK(s == Approx(1.0).epsilon(1e-5));
  }
  double ps = 0.0;
  for (float v : a.pfh) ps += v;
  CHECK(ps == Approx(1.0).epsilon(1e-5));
  // The right hand, nearest the box, carries the most weight among the bones.
  const auto& v14 = a.V[2];
  CHECK(std::max_element(v14.begin(), v14.end()) - v14.begin() == static_cast<int>(Bone::right_hand));
  CHECK(a.V[2][static_cast<int>(Bone::left_hand)] < 0.01f);
  CHECK(a.ibs.ridges > 100);
  CHECK(a.ibs.area > 0.0);

  // Another frame: the box at the left foot.
  RigFrame g = test::rest_frame(rig);
  g.object.position = test::bone_tip(rig, g, Bone::left_foot) + Eigen::Vector3d(0.25, 0.0, 0.1);
  CHECK(clearance(engine, g, {0.2, 0.15, 0.15}) > 0.01);
  const FrameFeature b = engine.compute(g);
  REQUIRE(b.valid);
  CHECK(d_multi(a, a, cfg.feature) == 0.0);
  const double dm = d_multi(a, b, cfg.feature);
  CHECK(dm == Approx(d_multi(b, a, cfg.feature)));
  // With each V^r summing to 1, d_multi <= 2 * sum_r (1/2)^r / n_r = 0.6057 (4 levels).
  CHECK(dm > 0.3);
  CHECK(dm <= 0.6057);
  CHECK(d_pfh(a, b) > 0.0);
  CHECK(d_pfh(a, b) <= 2.0 / 125);
  CHECK(paper_frame_distance(a, b, cfg.feature) ==
        Approx(cfg.feature.w1 * dm + cfg.feature.w2 * d_pfh(a, b)));
  REQUIRE(a.object_in_body_valid);
  REQUIRE(b.object_in_body_valid);
  CHECK(frame_distance(a, b, cfg.feature) ==
        Approx(cfg.feature.w1 * dm + cfg.feature.w2 * d_pfh(a, b) + cfg.feature.w3 * d_pos(a, b)));

  PipelineConfig raw = cfg;
  raw.feature.normalisation = "none";
  FeatureEngine raw_engine(rig, raw, test::box_object({0.2, 0.15, 0.15}, 1000));
  const FrameFeature r = raw_engine.compute(box_at_right_hand(rig));
  REQUIRE(r.valid);
  double rs = 0.0;
  for (float v : r.V[1]) rs += v;
  CHECK(rs == Approx(r.ibs.weight).epsilon(1e-5));
  raw.feature.normalisation = "max";
  CHECK_THROWS_WITH(FeatureEngine(rig, raw, nullptr), Catch::Contains("normalisation"));
}

TEST_CASE("the same frame gives the same feature, from any thread", "[feature]") {
  const RigConfig rig = test::test_rig();
  FeatureEngine engine(rig, PipelineConfig{}, test::box_object({0.2, 0.15, 0.15}, 1000));
  std::vector<RigFrame> frames;
  for (int k = 0; k < 4; ++k) {
    RigFrame f = box_at_right_hand(rig);
    f.object.position += Eigen::Vector3d(0.03 * k, 0.02 * k, -0.05 * k);
    frames.push_back(f);
  }
  std::vector<FrameFeature> seq;
  for (const auto& f : frames) seq.push_back(engine.compute(f));
  for (const auto& f : seq) REQUIRE(f.valid);
  CHECK(same(engine.compute(frames[0]), seq[0]));
  std::vector<FrameFeature> par(frames.size());
  std::thread t1([&] {
    for (size_t i = 0; i < frames.size(); i += 2) par[i] = engine.compute(frames[i]);
  });
  std::thread t2([&] {
    for (size_t i = 1; i < frames.size(); i += 2) par[i] = engine.compute(frames[i]);
  });
  t1.join();
  t2.join();
  for (size_t i = 0; i < frames.size(); ++i) CHECK(same(par[i], seq[i]));
  // And a second engine built from the same configuration agrees bit for bit.
  FeatureEngine again(rig, PipelineConfig{}, test::box_object({0.2, 0.15, 0.15}, 1000));
  CHECK(same(again.compute(frames[2]), seq[2]));
}

TEST_CASE("a mirrored scene gives the mirrored feature", "[feature]") {
  const RigConfig rig = test::test_rig();  // left and right bones of equal size
  PipelineConfig cfg;
  auto obj = test::box_object({0.2, 0.15, 0.15}, 1000);
  FeatureEngine engine(rig, cfg, obj);
  const RigFrame f = box_at_right_hand(rig);
  // Reflect the world in x -> -x. A bone pose R, t becomes the mirror bone's M R F, M t with
  // F = diag(-1, 1, 1) in bone coordinates (a proper rotation again); the object likewise,
  // with its samples reflected in object coordinates.
  const Eigen::Matrix3d M = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  auto mirror_pose = [&](const Pose& p) {
    const Eigen::Matrix3d r = M * p.orientation.toRotationMatrix() * M;
    return Pose{M * p.position, Eigen::Quaterniond(r).normalized()};
  };
  RigFrame m = f;
  for (int b = 0; b < kBoneCount; ++b)
    m.bones[static_cast<int>(mirror_bone(static_cast<Bone>(b)))] = mirror_pose(f.bones[b]);
  m.object = mirror_pose(f.object);
  std::vector<Eigen::Vector3d> ms;
  for (const auto& s : obj->samples()) ms.push_back(M * s);
  FeatureEngine mirrored_engine(
      rig, cfg, std::make_shared<const ObjectModel>(test::box_mesh({0.2, 0.15, 0.15}), ms));
  const FrameFeature a = engine.compute(f);
  const FrameFeature b = mirrored_engine.compute(m);
  REQUIRE(a.valid);
  REQUIRE(b.valid);
  const FrameFeature am = mirror_feature(a);
  CHECK(b.V[2][static_cast<int>(Bone::left_hand)] > 0.2f);
  for (int lv = 0; lv < kLevelCount; ++lv) {
    INFO("level " << lv);
    // Equal up to the sampling jitter (1e-6 m on a 3 cm grid), which is not mirrored: about
    // 2e-5. (It was 4e-3 while samples on a bone's front/back boundary took the side of their
    // jitter's sign, so that a sample and its mirror image could land in different halves.)
    CHECK(level_l1(am, b, lv) < 1e-4);
    if (lv >= 1) CHECK(level_l1(a, b, lv) > 0.4);  // and the unmirrored feature is far
  }
  // The PFH points are drawn in ridge order, which mirroring changes: equal in distribution.
  CHECK(d_pfh(am, b) < 0.3 * d_pfh(a, b) + 1e-4);
  CHECK(d_multi(am, b, cfg.feature) < 1e-3);
  // The object's body-relative position mirrors with it (the torso's +X is the body's left).
  REQUIRE(a.object_in_body_valid);
  CHECK(std::fabs(a.object_in_body[0]) > 0.01f);
  CHECK(d_pos(am, b) < 1e-4);
  CHECK(d_pos(a, b) > 1.9 * std::fabs(a.object_in_body[0]) - 1e-4);
}

TEST_CASE("culled and full input give the same feature on real frames", "[feature][real]") {
  // Three CMU clips with a box where the right hand is mid-clip: close contact, reaching and
  // frames where the box is far away.
  int clips = 0;
  long all_left_out = 0, all_samples = 0;
  for (const char* name : {"115_02.bvh", "141_09.bvh", "143_18.bvh"}) {
    auto real = test::cmu_frames(name, 8);
    if (!real) {
      WARN("SKIPPED: " BISECTOR_SHARED_DATA "/cmu/" << name << " is absent");
      continue;
    }
    ++clips;
    INFO(name);
    PipelineConfig culled_cfg, full_cfg;
    full_cfg.ibs.cull = false;
    auto obj = test::box_object({0.2, 0.15, 0.15}, 1000);
    FeatureEngine culled(real->rig, culled_cfg, obj), full(real->rig, full_cfg, obj);
    std::vector<FrameFeature> fc, ff;
    long left_out = 0, samples = 0;
    for (const RigFrame& f : real->frames) {
      fc.push_back(culled.compute(f));
      ff.push_back(full.compute(f));
      REQUIRE(fc.back().valid == ff.back().valid);
      left_out += fc.back().ibs.culled_sites + (1000 - fc.back().ibs.object_sites);
      samples += static_cast<long>(culled.body().size()) + 1000;
      CHECK(ff.back().ibs.culled_sites == 0);
    }
    // Culling does leave a good part of the samples out...
    // (143_18 holds the box against the body most of the time: about 22%; the others 40-50%.)
    CHECK(left_out > samples / 6);
    all_left_out += left_out;
    all_samples += samples;
    std::vector<double> between;
    for (size_t i = 0; i < ff.size(); ++i)
      for (size_t j = i + 1; j < ff.size(); ++j)
        if (ff[i].valid && ff[j].valid) between.push_back(frame_distance(ff[i], ff[j], full_cfg.feature));
    REQUIRE(between.size() >= 10);
    std::nth_element(between.begin(), between.begin() + between.size() / 2, between.end());
    const double median = between[between.size() / 2];
    REQUIRE(median > 0.0);
    for (size_t i = 0; i < ff.size(); ++i) {
      if (!ff[i].valid) continue;
      const double d = frame_distance(fc[i], ff[i], full_cfg.feature);
      INFO("frame " << i << ": d(culled, full) = " << d << ", median inter-frame d = " << median);
      // ... and changes the feature by less than 1% of the median distance between frames
      // (the bound). In fact by rounding only: the kept ridges are cut back to the
      // full diagram's, the shell is the full scene's, and the left-out sites have no ridge
      // above cull_weight of the frame's best, so PFH points (drawn per ridge) agree too.
      CHECK(d < 0.01 * median);
      CHECK(d < 1e-4 * median);
    }
  }
  if (clips == 0) {
    WARN("SKIPPED: no CMU clip under " BISECTOR_SHARED_DATA "/cmu");
    return;
  }
  CHECK(all_left_out > all_samples / 3);
}

TEST_CASE("every weighty ridge lies in its sites' free cones on real frames", "[feature][real]") {
  // What culling relies on (object_model.h, body_model.h): the centre of a ridge is in the
  // free cone of each of its sites at the level of the site's distance bound.
  auto real = test::cmu_frames("115_02.bvh", 6);
  if (!real) {
    WARN("SKIPPED: " BISECTOR_SHARED_DATA "/cmu/115_02.bvh is absent");
    return;
  }
  PipelineConfig cfg;
  cfg.ibs.cull = false;
  auto obj = test::box_object({0.2, 0.15, 0.15}, 1000);
  FeatureEngine engine(real->rig, cfg, obj);
  const BodyModel& body = engine.body();
  long checked = 0, solid_checked = 0;
  auto inside = [](const Eigen::Vector3d& e, const FreeCone& c) {
    if (c.half_angle >= M_PI) return true;
    if (c.half_angle < 0.0f) return false;
    return std::acos(std::clamp(e.dot(c.axis.cast<double>()), -1.0, 1.0)) <= c.half_angle;
  };
  for (const RigFrame& f : real->frames) {
    const FrameIbs a = engine.analyse(f);
    if (!a.feature.valid) continue;
    const Eigen::Matrix3d ro = f.object.orientation.normalized().toRotationMatrix();
    // Bones whose solid zone holds no object sample.
    std::array<bool, kBoneCount> solid{};
    for (int b = 0; b < kBoneCount; ++b) {
      const Bone bone = static_cast<Bone>(b);
      const double m = body.solid_margin(bone) + 1e-6, R = real->rig.bones[b].radius + m;
      const Eigen::Vector3d dir = f.bones[b].orientation.normalized() * Eigen::Vector3d::UnitY();
      solid[b] = true;
      for (const auto& p : a.object_world) {
        const Eigen::Vector3d v = p - f.bones[b].position;
        const double y = v.dot(dir);
        if (y > -R && y < real->rig.bones[b].length + R && (v - y * dir).norm() < R) solid[b] = false;
      }
    }
    for (size_t k = 0; k < a.ibs.ridges.size(); ++k) {
      if (!(a.weights[k] > 0.0)) continue;
      const IbsRidge& r = a.ibs.ridges[k];
      const int bs = a.site_sample[r.body_site], os = a.site_sample[r.object_site];
      const Bone bone = body.bone_of(bs);
      const Eigen::Quaterniond rb = f.bone(bone).orientation.normalized();
      const Eigen::Vector3d& pb = a.body_world[bs];
      const Eigen::Vector3d& po = a.object_world[os];
      const double nn = obj->nearest(ro.transpose() * (pb - f.object.position)).second;
      const int lb_level = free_cone_level(0.5 * nn);
      if (lb_level >= 0) {
        const Eigen::Vector3d e = rb.inverse() * (r.centre - pb).normalized();
        INFO("body sample " << bs << " level " << lb_level);
        CHECK(inside(e, body.free_cone(bs, lb_level)));
        ++checked;
        if (solid[static_cast<int>(bone)]) {
          CHECK(inside(e, body.free_cone(bs, lb_level, true)));
          ++solid_checked;
        }
      }
      double lb = std::numeric_limits<double>::infinity();
      for (int b = 0; b < kBoneCount; ++b) {
        const Eigen::Vector3d dir = f.bones[b].orientation.normalized() * Eigen::Vector3d::UnitY();
        const double t = std::clamp((po - f.bones[b].position).dot(dir), 0.0, real->rig.bones[b].length);
        lb = std::min(lb, (po - f.bones[b].position - t * dir).norm() - real->rig.bones[b].radius - 1e-5);
      }
      const int ob_level = free_cone_level(0.5 * lb);
      if (ob_level >= 0) {
        const Eigen::Vector3d e = ro.transpose() * (r.centre - po).normalized();
        INFO("object sample " << os << " level " << ob_level);
        CHECK(inside(e, obj->free_cone(os, ob_level)));
        ++checked;
      }
    }
  }
  CHECK(checked > 500);
  CHECK(solid_checked > 100);
}

TEST_CASE("invalid frames give a reason, never a crash", "[feature]") {
  const RigConfig rig = test::test_rig();
  PipelineConfig cfg;
  auto obj = test::box_object({0.2, 0.15, 0.15}, 1000);
  FeatureEngine engine(rig, cfg, obj);
  SECTION("no object") {
    FeatureEngine none(rig, cfg, nullptr);
    const FrameFeature f = none.compute(box_at_right_hand(rig));
    CHECK_FALSE(f.valid);
    CHECK_THAT(f.invalid_reason, Catch::Contains("no object"));
  }
  SECTION("object far from the body: empty IBS") {
    RigFrame f = box_at_right_hand(rig);
    f.object.position = Eigen::Vector3d(40, 0, 1);
    const FrameFeature r = engine.compute(f);
    CHECK_FALSE(r.valid);
    CHECK_THAT(r.invalid_reason, Catch::Contains("empty IBS"));
  }
  SECTION("NaN bone pose") {
    RigFrame f = box_at_right_hand(rig);
    f.bone(Bone::left_shin).position.y() = std::nan("");
    const FrameFeature r = engine.compute(f);
    CHECK_FALSE(r.valid);
    CHECK_THAT(r.invalid_reason, Catch::Contains("left_shin") && Catch::Contains("not finite"));
  }
  SECTION("NaN object pose, invalid object, invalid bone") {
    RigFrame f = box_at_right_hand(rig);
    f.object.orientation.x() = std::nan("");
    CHECK_THAT(engine.compute(f).invalid_reason, Catch::Contains("object pose"));
    f = box_at_right_hand(rig);
    f.object_valid = false;
    CHECK_THAT(engine.compute(f).invalid_reason, Catch::Contains("object"));
    f = box_at_right_hand(rig);
    f.bone_valid[3] = false;
    CHECK_THAT(engine.compute(f).invalid_reason, Catch::Contains("left_forearm"));
  }
  SECTION("a single object sample, a flat object, an object inside the body") {
    FeatureEngine one(rig, cfg,
                      std::make_shared<const ObjectModel>(test::box_mesh({0.1, 0.1, 0.1}),
                                                          std::vector<Eigen::Vector3d>{{0, 0, 0}}));
    const FrameFeature r = one.compute(box_at_right_hand(rig));
    CHECK((r.valid || !r.invalid_reason.empty()));
    std::vector<Eigen::Vector3d> flat;
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) flat.emplace_back(0.01 * i, 0.01 * j, 0.0);
    FeatureEngine plane(rig, cfg,
                        std::make_shared<const ObjectModel>(test::box_mesh({0.1, 0.1, 0.1}), flat));
    CHECK(plane.compute(box_at_right_hand(rig)).valid);
    RigFrame inside = box_at_right_hand(rig);
    inside.object.position = inside.bone(Bone::torso).apply(Eigen::Vector3d(0, 0.3, 0));
    const FrameFeature in = engine.compute(inside);
    CHECK((in.valid || !in.invalid_reason.empty()));
  }
  SECTION("the object coincides with body samples") {
    std::vector<Eigen::Vector3d> w;
    engine.body().transform(box_at_right_hand(rig), w);
    const size_t h0 = engine.body().bone_begin(Bone::right_hand);
    std::vector<Eigen::Vector3d> same(w.begin() + h0, w.begin() + h0 + 30);
    FeatureEngine dup(rig, cfg,
                      std::make_shared<const ObjectModel>(test::box_mesh({0.1, 0.1, 0.1}), same));
    RigFrame f = box_at_right_hand(rig);
    f.object = Pose{};  // object coordinates = world: its samples sit exactly on the hand's
    const FrameFeature r = dup.compute(f);
    CHECK((r.valid || !r.invalid_reason.empty()));
  }
}

TEST_CASE("the feature says where the object is relative to the body, in body sizes") {
  const RigConfig rig = test::test_rig();
  PipelineConfig cfg;
  FeatureEngine engine(rig, cfg, test::box_object({0.2, 0.15, 0.15}, 1000));
  RigFrame f = box_at_right_hand(rig);
  const FrameFeature a = engine.compute(f);
  REQUIRE(a.valid);
  REQUIRE(a.object_in_body_valid);
  // The box's samples are centred on its origin: its position in the torso frame, over the size.
  const Eigen::Vector3d expect = f.bone(Bone::torso).inverse().apply(f.object.position) / body_size(rig);
  for (int i = 0; i < 3; ++i) CHECK(a.object_in_body[i] == Approx(expect[i]).margin(1e-3));
  // Moving the whole scene (body and object) changes nothing; moving the object does.
  RigFrame g = f;
  const Pose shift{Eigen::Vector3d(1.0, -2.0, 0.0), Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()))};
  for (auto& b : g.bones) b = shift * b;
  g.object = shift * g.object;
  const FrameFeature b = engine.compute(g);
  for (int i = 0; i < 3; ++i) CHECK(b.object_in_body[i] == Approx(a.object_in_body[i]).margin(1e-5));
  g = f;
  g.object.position.z() += 0.2;
  const FrameFeature c = engine.compute(g);
  CHECK(c.object_in_body[1] != Approx(a.object_in_body[1]).margin(1e-3));  // torso +Y is up
  CHECK(body_size(rig) == Approx(0.56 + 0.45 + 0.43));
}
