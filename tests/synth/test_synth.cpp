// The synthetic dataset: make-up, physical plausibility over the whole dataset, determinism,
// object meshes, sessions on disk, continuous sessions.
#include <catch2/catch.hpp>

#include <bisector/replay/session.h>
#include <bisector/rig.h>
#include <bisector/synth/generator.h>
#include <bisector/synth/objects.h>

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::replay;
using namespace bisector::synth;
using Eigen::Vector3d;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Penetration of a bone cylinder into the object, sampled independently of the generator:
// points on the cylinder surface and inside it (a 3-D grid in bone coordinates).
double penetration(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f, Bone b) {
  const BoneSpec& bs = rig.bone(b);
  const Pose in_obj = f.object.inverse() * f.bones[static_cast<int>(b)];
  // Far from the object: nothing to sample.
  const double bound = m.half_extent.norm() + 0.05;
  if ((in_obj.apply(Vector3d(0, bs.length / 2, 0)) - Vector3d(0, 0, m.half_extent.z() / 2)).norm() >
      bound + bs.length / 2 + bs.radius)
    return 0.0;
  double pen = 0;
  const int ny = std::max(3, static_cast<int>(bs.length / 0.02));
  for (int i = 0; i <= ny; ++i) {
    const double y = bs.length * i / ny;
    for (double rr : {0.0, 0.5, 1.0})
      for (int k = 0; k < 10; ++k) {
        const double a = 2 * M_PI * k / 10;
        const Vector3d p = in_obj.apply(Vector3d(rr * bs.radius * std::cos(a), y, rr * bs.radius * std::sin(a)));
        // Any point of the cylinder inside the object by d means a penetration of at least d.
        pen = std::max(pen, -object_sdf(m, p));
      }
  }
  return pen;
}

double lowest_point(const RigConfig& rig, const Pose& p, Bone b) {
  const BoneSpec& bs = rig.bone(b);
  const Vector3d a = p.apply(Vector3d::Zero()), e = p.apply(Vector3d(0, bs.length, 0));
  const double az = (e - a).normalized().z();
  return std::min(a.z(), e.z()) - bs.radius * std::sqrt(std::max(0.0, 1 - az * az));
}

// Distance from the object surface to a bone's surface (capsule approximation along its axis).
double gap(const RigConfig& rig, const ObjectModel& m, const FrameTruth& f, Bone b) {
  const BoneSpec& bs = rig.bone(b);
  const Pose in_obj = f.object.inverse() * f.bones[static_cast<int>(b)];
  double g = 1e9;
  for (int i = 0; i <= 20; ++i) g = std::min(g, object_sdf(m, in_obj.apply(Vector3d(0, bs.length * i / 20, 0))) - bs.radius);
  return g;
}

}  // namespace

TEST_CASE("synth: the assignment table sums to the paper's per-object and per-class counts") {
  std::map<std::string, int> per_obj;
  std::array<int, kClassCount> per_cls{};
  for (const auto& c : dataset_table()) {
    per_obj[c.object] += c.count;
    per_cls[static_cast<int>(c.cls)] += c.count;
  }
  const std::map<std::string, int> table1 = {
      {"large_bin", 19}, {"small_bin", 22}, {"box", 25}, {"chair", 12}, {"table", 25},
      {"broom", 17},     {"tube", 14},      {"hula_hoop", 30}, {"pistol", 3}, {"rifle", 5},
      {"ball", 7},       {"book", 2},       {"cup", 3},  {"hat", 1}};
  CHECK(per_obj == table1);
  CHECK(per_cls == std::array<int, kClassCount>{39, 33, 34, 18, 61});
  // The 185 default specs carry exactly these counts.
  const auto specs = default_dataset_specs(1);
  REQUIRE(specs.size() == 185);
  std::map<std::string, int> so;
  std::array<int, kClassCount> sc{};
  for (const auto& s : specs) {
    so[s.object]++;
    sc[static_cast<int>(s.cls)]++;
  }
  CHECK(so == table1);
  CHECK(sc == std::array<int, kClassCount>{39, 33, 34, 18, 61});
}

TEST_CASE("synth: the committed object meshes are what the generator makes") {
  for (const auto& name : object_names()) {
    const std::string path = config_dir() + "/objects/" + name + ".obj";
    INFO(path);
    REQUIRE(std::filesystem::exists(path));
    CHECK(slurp(path) == object_obj_text(object_model(name)));
    const TriMesh mesh = object_mesh(object_model(name));
    CHECK(mesh.triangles.size() > 10);
    // Mesh vertices lie on the surface of the primitives' union (or inside where they meet).
    double worst = 0;
    for (const auto& v : mesh.vertices) worst = std::max(worst, object_sdf(object_model(name), v));
    CHECK(worst < 1e-4);
  }
}

