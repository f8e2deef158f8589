// Feature methods: ours equal the pipeline's eq. 4/5 distances; each baseline's distance on a
// hand-computed case; box bounds; blob round trips and errors.
#include <bisector/recognizer/methods.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace bisector;
using namespace bisector::recognizer;

namespace {
pipeline::FrameFeature random_feature(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  pipeline::FrameFeature f;
  f.valid = true;
  f.time = u(rng);
  f.frame_no = 42;
  for (int r = 0; r < pipeline::kLevelCount; ++r) {
    f.V[r].resize(pipeline::kLevelSizes[r]);
    for (auto& v : f.V[r]) v = u(rng);
  }
  for (auto& v : f.pfh) v = u(rng) / 60.0f;
  f.ibs.ridges = 17;
  f.ibs.area = 0.25;
  return f;
}

// A rig whose end-effector bones (head, hands, feet) are 1 m long, all others 0.5 m.
RigConfig unit_rig() {
  RigConfig rig;
  for (auto& b : rig.bones) b.length = 0.5, b.radius = 0.05;
  for (Bone b : {Bone::head, Bone::left_hand, Bone::right_hand, Bone::left_foot, Bone::right_foot})
    rig.bone(b).length = 1.0;
  return rig;
}

// Every bone at the origin with identity orientation; the object at (3, 0, 0).
RigFrame origin_frame() {
  RigFrame f;
  f.bone_valid.fill(true);
  f.object_valid = true;
  f.object.position = Eigen::Vector3d(3, 0, 0);
  return f;
}

double dist(const FeatureMethod& m, const RigFrame& a, const RigFrame& b, const RigConfig& rig) {
  const auto fa = m.compute(a, rig, nullptr), fb = m.compute(b, rig, nullptr);
  REQUIRE(fa.valid);
  REQUIRE(fb.valid);
  REQUIRE(static_cast<int>(fa.flat.size()) == m.dim());
  return m.distance(fa.flat.data(), fb.flat.data());
}
}  // namespace

TEST_CASE("ours: the flat distances are the pipeline's d_multi, d_pfh and eq. 5", "[methods]") {
  const PipelineConfig cfg;
  const auto both = make_method("multi_pfh", cfg);
  const auto multi = make_method("multi", cfg);
  const auto pfh = make_method("pfh", cfg);
  std::mt19937 rng(1);
  for (int t = 0; t < 50; ++t) {
    auto a = random_feature(rng), b = random_feature(rng);
    // The paper's methods ignore the object's position, even where it is known.
    if (t % 2) {
      a.object_in_body = {0.3f, -0.1f, 0.2f * static_cast<float>(t)};
      a.object_in_body_valid = b.object_in_body_valid = true;
    }
    const RigFrame rf;
    const auto ma = both->compute(rf, RigConfig{}, &a), mb = both->compute(rf, RigConfig{}, &b);
    CHECK(both->distance(ma.flat.data(), mb.flat.data()) ==
          Approx(pipeline::paper_frame_distance(a, b, cfg.feature)).epsilon(1e-5));
    CHECK(pipeline::paper_frame_distance(a, b, cfg.feature) ==
          Approx(cfg.feature.w1 * pipeline::d_multi(a, b, cfg.feature) + cfg.feature.w2 * pipeline::d_pfh(a, b)));
    CHECK(both->keyframe_distance(ma.flat.data(), mb.flat.data()) ==
          Approx(pipeline::d_multi(a, b, cfg.feature)).epsilon(1e-5));
    const auto xa = multi->compute(rf, RigConfig{}, &a), xb = multi->compute(rf, RigConfig{}, &b);
    CHECK(multi->distance(xa.flat.data(), xb.flat.data()) ==
          Approx(pipeline::d_multi(a, b, cfg.feature)).epsilon(1e-5));
    const auto pa = pfh->compute(rf, RigConfig{}, &a), pb = pfh->compute(rf, RigConfig{}, &b);
    CHECK(pfh->distance(pa.flat.data(), pb.flat.data()) ==
          Approx(pipeline::d_pfh(a, b)).epsilon(1e-5));
  }
  CHECK(both->keyframe_mode() == ThresholdMode::absolute);
  CHECK(both->keyframe_threshold() == cfg.keyframes.threshold);  // the pipeline config's (§4.1)
  pipeline::FrameFeature invalid;
  CHECK_FALSE(both->compute(RigFrame{}, RigConfig{}, &invalid).valid);
}

