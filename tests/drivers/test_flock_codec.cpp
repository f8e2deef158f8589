// The Flock of Birds / trakSTAR POS_QUAT decoder: the word layout and its sign, units, group
// mode addresses and rounds, resync at the phasing bit after garbage, reads split anywhere.
#include <bisector/drivers/flock/codec.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::flock;

namespace {

Pose pose_of(int k) {
  Pose p;
  p.position = {0.3 * std::sin(k), -0.5 + 0.02 * k, 0.2 * std::cos(0.7 * k)};
  p.orientation = Eigen::Quaterniond(
      Eigen::AngleAxisd(0.9 * k - 3.0, Eigen::Vector3d(1, -2, 0.5 + k).normalized()));
  return p;
}

// 36 inch range: positions in steps of 4 * 36 / 32768 inch (0.11 mm), quaternion components in
// steps of 4 / 32768.
constexpr double kPosTol = 0.5 * 4 * 36.0 / 32768.0 * 0.0254 + 1e-12;
constexpr double kAngTol = 1e-3;

}  // namespace

TEST_CASE("flock codec: word layout, sign and units from hand-made bytes") {
  // Word 0 = 0x8000 (-32768): x = -R inches; word 1 = 0x4000 >> ... : y = +R/2; z = 0;
  // quaternion (0.5, 0.5, 0.5, 0.5) = 0x1000 << 2 = 0x4000 -> bytes lo 0x00, hi 0x20.
  const std::vector<uint8_t> rec = {0x80, 0x40, 0x00, 0x20, 0x00, 0x00, 0x00,
                                    0x20, 0x00, 0x20, 0x00, 0x20, 0x00, 0x20};
  CHECK(record_word(rec, 0) == -32768);
  CHECK(record_word(rec, 1) == 16384);
  CHECK(record_word(rec, 2) == 0);
  FlockCodec c({72.0, false, 3, 100.0});
  SampleBatch out;
  c.feed(rec, 5.0, out);
  REQUIRE(out.samples.size() == 1);
  const auto& s = out.samples[0];
  CHECK(s.sensor_id == 3);
  CHECK(s.position.x() == Approx(-72 * 0.0254));
  CHECK(s.position.y() == Approx(36 * 0.0254));
  CHECK(s.position.z() == 0.0);
  CHECK(s.orientation.w() == Approx(0.5));
  CHECK(s.orientation.z() == Approx(0.5));
  CHECK(s.status == SensorStatus::ok);
  CHECK(s.host_time == 5.0);
}

TEST_CASE("flock codec: encoded records decode within the wire's precision, split anywhere") {
  std::vector<uint8_t> bytes;
  for (int k = 0; k < 50; ++k) append_pos_quat(bytes, pose_of(k), 36.0);
  REQUIRE(bytes.size() == 50 * kRecordSize);
  for (size_t chunk : {size_t(1), size_t(3), size_t(13), size_t(14), size_t(700)}) {
    FlockCodec c;
    SampleBatch out;
    for (size_t i = 0; i < bytes.size(); i += chunk)
      c.feed({bytes.data() + i, std::min(chunk, bytes.size() - i)}, NAN, out);
    REQUIRE(out.samples.size() == 50);
    for (int k = 0; k < 50; ++k) {
      const auto& s = out.samples[size_t(k)];
      const Pose want = pose_of(k);
      CHECK(s.frame_no == uint64_t(k));
      CHECK(s.host_time == Approx(k / 100.0));
      CHECK((s.position - want.position).cwiseAbs().maxCoeff() <= kPosTol);
      CHECK(s.orientation.angularDistance(want.orientation) < kAngTol);
    }
    CHECK(c.counters().resyncs == 0);
    CHECK(c.counters().bytes == bytes.size());
  }
}

TEST_CASE("flock codec: garbage and broken records resync at the next phasing bit") {
  std::vector<uint8_t> bytes = {0x11, 0x22, 0x7f};  // before the first record
  append_pos_quat(bytes, pose_of(0), 36.0);
  std::vector<uint8_t> broken;
  append_pos_quat(broken, pose_of(1), 36.0);
  bytes.insert(bytes.end(), broken.begin(), broken.begin() + 9);  // cut short
  append_pos_quat(bytes, pose_of(2), 36.0);
  bytes.push_back(0x05);
  append_pos_quat(bytes, pose_of(3), 36.0);
  FlockCodec c;
  SampleBatch out;
  c.feed(bytes, 1.0, out);
  REQUIRE(out.samples.size() == 3);
  CHECK((out.samples[1].position - pose_of(2).position).norm() < 1e-3);
  CHECK(c.counters().resyncs == 3);
  CHECK(c.counters().bytes_skipped == 3 + 9 + 1);
  REQUIRE(out.events.size() == 3);
  CHECK(out.events[0].kind == SourceEvent::Kind::resync);
  CHECK(out.events[1].message == "Flock of Birds stream: skipped 9 bytes from byte 17");
}

TEST_CASE("flock codec: group mode maps addresses to sensors and rounds to frames") {
  std::vector<uint8_t> bytes;
  for (int round = 0; round < 3; ++round)
    for (int a = 1; a <= 4; ++a) append_pos_quat(bytes, pose_of(4 * round + a), 144.0, a);
  append_pos_quat(bytes, pose_of(0), 144.0, 31);  // no such bird
  FlockCodec c({144.0, true, 10, 100.0});
  SampleBatch out;
  c.feed(bytes, NAN, out);
  REQUIRE(out.samples.size() == 12);
  for (size_t i = 0; i < 12; ++i) {
    CHECK(out.samples[i].sensor_id == 10 + i % 4);
    CHECK(out.samples[i].frame_no == i / 4);
    CHECK((out.samples[i].position - pose_of(int(i) + 1).position).cwiseAbs().maxCoeff() <=
          0.5 * 4 * 144.0 / 32768.0 * 0.0254 + 1e-12);
  }
  CHECK(c.counters().bad_address == 1);
}

TEST_CASE("flock codec: a record whose quaternion is not a rotation is invalid, not a sample") {
  std::vector<uint8_t> bytes;
  Pose p = pose_of(1);
  p.orientation.coeffs() *= 0.5;  // encoded as is: norm 0.5
  append_pos_quat(bytes, p, 36.0);
  FlockCodec c;
  SampleBatch out;
  c.feed(bytes, 2.0, out);
  REQUIRE(out.samples.size() == 1);
  CHECK(out.samples[0].status == SensorStatus::invalid);
  CHECK(c.counters().samples == 0);
  CHECK(c.counters().records == 1);
}