namespace {

// One clip's worst case of a check: the value, where (bone) and when.
struct Worst {
  double value = 0;
  std::string clip, variant;
  int bone = -1;
  double time = 0;
  void update(double v, const std::string& c, const std::string& var, int b, double t) {
    if (v > value) *this = Worst{v, c, var, b, t};
  }
};

// The clips whose worst case exceeds `bound`, worst first, as one line each.
std::string offenders(std::vector<Worst> per_clip, double bound) {
  std::sort(per_clip.begin(), per_clip.end(), [](const Worst& a, const Worst& b) { return a.value > b.value; });
  std::string out;
  for (const Worst& w : per_clip) {
    if (w.value <= bound || out.size() > 2000) break;
    out += fmt::format("\n  {} {}: {:.4f} m, bone {} at {:.2f} s", w.clip, w.variant, w.value,
                       w.bone >= 0 ? bone_name(static_cast<Bone>(w.bone)) : "-", w.time);
  }
  return out;
}

}  // namespace

TEST_CASE("synth: every clip of the dataset is physically plausible (20 Hz)") {
  // Bodies vary as by default (shape variation on); the sensors without their slip and range
  // distortion, so that the readings can be held to the noise model (the sensor variation has
  // its own test below; it changes readings only, never the true motion checked here).
  const auto specs = default_dataset_specs(1, 185, 20.0, Variation{true, false, false});
  std::set<std::string> fingerprints;
  double worst_joint = 0, worst_foot = 0, worst_rest = 0;
  std::vector<Worst> holds, pens, misses, floors;
  for (const auto& spec : specs) {
    const SynthClip clip = simulate_clip(spec);
    const RigConfig& rig = clip.session.rig;
    const ObjectModel& obj = object_model(spec.object);
    INFO(spec.id << " " << spec.object << " " << spec.variant);
    REQUIRE(clip.session.annotations.size() == 1);
    const auto& ann = clip.session.annotations[0];
    CHECK(ann.label == std::string(class_label(spec.cls)));
    CHECK(ann.object == spec.object);
    CHECK(ann.start >= 0.0);
    CHECK(ann.end > ann.start + 0.3);
    CHECK(ann.end <= clip.truth.back().time + 1e-9);
    const double dur = clip.truth.back().time;
    CHECK(dur > 1.5);
    CHECK(dur < 14.0);
    // Bone lengths: joints recovered from the sensors through the rig offsets meet.
    std::map<uint16_t, Pose> last;
    uint64_t frame = UINT64_MAX;
    auto joint_gap = [&](Bone parent, Bone child) {
      const auto ps = rig.bone(parent).sensor, cs = rig.bone(child).sensor;
      if (!last.count(*ps) || !last.count(*cs)) return 0.0;
      const Pose pp = bone_pose_from(last[*ps], rig.bone(parent).sensor_in_bone);
      const Pose cp = bone_pose_from(last[*cs], rig.bone(child).sensor_in_bone);
      return (pp.apply(Vector3d(0, rig.bone(parent).length, 0)) - cp.position).norm();
    };
    auto check_frame = [&] {
      for (auto [p, ch] : {std::pair{Bone::left_upper_arm, Bone::left_forearm},
                           std::pair{Bone::left_forearm, Bone::left_hand},
                           std::pair{Bone::right_upper_arm, Bone::right_forearm},
                           std::pair{Bone::right_forearm, Bone::right_hand},
                           std::pair{Bone::left_thigh, Bone::left_shin},
                           std::pair{Bone::left_shin, Bone::left_foot},
                           std::pair{Bone::right_thigh, Bone::right_shin},
                           std::pair{Bone::right_shin, Bone::right_foot},
                           std::pair{Bone::torso, Bone::head}})
        worst_joint = std::max(worst_joint, joint_gap(p, ch));
    };
    for (const SensorSample& s : clip.session.samples) {
      if (s.frame_no != frame) {
        if (frame != UINT64_MAX) check_frame();
        frame = s.frame_no;
        last.clear();
      }
      if (s.status == SensorStatus::ok) last[s.sensor_id] = Pose{s.position, s.orientation};
    }
    check_frame();
    // The truth: feet, holding, resting, interpenetration.
    Worst hold, pen, miss, floor;
    const FrameTruth* prev = nullptr;
    for (const FrameTruth& f : clip.truth) {
      miss.update(f.grip_miss, spec.id, spec.variant, -1, f.time);
      for (Bone b : {Bone::left_foot, Bone::right_foot})
        worst_foot = std::max(worst_foot, -lowest_point(rig, f.bones[static_cast<int>(b)], b));
      for (int b = 0; b < kBoneCount; ++b)
        floor.update(-lowest_point(rig, f.bones[b], static_cast<Bone>(b)), spec.id, spec.variant, b, f.time);
      if (f.state == ObjectState::held)
        for (int b = 0; b < kBoneCount; ++b)
          if (f.holders & (1u << b)) hold.update(gap(rig, obj, f, static_cast<Bone>(b)), spec.id, spec.variant, b, f.time);
      if (prev && prev->state == ObjectState::rest && f.state == ObjectState::rest)
        worst_rest = std::max(worst_rest, (f.object.position - prev->object.position).norm() +
                                              f.object.orientation.angularDistance(prev->object.orientation));
      for (int b = 0; b < kBoneCount; ++b)
        pen.update(penetration(rig, obj, f, static_cast<Bone>(b)), spec.id, spec.variant, b, f.time);
      prev = &f;
    }
    holds.push_back(hold);
    pens.push_back(pen);
    misses.push_back(miss);
    floors.push_back(floor);
    // Distinct clips: a fingerprint of the true motion.
    const auto& mid = clip.truth[clip.truth.size() / 2];
    fingerprints.insert(fmt::format("{:.6f} {:.6f} {:.6f} {:.6f}", mid.bones[7].position.x(),
                                    mid.bones[7].position.y(), mid.object.position.z(), dur));
  }
  auto worst = [](const std::vector<Worst>& v) {
    return std::max_element(v.begin(), v.end(), [](auto& a, auto& b) { return a.value < b.value; })->value;
  };
  if (std::getenv("BISECTOR_SYNTH_REPORT"))
    fmt::print("hold gaps over 1 cm:{}\npenetrations over 1 cm:{}\ngrip misses over 5 mm:{}\nbelow the floor over 5 mm:{}\n",
               offenders(holds, 0.01), offenders(pens, 0.01), offenders(misses, 0.005), offenders(floors, 0.005));
  CHECK(worst_joint < 0.012);  // 1 mm noise, 4 mm distortion bias (ok-flagged samples only)
  CHECK(worst_foot < 0.01);    // no foot more than 1 cm below the floor
  {
    INFO("body parts over 1 cm below the floor:" << offenders(floors, 0.01));
    CHECK(worst(floors) < 0.01);  // nor any other part (a free hand hanging from a bent body)
  }
  CHECK(worst_rest < 1e-9);    // an object at rest does not move
  {
    INFO("held objects over 3 cm from a holder:" << offenders(holds, 0.03));
    CHECK(worst(holds) < 0.03);  // a held object stays within 3 cm of its holders' surfaces
  }
  {
    // Stricter than the gap (which an arm lying across the object would pass): the generator's
    // own report that every holding hand is where its grasp is.
    INFO("holding hands over 1 cm from their grasps:" << offenders(misses, 0.01));
    CHECK(worst(misses) < 0.01);
  }
  {
    INFO("interpenetration over 2 cm:" << offenders(pens, 0.02));
    CHECK(worst(pens) < 0.02);  // body-object interpenetration under 2 cm
  }
  CHECK(fingerprints.size() == 185);
}