TEST_CASE("POS: summed joint displacement in the root frame", "[methods]") {
  const auto m = make_method("pos", PipelineConfig{});
  const RigConfig rig = unit_rig();
  RigFrame a = origin_frame(), b = a;
  // Moving the right hand moves two joints (wrist and hand tip) by 0.5 m each.
  b.bone(Bone::right_hand).position = Eigen::Vector3d(0.3, 0.4, 0.0);
  CHECK(dist(*m, a, b, rig) == Approx(1.0));
  // Moving the whole body with its root changes nothing; moving the object neither.
  RigFrame c = a;
  for (auto& p : c.bones) p.position += Eigen::Vector3d(5, -2, 1);
  c.object.position = Eigen::Vector3d(-9, 9, 9);
  CHECK(dist(*m, a, c, rig) == Approx(0.0).margin(1e-6));
  // POS does not need the object.
  RigFrame d = a;
  d.object_valid = false;
  CHECK(m->compute(d, rig, nullptr).valid);
}

TEST_CASE("RELA-COOR: Euclidean distance of object centre and joints in the root frame",
          "[methods]") {
  const auto m = make_method("rela_coor", PipelineConfig{});
  const RigConfig rig = unit_rig();
  RigFrame a = origin_frame(), b = a;
  b.object.position = Eigen::Vector3d(4, 0, 0);
  CHECK(dist(*m, a, b, rig) == Approx(1.0));
  b.bone(Bone::right_hand).position = Eigen::Vector3d(0.3, 0.4, 0.0);
  // Object 1, wrist 0.5, hand tip 0.5: sqrt(1 + 0.25 + 0.25).
  CHECK(dist(*m, a, b, rig) == Approx(std::sqrt(1.5)));
  RigFrame c = a;
  c.object_valid = false;
  CHECK_FALSE(m->compute(c, rig, nullptr).valid);
}

TEST_CASE("RELA-DIS: L1 over pairwise joint/object distances", "[methods]") {
  const auto m = make_method("rela_dis", PipelineConfig{});
  const RigConfig rig = unit_rig();
  RigFrame a = origin_frame(), b = a;
  b.object.position = Eigen::Vector3d(4, 0, 0);
  // 14 joints at the origin: 3 -> 4 each; 5 end-effector tips at (0, 1, 0): sqrt(10) ->
  // sqrt(17) each; joint-joint distances unchanged.
  CHECK(dist(*m, a, b, rig) == Approx(14.0 + 5.0 * (std::sqrt(17.0) - std::sqrt(10.0))));
  CHECK(m->dim() == 190);
}

TEST_CASE("RELA-TRANS: squared L2 over flattened relative SE(3)", "[methods]") {
  const auto m = make_method("rela_trans", PipelineConfig{});
  const RigConfig rig = unit_rig();
  RigFrame a = origin_frame(), b = a;
  b.object.position = Eigen::Vector3d(4, 0, 0);
  // 14 bone-object pairs, translation differs by 1 in each: 14 x 1^2.
  CHECK(dist(*m, a, b, rig) == Approx(14.0));
  RigFrame c = a;
  c.object.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  // ||Rz(90) - I||_F^2 = 4 for each of the 14 pairs; translations unchanged.
  CHECK(dist(*m, a, c, rig) == Approx(56.0));
  CHECK(m->dim() == 12 * 105);
}

