// The Polhemus codec on recorded-style byte streams: framing, units, status, resync after
// garbage, records split across reads, dropped frames, device clock to host time.
#include <bisector/drivers/polhemus/codec.h>
#include <bisector/drivers/polhemus/commands.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::polhemus;

namespace {

DataRecord record(uint32_t frame, int station) {
  DataRecord r;
  r.timestamp_ms = frame * 1000 / 240;
  r.frame_count = frame;
  r.position = {10.0f * station, -5.0f + frame * 0.01f, 120.0f};
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * station, Eigen::Vector3d::UnitZ()));
  r.quaternion = {float(q.w()), float(q.x()), float(q.y()), float(q.z())};
  return r;
}

std::vector<uint8_t> frames(uint32_t first, uint32_t n, int stations, Family f = Family::liberty) {
  std::vector<uint8_t> out;
  for (uint32_t k = first; k < first + n; ++k)
    for (int s = 1; s <= stations; ++s) append_data_record(out, f, uint8_t(s), record(k, s));
  return out;
}

}  // namespace

TEST_CASE("polhemus codec decodes records into metres and w,x,y,z quaternions") {
  Codec c;
  SampleBatch out;
  const auto bytes = frames(10, 3, 4);
  c.feed(bytes, NAN, out);
  REQUIRE(out.samples.size() == 12);
  CHECK(out.events.empty());
  const SensorSample& s = out.samples[5];  // frame 11, station 2
  CHECK(s.sensor_id == 1);
  CHECK(s.frame_no == 11);
  CHECK(s.position.x() == Approx(0.20));
  CHECK(s.position.z() == Approx(1.20));
  CHECK(s.device_time == Approx((11 * 1000 / 240) * 1e-3));
  CHECK(s.host_time == s.device_time);  // offline: no host clock
  CHECK(std::abs(s.orientation.angularDistance(
            Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())))) < 1e-6);
  CHECK(s.status == SensorStatus::ok);
  CHECK(c.counters().resyncs == 0);
}

TEST_CASE("polhemus codec handles records split at every byte boundary") {
  const auto bytes = frames(0, 5, 3, Family::patriot);
  for (size_t split = 1; split < 60; ++split) {
    Codec c;
    SampleBatch out;
    for (size_t i = 0; i < bytes.size(); i += split) {
      const size_t n = std::min(split, bytes.size() - i);
      c.feed({bytes.data() + i, n}, NAN, out);
    }
    REQUIRE(out.samples.size() == 15);
    CHECK(c.counters().resyncs == 0);
    CHECK(c.family() == Family::patriot);
  }
}

TEST_CASE("polhemus codec resyncs after garbage and counts the skipped bytes") {
  std::vector<uint8_t> bytes = frames(0, 2, 2);
  const std::vector<uint8_t> garbage = {'L', 'Y', 0x40, 'x', 0, 1, 'L', 0xff, 0x00, 'P', 'A', 'Z'};
  bytes.insert(bytes.end(), garbage.begin(), garbage.end());
  const auto tail = frames(2, 2, 2);
  bytes.insert(bytes.end(), tail.begin(), tail.end());
  Codec c;
  SampleBatch out;
  c.feed(bytes, NAN, out);
  CHECK(out.samples.size() == 8);
  REQUIRE(out.events.size() == 1);
  CHECK(out.events[0].kind == SourceEvent::Kind::resync);
  CHECK(out.events[0].count == garbage.size());
  CHECK(out.events[0].message.find("byte 192") != std::string::npos);
  CHECK(c.counters().resyncs == 1);
  CHECK(c.counters().bytes_skipped == garbage.size());
}

TEST_CASE("polhemus codec survives random garbage between records") {
  std::mt19937 rng(7);
  std::vector<uint8_t> bytes;
  size_t records = 0;
  for (uint32_t k = 0; k < 200; ++k) {
    const auto f = frames(k, 1, 2);
    bytes.insert(bytes.end(), f.begin(), f.end());
    records += 2;
    if (k % 7 == 3)
      for (int g = 0; g < 30; ++g) bytes.push_back(uint8_t(rng()));
  }
  Codec c;
  SampleBatch out;
  c.feed(bytes, NAN, out);
  // Random bytes may swallow a following record by chance; nearly all must survive.
  CHECK(out.samples.size() >= records - 4);
  CHECK(c.counters().resyncs >= 20);
  for (const auto& s : out.samples) CHECK(s.sensor_id < 2);
}

TEST_CASE("polhemus codec reports frame counter gaps as dropped frames") {
  std::vector<uint8_t> bytes = frames(100, 2, 2);
  const auto tail = frames(105, 1, 2);
  bytes.insert(bytes.end(), tail.begin(), tail.end());
  Codec c;
  SampleBatch out;
  c.feed(bytes, NAN, out);
  REQUIRE(out.events.size() == 1);
  CHECK(out.events[0].kind == SourceEvent::Kind::dropped_frames);
  CHECK(out.events[0].count == 3);
  CHECK(c.counters().dropped_frames == 3);
}

TEST_CASE("polhemus codec maps distortion and out-of-range to sample status") {
  std::vector<uint8_t> bytes;
  DataRecord r = record(1, 1);
  r.distortion = 51;
  append_data_record(bytes, Family::liberty, 1, r);
  r.distortion = kDistortionOutOfRange;
  append_data_record(bytes, Family::liberty, 2, r);
  Codec c;
  SampleBatch out;
  c.feed(bytes, NAN, out);
  REQUIRE(out.samples.size() == 2);
  CHECK(out.samples[0].status == SensorStatus::distorted);
  CHECK(out.samples[0].quality == Approx(0.8));
  CHECK(out.samples[1].status == SensorStatus::out_of_range);
}

TEST_CASE("polhemus codec passes replies through and parses the station masks") {
  std::vector<uint8_t> bytes;
  append_station_reply(bytes, Family::liberty, 0xffff, 0x00ff);
  Codec c;
  SampleBatch out;
  std::vector<Reply> replies;
  c.feed(bytes, NAN, out, &replies);
  REQUIRE(replies.size() == 1);
  const auto m = parse_station_reply(replies[0]);
  REQUIRE(m);
  CHECK(m->detected == 0xffff);
  CHECK(stations_in(m->active) == std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8});
  CHECK(encode_command("^U0") == std::string("\x15"
                                             "0\r"));
  CHECK(command_text(encode_command("^Y")) == "^Y");
}

TEST_CASE("polhemus codec filters jittery host arrival times against the device clock") {
  Codec c;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(0.0, 0.004);
  const double drift = 50e-6;  // host clock runs 50 ppm fast
  SampleBatch out;
  for (uint32_t k = 0; k < 240 * 6; ++k) {
    const auto f = frames(k, 1, 1);
    const double t_dev = (k * 1000 / 240) * 1e-3;
    c.feed(f, 1000.0 + t_dev * (1 + drift) + 0.002 + jitter(rng), out);
  }
  REQUIRE(out.samples.size() == 240 * 6);
  double worst = 0;
  for (size_t i = 240 * 2; i < out.samples.size(); ++i) {
    const auto& s = out.samples[i];
    const double truth = 1000.0 + s.device_time * (1 + drift) + 0.002;
    worst = std::max(worst, std::abs(s.host_time - truth));
  }
  CHECK(worst < 0.0015);  // raw arrival jitter is 4 ms
  CHECK(c.clock().drift() == Approx(drift).margin(2e-5));
  for (size_t i = 1; i < out.samples.size(); ++i)
    CHECK(out.samples[i].host_time >= out.samples[i - 1].host_time);
}