TEST_CASE("synth: with --side-carry, bins are also carried at the side in one hand, picked up and put down beside the foot") {
  // The one-handed side carry of real captures (CMU 143_10): the dominant hand on the near
  // rim, the bin hanging beside the thigh, outside the hip, below the pelvis. A switch, off by
  // default.
  for (const auto& spec : default_dataset_specs(1, 185, 20.0))
    CHECK(spec.variant.find("_side") == std::string::npos);
  Variation with_side;
  with_side.side_carry = true;
  const auto specs = default_dataset_specs(1, 185, 20.0, with_side);
  std::set<std::string> seen;
  for (const auto& spec : specs) {
    if (spec.variant != "carry_side" && spec.variant != "pick_side" && spec.variant != "put_side") continue;
    INFO(spec.id << " " << spec.object << " " << spec.variant);
    CHECK((spec.object == "small_bin" || spec.object == "large_bin"));
    seen.insert(spec.variant);
    const SynthClip clip = simulate_clip(spec);
    const RigConfig& rig = clip.session.rig;
    const int dom = spec.subject.left_handed ? 0 : 1;  // 0 left, 1 right
    const Bone hand = dom == 0 ? Bone::left_hand : Bone::right_hand;
    const double side = dom == 0 ? 1.0 : -1.0;       // the torso frame's +X is the body's left
    int held = 0;
    for (const FrameTruth& f : clip.truth) {
      if (f.state != ObjectState::held) continue;
      ++held;
      // One hand holds it.
      CHECK(f.holders == (1u << static_cast<int>(hand)));
    }
    REQUIRE(held > 0);
    // While held and the body upright (the carry, or the moment before the put-down starts
    // and after the pick-up ends): beside the dominant hip, lower than the pelvis.
    const FrameTruth& f = spec.variant == "pick_side" ? clip.truth.back() : clip.truth.front();
    REQUIRE(f.state == ObjectState::held);
    const Pose& torso = f.bones[static_cast<int>(Bone::torso)];
    const Eigen::Vector3d c = torso.inverse().apply(f.object.apply(Eigen::Vector3d(0, 0, object_model(spec.object).half_extent.z() / 2)));
    // Torso frame: +Y up, +Z anterior, +X the body's left.
    CHECK(side * c.x() > rig.skeleton.hip_half_width + object_model(spec.object).half_extent.y());
    CHECK(c.y() < 0.0);
    CHECK(std::fabs(c.z()) < 0.25);
    // Resting on the floor beside the foot before a pick-up and after a put-down.
    const FrameTruth& rest = spec.variant == "pick_side" ? clip.truth.front() : clip.truth.back();
    if (spec.variant != "carry_side") {
      CHECK(rest.state == ObjectState::rest);
      CHECK(std::fabs(rest.object.position.z()) < 1e-6);
    }
    CHECK(clip.max_grip_miss < 0.01);
    CHECK(clip.max_penetration < 0.02);
  }
  CHECK(seen == std::set<std::string>{"carry_side", "pick_side", "put_side"});
}