TEST_CASE("box lower bounds hold for every method", "[methods]") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const auto& name : method_names()) {
    const auto m = make_method(name, PipelineConfig{});
    const int d = m->dim();
    for (int t = 0; t < 30; ++t) {
      std::vector<float> lo(d), hi(d), x(d), q(d);
      for (int k = 0; k < d; ++k) {
        const float a = u(rng), b = u(rng);
        lo[k] = std::min(a, b), hi[k] = std::max(a, b);
        x[k] = lo[k] + (hi[k] - lo[k]) * (u(rng) + 1.0f) / 2.0f;
        q[k] = 2.0f * u(rng);
      }
      INFO(name);
      CHECK(m->box_lower_bound(q.data(), lo.data(), hi.data()) <=
            m->distance(q.data(), x.data()) + 1e-9);
      CHECK(m->box_lower_bound(x.data(), lo.data(), hi.data()) == Approx(0.0).margin(1e-12));
    }
  }
}

TEST_CASE("blobs round-trip and bad blobs are errors", "[methods]") {
  std::mt19937 rng(2);
  const auto f = random_feature(rng);
  const auto blob = encode_frame_feature(f);
  const auto back = decode_frame_feature(blob.data(), blob.size());
  REQUIRE(back.ok());
  CHECK(back->valid);
  CHECK(back->V[3] == f.V[3]);
  CHECK(back->pfh == f.pfh);
  CHECK(back->frame_no == 42);
  CHECK(back->ibs.ridges == 17);
  for (size_t cut : {size_t{0}, size_t{5}, blob.size() / 2, blob.size() - 1}) {
    const auto r = decode_frame_feature(blob.data(), cut);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().offset.has_value());
  }
  const auto pos = make_method("pos", PipelineConfig{});
  const RigConfig rig = unit_rig();
  const auto mf = pos->compute(origin_frame(), rig, nullptr);
  const auto pb = pos->encode(mf);
  const auto pr = pos->decode(pb.data(), pb.size());
  REQUIRE(pr.ok());
  CHECK(pr->flat == mf.flat);
  const auto dis = make_method("rela_dis", PipelineConfig{});
  CHECK_FALSE(dis->decode(pb.data(), pb.size()).ok());  // wrong length for that method
  const auto packed = pack_blobs({blob, pb, {}});
  const auto un = unpack_blobs(packed.data(), packed.size());
  REQUIRE(un.ok());
  CHECK(un->size() == 3);
  CHECK((*un)[1] == pb);
  CHECK_FALSE(unpack_blobs(packed.data(), packed.size() - 3).ok());
}

TEST_CASE("method names", "[methods]") {
  CHECK(parse_method_list("all").size() == 8);  // the paper's three, multi_pfh_rel, four baselines
  CHECK(parse_method_list("pos,multi_pfh") == std::vector<std::string>{"pos", "multi_pfh"});
  CHECK_THROWS_AS(parse_method_list("pos,nope"), BisectorError);
  CHECK_THROWS_AS(make_method("nope", PipelineConfig{}), BisectorError);
}

