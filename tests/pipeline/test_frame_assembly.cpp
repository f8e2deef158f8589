// FrameAssembler: device frames to RigFrames through the rig's calibration; a briefly missing
// sensor holds its last pose, then its bone goes invalid; NaN, non-unit and out-of-volume poses
// are rejected; unknown sensors and late samples are counted and ignored.
#include <bisector/pipeline/frame_assembly.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace bisector;
using namespace bisector::pipeline;

namespace {

const RigConfig& rig() {
  static const RigConfig r = default_rig();
  return r;
}

Pose sensor_pose(uint16_t id, uint64_t frame) {
  const Eigen::Vector3d p(0.05 * id, 0.01 * static_cast<double>(frame), 1.0);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * id, Eigen::Vector3d::UnitZ()));
  return {p, q};
}

SensorSample sample(uint16_t id, uint64_t frame, double host) {
  SensorSample s;
  s.sensor_id = id;
  s.frame_no = frame;
  s.device_time = static_cast<double>(frame) / 240.0;
  s.host_time = host;
  const Pose p = sensor_pose(id, frame);
  s.position = p.position, s.orientation = p.orientation;
  return s;
}

// Every sensor of the rig for device frame `frame`, except `skip`.
std::vector<SensorSample> device_frame(uint64_t frame, int skip = -1) {
  std::vector<SensorSample> v;
  int k = 0;
  for (uint16_t id : rig().sensor_ids()) {
    if (id != skip) v.push_back(sample(id, frame, 10.0 + static_cast<double>(frame) / 240.0 + 1e-4 * k));
    ++k;
  }
  return v;
}

std::vector<RigFrame> run(FrameAssembler& a, const std::vector<std::vector<SensorSample>>& frames) {
  std::vector<RigFrame> out;
  for (const auto& f : frames)
    for (const auto& s : f) a.push(s, out);
  a.finish(out);
  return out;
}

uint16_t sensor_of(Bone b) { return *rig().bone(b).sensor; }

}  // namespace

TEST_CASE("complete device frames become valid frames through the calibration", "[assembly]") {
  FrameAssembler a(rig(), LiveConfig{});
  const auto out = run(a, {device_frame(1), device_frame(2), device_frame(3)});
  REQUIRE(out.size() == 3);
  for (size_t i = 0; i < out.size(); ++i) {
    const RigFrame& f = out[i];
    CHECK(f.frame_no == i + 1);
    CHECK(f.body_valid());
    CHECK(f.object_valid);
    CHECK(f.time == Approx(10.0 + static_cast<double>(i + 1) / 240.0));  // the earliest sample's
    for (int b = 0; b < kBoneCount; ++b) {
      const BoneSpec& spec = rig().bones[b];
      const Pose want = bone_pose_from(sensor_pose(*spec.sensor, f.frame_no), spec.sensor_in_bone);
      CHECK((f.bones[b].position - want.position).norm() < 1e-12);
      CHECK(f.bones[b].orientation.angularDistance(want.orientation) < 1e-9);
    }
    // The object: the mean of its sensors' estimates.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& os : rig().object->sensors)
      c += bone_pose_from(sensor_pose(os.id, f.frame_no), os.sensor_in_object).position;
    c /= static_cast<double>(rig().object->sensors.size());
    CHECK((f.object.position - c).norm() < 1e-12);
  }
  CHECK(a.stats().frames == 3);
  CHECK(a.stats().invalid_frames == 0);
  CHECK(a.stats().samples == 3 * rig().sensor_ids().size());
}

TEST_CASE("a missing sensor holds its last pose for hold_frames frames, then its bone is invalid",
          "[assembly]") {
  LiveConfig cfg;
  cfg.hold_frames = 2;
  FrameAssembler a(rig(), cfg);
  const uint16_t hand = sensor_of(Bone::right_hand);
  const int bi = static_cast<int>(Bone::right_hand);
  const auto out = run(a, {device_frame(1), device_frame(2, hand), device_frame(3, hand),
                           device_frame(4, hand), device_frame(5)});
  REQUIRE(out.size() == 5);
  const Pose first = out[0].bones[bi];
  for (int i : {1, 2}) {
    CHECK(out[i].bone_valid[bi]);
    CHECK((out[i].bones[bi].position - first.position).norm() == 0.0);  // held, not moved
  }
  CHECK_FALSE(out[3].bone_valid[bi]);
  CHECK_FALSE(out[3].body_valid());
  CHECK(out[4].bone_valid[bi]);  // back
  CHECK(a.stats().held == 2);
  CHECK(a.stats().invalid_frames == 1);
}

TEST_CASE("NaN, non-unit and out-of-volume poses are rejected (the last pose held)", "[assembly]") {
  const uint16_t head = sensor_of(Bone::head);
  const int bi = static_cast<int>(Bone::head);
  auto bad = [&](uint64_t frame, int kind) {
    auto f = device_frame(frame);
    for (auto& s : f)
      if (s.sensor_id == head) {
        if (kind == 0) s.position.x() = std::numeric_limits<double>::quiet_NaN();
        if (kind == 1) s.orientation.coeffs() *= 1.5;
        if (kind == 2) s.position.z() = 7.5;  // beyond the 5 m half extent
        if (kind == 3) s.status = SensorStatus::missing;
      }
    return f;
  };
  FrameAssembler a(rig(), LiveConfig{});
  const auto out = run(a, {device_frame(1), bad(2, 0), bad(3, 1), bad(4, 2), bad(5, 3)});
  REQUIRE(out.size() == 5);
  for (int i = 1; i < 5; ++i) {
    CHECK(out[i].bone_valid[bi]);
    CHECK(out[i].bones[bi].position.allFinite());
    CHECK((out[i].bones[bi].position - out[0].bones[bi].position).norm() == 0.0);
  }
  CHECK(a.stats().rejected == 3);  // a sensor reporting "missing" is not a rejected pose
  CHECK(a.stats().held == 4);
}