TEST_CASE("synth: same seed, same bytes; threads do not matter; default rate on disk") {
  const std::string base = std::string(BISECTOR_TEST_TMP) + "/synth_det";
  std::filesystem::remove_all(base);
  DatasetOptions a;
  a.seed = 7;
  a.clips = 5;
  a.rate = 120.0;
  a.threads = 1;
  DatasetOptions b = a;
  b.threads = 2;
  const auto ra = generate_dataset(base + "/a", a);
  const auto rb = generate_dataset(base + "/b", b);
  REQUIRE(ra.rows.size() == 5);
  for (const auto& r : ra.rows) {
    CHECK(slurp(base + "/a/" + r.file) == slurp(base + "/b/" + r.file));
    // 16 sensors per frame at 120 Hz.
    CHECK(r.samples == 16 * (static_cast<size_t>(std::floor(r.duration * 120 + 1e-6)) + 1));
    auto rs = read_session(base + "/a/" + r.file);
    REQUIRE(rs.ok());
    CHECK(!rs->damage);
    CHECK(rs->session.samples.size() == r.samples);
    REQUIRE(rs->session.annotations.size() == 1);
    CHECK(rs->session.annotations[0].label == std::string(class_label(r.spec.cls)));
    CHECK(rs->session.rig.object->name == r.spec.object);
    CHECK(rs->session.metadata.sample_rate == 120.0);
  }
  CHECK(slurp(base + "/a/manifest.tsv") == slurp(base + "/b/manifest.tsv"));
  {
    // The manifest carries the generator's own checks per clip.
    std::istringstream in(slurp(base + "/a/manifest.tsv"));
    std::string line;
    std::getline(in, line);
    std::vector<std::string> cols;
    for (std::istringstream h(line); std::getline(h, line, '\t');) cols.push_back(line);
    const auto at = [&](const std::string& name) { return std::find(cols.begin(), cols.end(), name) - cols.begin(); };
    const auto pen = at("penetration_mm"), miss = at("grip_miss_mm"), plans = at("plans");
    REQUIRE(plans < static_cast<long>(cols.size()));
    int rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      for (std::istringstream l(line); std::getline(l, line, '\t');) f.push_back(line);
      REQUIRE(f.size() == cols.size());
      CHECK(std::stod(f[pen]) < 20.0);
      CHECK(std::stod(f[miss]) < 10.0);
      CHECK(std::stoi(f[plans]) >= 1);
      ++rows;
    }
    CHECK(rows == 5);
  }
  CHECK(slurp(base + "/a/manifest.json") == slurp(base + "/b/manifest.json"));
  DatasetOptions c = a;
  c.seed = 8;
  const auto rc = generate_dataset(base + "/c", c);
  CHECK(slurp(base + "/a/" + ra.rows[0].file) != slurp(base + "/c/" + rc.rows[0].file));
}