TEST_CASE("extended: multi_pfh_rel is eq. 5 plus 0.02 x the L1 of the object's body-relative position", "[methods]") {
  PipelineConfig cfg;
  CHECK(kPositionWeight == 0.02);
  CHECK(cfg.feature.w3 == 0.0);  // the live recognizer's default: the paper's eq. 5
  // What the live recognizer computes with w3 = kPositionWeight.
  cfg.feature.w3 = kPositionWeight;
  const auto rel = make_method("multi_pfh_rel", cfg);
  const auto paper = make_method("multi_pfh", cfg);
  REQUIRE(rel->dim() == paper->dim() + 3);
  std::mt19937 rng(7);
  for (int k = 0; k < 20; ++k) {
    auto a = random_feature(rng), b = random_feature(rng);
    a.object_in_body = {0.1f * k, -0.2f, 0.3f};
    b.object_in_body = {0.0f, 0.1f * k, -0.4f};
    a.object_in_body_valid = b.object_in_body_valid = true;
    const auto fa = rel->compute(RigFrame{}, RigConfig{}, &a), fb = rel->compute(RigFrame{}, RigConfig{}, &b);
    REQUIRE(fa.valid);
    const double l1 = std::abs(a.object_in_body[0] - b.object_in_body[0]) +
                      std::abs(a.object_in_body[1] - b.object_in_body[1]) +
                      std::abs(a.object_in_body[2] - b.object_in_body[2]);
    CHECK(rel->distance(fa.flat.data(), fb.flat.data()) ==
          Approx(pipeline::paper_frame_distance(a, b, cfg.feature) + 0.02 * l1).epsilon(1e-5));
    CHECK(rel->distance(fa.flat.data(), fb.flat.data()) ==
          Approx(pipeline::frame_distance(a, b, cfg.feature)).epsilon(1e-5));
    CHECK(pipeline::d_pos(a, b) == Approx(l1));
    // Key-frames as MULTI+PFH: d_multi only.
    CHECK(rel->keyframe_distance(fa.flat.data(), fb.flat.data()) ==
          Approx(pipeline::d_multi(a, b, cfg.feature)).epsilon(1e-5));
  }
  // A frame without the position is not a valid frame of this method, and the recognizer's
  // distance leaves the term out where either frame lacks it.
  auto c = random_feature(rng), d = random_feature(rng);
  CHECK_FALSE(rel->compute(RigFrame{}, RigConfig{}, &c).valid);
  d.object_in_body = {1.0f, 1.0f, 1.0f};
  d.object_in_body_valid = true;
  CHECK(pipeline::d_pos(c, d) == 0.0);
  CHECK(pipeline::frame_distance(c, d, cfg.feature) == pipeline::paper_frame_distance(c, d, cfg.feature));
  // w3 = 0 is the paper's eq. 5; and the method does not depend on it.
  PipelineConfig paper_cfg = cfg;
  paper_cfg.feature.w3 = 0.0;
  c.object_in_body_valid = true;
  CHECK(pipeline::frame_distance(c, d, paper_cfg.feature) == pipeline::paper_frame_distance(c, d, cfg.feature));
  CHECK(pipeline::frame_distance(c, d, cfg.feature) > pipeline::paper_frame_distance(c, d, cfg.feature));
  const auto rel_paper = make_method("multi_pfh_rel", paper_cfg);
  const auto fc = rel_paper->compute(RigFrame{}, RigConfig{}, &c), fd = rel_paper->compute(RigFrame{}, RigConfig{}, &d);
  CHECK(rel_paper->distance(fc.flat.data(), fd.flat.data()) == Approx(pipeline::frame_distance(c, d, cfg.feature)).epsilon(1e-5));
}

TEST_CASE("IBS feature blobs carry the object's position (version 2) and read version 1", "[methods]") {
  std::mt19937 rng(3);
  auto f = random_feature(rng);
  f.object_in_body = {0.25f, -0.5f, 1.0f};
  f.object_in_body_valid = true;
  auto blob = encode_frame_feature(f);
  auto back = decode_frame_feature(blob.data(), blob.size());
  REQUIRE(back.ok());
  CHECK(back->object_in_body_valid);
  CHECK(back->object_in_body == f.object_in_body);
  // The same blob as version 1 wrote it: no position at the end.
  std::vector<uint8_t> v1(blob.begin(), blob.end() - 13);
  v1[1] = 1;
  auto old = decode_frame_feature(v1.data(), v1.size());
  INFO((old.ok() ? "" : old.error().to_string()));
  REQUIRE(old.ok());
  CHECK_FALSE(old->object_in_body_valid);
  CHECK(old->pfh == f.pfh);
  // Truncated in the position: an error at its offset.
  std::vector<uint8_t> cut(blob.begin(), blob.end() - 2);
  auto bad = decode_frame_feature(cut.data(), cut.size());
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("object position") != std::string::npos);
}