TEST_CASE("unknown sensors and late samples are counted and change nothing", "[assembly]") {
  FrameAssembler a(rig(), LiveConfig{});
  auto f2 = device_frame(2);
  f2.push_back(sample(999, 2, 10.1));
  auto f3 = device_frame(3);
  f3.insert(f3.begin() + 3, sample(sensor_of(Bone::torso), 1, 10.2));  // frame 1 again, late
  const auto out = run(a, {device_frame(1), f2, f3});
  REQUIRE(out.size() == 3);
  CHECK(a.stats().unknown_sensor == 1);
  CHECK(a.stats().late == 1);
  for (const auto& f : out) CHECK(f.body_valid());
}

TEST_CASE("without frame numbers, a sensor reporting again starts the next frame", "[assembly]") {
  FrameAssembler a(rig(), LiveConfig{});
  std::vector<std::vector<SensorSample>> frames;
  for (uint64_t i = 1; i <= 4; ++i) {
    auto f = device_frame(i);
    for (auto& s : f) s.frame_no = 0;
    frames.push_back(f);
  }
  const auto out = run(a, frames);
  REQUIRE(out.size() == 4);
  for (const auto& f : out) CHECK(f.body_valid());
}

TEST_CASE("assemble_frames gives what a FrameAssembler fed sample by sample gives", "[assembly]") {
  std::vector<SensorSample> all;
  for (uint64_t i = 1; i <= 6; ++i)
    for (const auto& s : device_frame(i, i == 3 ? sensor_of(Bone::left_foot) : -1)) all.push_back(s);
  const auto whole = assemble_frames(all, rig());
  FrameAssembler a(rig(), LiveConfig{});
  std::vector<RigFrame> inc;
  for (const auto& s : all) a.push(s, inc);
  a.finish(inc);
  REQUIRE(whole.size() == inc.size());
  for (size_t i = 0; i < whole.size(); ++i) {
    CHECK(whole[i].frame_no == inc[i].frame_no);
    CHECK(whole[i].bone_valid == inc[i].bone_valid);
  }
}

TEST_CASE("each part carries what its sensor reported, the object the worst of its sensors",
          "[assembly]") {
  const uint16_t head = sensor_of(Bone::head), hand = sensor_of(Bone::left_hand);
  const int hi = static_cast<int>(Bone::head), li = static_cast<int>(Bone::left_hand);
  const auto& obj = rig().object->sensors;
  REQUIRE(obj.size() == 2);
  auto flagged = [&](uint64_t frame, SensorStatus head_status, SensorStatus obj0_status, int skip = -1) {
    auto f = device_frame(frame, skip);
    for (auto& s : f) {
      if (s.sensor_id == head) s.status = head_status;
      if (s.sensor_id == obj[0].id) s.status = obj0_status;
    }
    return f;
  };
  LiveConfig cfg;
  cfg.hold_frames = 1;
  FrameAssembler a(rig(), cfg);
  auto nan_head = device_frame(4);
  for (auto& s : nan_head)
    if (s.sensor_id == head) s.position.x() = std::numeric_limits<double>::quiet_NaN();
  const auto out = run(a, {device_frame(1), flagged(2, SensorStatus::distorted, SensorStatus::out_of_range),
                           flagged(3, SensorStatus::out_of_range, SensorStatus::ok, hand), nan_head,
                           device_frame(5, hand), device_frame(6, hand)});
  REQUIRE(out.size() == 6);
  for (const auto s : out[0].part_status) CHECK(s == SensorStatus::ok);
  // Distorted: used as it is; out of range: not used (the object from its other sensor).
  CHECK(out[1].part_status[hi] == SensorStatus::distorted);
  CHECK(out[1].bone_valid[hi]);
  CHECK(out[1].part_status[kBoneCount] == SensorStatus::out_of_range);
  CHECK(out[1].object_valid);
  // Out of range: the last pose held; a sensor that did not report is missing.
  CHECK(out[2].part_status[hi] == SensorStatus::out_of_range);
  CHECK(out[2].bone_valid[hi]);
  CHECK(out[2].part_status[li] == SensorStatus::missing);
  CHECK(out[2].part_status[kBoneCount] == SensorStatus::ok);
  // A pose the assembler rejects (NaN) is invalid, whatever the device said.
  CHECK(out[3].part_status[hi] == SensorStatus::invalid);
  CHECK(out[5].part_status[li] == SensorStatus::missing);
  CHECK_FALSE(out[5].bone_valid[li]);  // past hold_frames
}

TEST_CASE("worse_status orders ok < distorted < out_of_range < invalid < missing", "[assembly]") {
  const SensorStatus order[] = {SensorStatus::ok, SensorStatus::distorted, SensorStatus::out_of_range,
                                SensorStatus::invalid, SensorStatus::missing};
  for (size_t i = 0; i < 5; ++i)
    for (size_t j = 0; j < 5; ++j) {
      CHECK(worse_status(order[i], order[j]) == order[std::max(i, j)]);
    }
}