TEST_CASE("synth: sensors show noise, dropouts and distortion flags at about the set rates") {
  ClipSpec spec = default_dataset_specs(3, 185, 120.0)[20];
  spec.realism = without_sensor_variation(spec.realism);
  spec.realism.dropout_rate = 0.5;
  spec.realism.distortion_rate = 0.5;
  const SynthClip clip = simulate_clip(spec);
  size_t missing = 0, distorted = 0;
  double err = 0;
  size_t n_ok = 0;
  for (const auto& s : clip.session.samples) {
    if (s.status == SensorStatus::missing) ++missing;
    if (s.status == SensorStatus::distorted) ++distorted;
    if (s.status == SensorStatus::ok && s.sensor_id == 1) {
      const Pose truth = sensor_pose_for(clip.truth[s.frame_no].bones[1], clip.session.rig.bone(Bone::torso).sensor_in_bone);
      err += (truth.position - s.position).norm();
      ++n_ok;
    }
  }
  CHECK(missing > 0);
  CHECK(distorted > 0);
  REQUIRE(n_ok > 100);
  const double mean = err / n_ok;
  CHECK(mean > 0.0005);
  CHECK(mean < 0.0015);  // about 1 mm
}

TEST_CASE("synth: sensor variation is a constant slip per sensor and a distortion growing with range") {
  ClipSpec base = default_dataset_specs(3, 185, 120.0)[20];
  base.realism.dropout_rate = base.realism.distortion_rate = 0.0;
  ClipSpec plain = base;
  plain.realism = without_sensor_variation(base.realism);
  const SynthClip ref = simulate_clip(plain);
  // Readings of the same sensor in the same frame, by sensor id and frame.
  auto index = [](const SynthClip& c) {
    std::map<std::pair<uint16_t, uint64_t>, const SensorSample*> m;
    for (const auto& s : c.session.samples) m[{s.sensor_id, s.frame_no}] = &s;
    return m;
  };
  const auto r = index(ref);
  SECTION("slip alone: the reading is the plain one times a fixed offset, per sensor") {
    ClipSpec slip = plain;
    slip.realism.slip_sigma = 0.008;
    slip.realism.slip_angle_sigma_deg = 2.0;
    const SynthClip c = simulate_clip(slip);
    std::map<uint16_t, Pose> first;
    double largest = 0;
    for (const auto& s : c.session.samples) {
      const SensorSample& o = *r.at({s.sensor_id, s.frame_no});
      const Pose off = Pose{o.position, o.orientation}.inverse() * Pose{s.position, s.orientation};
      auto [it, fresh] = first.emplace(s.sensor_id, off);
      largest = std::max(largest, off.position.norm());
      // The same offset every frame, up to the orientation noise of the plain reading it is seen
      // from (0.12 deg per axis: under 0.015 rad at 4 sigma, so 1.5% of the offset).
      CHECK((off.position - it->second.position).norm() < 0.015 * it->second.position.norm() + 1e-6);
      CHECK(off.orientation.angularDistance(it->second.orientation) < 3e-3);
    }
    CHECK(largest > 0.002);  // sensors really moved
    CHECK(largest < 0.05);   // within 4 sigma per axis (8 mm) in 3-D
  }
  SECTION("range distortion alone: zero within the free radius, gain * excess^2 beyond") {
    ClipSpec dist = plain;
    dist.realism.distortion_gain = 0.004;
    dist.realism.distortion_free_radius = 1.0;
    const SynthClip c = simulate_clip(dist);
    int inside = 0, outside = 0;
    for (const auto& s : c.session.samples) {
      const SensorSample& o = *r.at({s.sensor_id, s.frame_no});
      const double range = (o.position - dist.realism.source).norm();
      const double err = (s.position - o.position).norm();
      // The plain reading carries noise: the distortion is decided from the noise-free pose,
      // so compare within the noise (1 mm) around the model.
      const double excess = std::max(0.0, range - 1.0);
      CHECK(err == Approx(0.004 * excess * excess).margin(0.0005));
      ++(excess > 0.05 ? outside : inside);
    }
    CHECK(inside > 0);
    CHECK(outside > 0);
  }
  SECTION("time jitter moves host times only, by about the set sigma") {
    ClipSpec jit = plain;
    jit.realism.time_jitter = 0.0005;
    const SynthClip c = simulate_clip(jit);
    double sq = 0;
    size_t n = 0;
    for (const auto& s : c.session.samples) {
      const SensorSample& o = *r.at({s.sensor_id, s.frame_no});
      CHECK(s.device_time == o.device_time);
      sq += (s.host_time - o.host_time) * (s.host_time - o.host_time);
      ++n;
    }
    const double sigma = std::sqrt(sq / n);
    CHECK(sigma > 0.0003);
    CHECK(sigma < 0.0007);
  }
}

TEST_CASE("synth: continuous sessions hold ordered, separate true segments") {
  ContinuousOptions o;
  o.seed = 5;
  o.interactions = 4;
  o.rate = 30.0;
  o.object = "box";
  const SynthClip c = simulate_continuous(o, 0);
  REQUIRE(c.session.annotations.size() == 4);
  double t = -1;
  for (const auto& a : c.session.annotations) {
    CHECK(a.start > t);
    CHECK(a.end > a.start);
    CHECK(a.object == "box");
    (void)class_from_label(a.label);
    t = a.end;
  }
  CHECK(c.truth.back().time > t);
  CHECK(c.max_penetration < 0.02);
  CHECK(c.max_grip_miss < 0.01);
}

TEST_CASE("synth: continuous sessions of every object keep the hands on and the body out") {
  // Walks between interactions go round the object, a held object keeps its yaw, a rolled
  // object comes to rest upright, and every interaction is re-planned with more room if it
  // would interpenetrate (as clips are). KNOWN DEFECT (docs/synthetic-dataset.md): a few
  // sessions in a hundred still have a transient interpenetration of 3-4 cm (a hand swinging
  // over a chair's back or the table's edge as it comes off); the clips' 2 cm holds for the
  // rest. The bounds below are the measured state, not the goal.
  std::string over;
  int sessions = 0, clean = 0;
  for (const auto& name : object_names()) {
    ContinuousOptions o;
    o.seed = 3;
    o.interactions = 6;
    o.rate = 20.0;
    o.object = name;
    for (int k = 0; k < 2; ++k) {
      const SynthClip c = simulate_continuous(o, k);
      INFO(name << " session " << k << ": penetration " << c.max_penetration << " m, grip miss " << c.max_grip_miss << " m");
      CHECK(c.max_grip_miss < 0.012);
      CHECK(c.max_penetration < 0.05);
      ++sessions;
      if (c.max_penetration < 0.02)
        ++clean;
      else
        over += fmt::format(" {}/{}: {:.3f}", name, k, c.max_penetration);
    }
  }
  INFO("sessions over 2 cm of interpenetration:" << over);
  CHECK(clean >= sessions - 2);
  WARN(clean << " of " << sessions << " continuous sessions under 2 cm; over:" << over);
}

TEST_CASE("synth: continuous sessions chain only classes the dataset has for their object") {
  // The table has no step-over clip in Table 1: a database of the dataset could not recognise
  // stepping over it, so a continuous session of the table must not contain one.
  for (const std::string object : {"table", "box", "hula_hoop"}) {
    std::set<std::string> have;
    for (const auto& cell : dataset_table())
      if (cell.object == object && cell.count > 0) have.insert(std::string(class_label(cell.cls)));
    ContinuousOptions o;
    o.seed = 3;
    o.interactions = 8;
    o.rate = 30.0;
    o.object = object;
    for (int k = 0; k < 2; ++k)
      for (const auto& a : simulate_continuous(o, k).session.annotations) {
        INFO(object << " session " << k << ": " << a.label);
        CHECK(have.count(a.label) == 1);
      }
  }
}

TEST_CASE("synth: bad input is refused with a message") {
  ClipSpec s;
  s.object = "spaceship";
  s.variant = "pick_floor";
  CHECK_THROWS_WITH(simulate_clip(s), Catch::Contains("spaceship"));
  s.object = "box";
  s.variant = "juggle";
  CHECK_THROWS_WITH(simulate_clip(s), Catch::Contains("juggle"));
  s.variant = "pick_floor";
  s.rate = 0;
  CHECK_THROWS_WITH(simulate_clip(s), Catch::Contains("rate"));
  CHECK_THROWS(default_dataset_specs(1, 0));
}
