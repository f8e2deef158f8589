// The CAN hub codec: pairing of the two halves by SYNC counter byte, missing samples,
// status, dropped frames, heartbeats and error frames; candump log parsing and formatting.
#include <bisector/drivers/canhub/candump.h>
#include <bisector/drivers/canhub/codec.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::canhub;

namespace {

std::vector<CanFrame> hub_frame(uint16_t counter, int sensors, bool skip_rot_of_1 = false) {
  std::vector<CanFrame> out;
  out.push_back(encode_sync({counter * 4167u, counter, uint8_t(sensors), 120}));
  for (int s = 0; s < sensors; ++s) {
    const Eigen::Vector3d p(0.1 * s, -0.5, 1.0 + 0.001 * counter);
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.3 * s + 2.0, Eigen::Vector3d(1, 2, 3).normalized()));
    out.push_back(encode_position(s, p, uint8_t(counter), s == 3 ? kHubDistorted : kHubOk));
    if (!(skip_rot_of_1 && s == 1)) out.push_back(encode_orientation(s, q, uint8_t(counter)));
  }
  return out;
}

}  // namespace

TEST_CASE("hub codec pairs halves of the current SYNC and decodes units") {
  HubCodec c;
  SampleBatch out;
  for (uint16_t k = 0; k < 3; ++k)
    for (const auto& f : hub_frame(k, 4)) c.feed(f, NAN, out);
  c.flush(out);
  REQUIRE(out.samples.size() == 12);
  CHECK(out.events.empty());
  const SensorSample& s = out.samples[4 + 2];  // frame 1, sensor 2
  CHECK(s.sensor_id == 2);
  CHECK(s.frame_no == 1);
  CHECK(s.position.x() == Approx(0.2).margin(1e-4));
  CHECK(s.position.z() == Approx(1.001).margin(1e-4));
  CHECK(s.device_time == Approx(4167e-6));
  const Eigen::Quaterniond q(Eigen::AngleAxisd(2.6, Eigen::Vector3d(1, 2, 3).normalized()));
  CHECK(s.orientation.angularDistance(q) < 1e-3);  // qw < 0 here: the flag restores its sign
  CHECK(out.samples[3].status == SensorStatus::distorted);
  CHECK(c.rate() == 240.0);
  CHECK(c.counters().missing == 0);
}

TEST_CASE("hub codec reports a missing half as a missing sample, never pairs across frames") {
  HubCodec c;
  SampleBatch out;
  auto f0 = hub_frame(7, 3, true);  // sensor 1 has no orientation in frame 7
  auto f1 = hub_frame(8, 3);
  // A stale orientation of sensor 1 carrying frame 7's counter arrives during frame 8.
  f1.insert(f1.begin() + 2, encode_orientation(1, Eigen::Quaterniond::Identity(), 7));
  for (const auto& f : f0) c.feed(f, NAN, out);
  for (const auto& f : f1) c.feed(f, NAN, out);
  c.flush(out);
  REQUIRE(out.samples.size() == 6);
  int missing = 0;
  for (const auto& s : out.samples)
    if (s.status == SensorStatus::missing) {
      ++missing;
      CHECK(s.sensor_id == 1);
      CHECK(s.frame_no == 7);
    }
  CHECK(missing == 1);
  CHECK(c.counters().mismatched == 1);
}

TEST_CASE("hub codec records frame counter gaps, heartbeats and error frames") {
  HubCodec c;
  SampleBatch out;
  c.feed(encode_heartbeat(1, kStateOperational), NAN, out);
  for (const auto& f : hub_frame(65534, 1)) c.feed(f, NAN, out);
  for (const auto& f : hub_frame(2, 1)) c.feed(f, NAN, out);  // wraps, 65535,0,1 lost
  CanFrame e;
  e.error = true;
  e.id = 0x004;
  e.dlc = 8;
  c.feed(e, NAN, out);
  c.feed(encode_heartbeat(1, kStateBoot), NAN, out);
  c.flush(out);
  REQUIRE(out.samples.size() == 2);
  CHECK(out.samples[1].frame_no == out.samples[0].frame_no + 4);
  std::vector<SourceEvent::Kind> kinds;
  for (const auto& ev : out.events) kinds.push_back(ev.kind);
  CHECK(kinds == std::vector<SourceEvent::Kind>{SourceEvent::Kind::info,
                                                SourceEvent::Kind::dropped_frames,
                                                SourceEvent::Kind::info, SourceEvent::Kind::reset});
  CHECK(out.events[1].count == 3);
  CHECK(c.counters().error_frames == 1);
}

TEST_CASE("hub codec rejects malformed frames without pairing them") {
  HubCodec c;
  SampleBatch out;
  auto fr = hub_frame(1, 2);
  fr[1].dlc = 5;  // sensor 0 position truncated
  CanFrame bad = encode_orientation(1, Eigen::Quaterniond::Identity(), 1);
  bad.data[0] = 0x00;
  bad.data[1] = 0x70;  // qx = 0.875
  bad.data[2] = 0x00;
  bad.data[3] = 0x70;  // qy = 0.875: qx^2 + qy^2 > 1
  fr[4] = bad;
  for (const auto& f : fr) c.feed(f, NAN, out);
  c.flush(out);
  REQUIRE(out.samples.size() == 2);
  // Complete samples come out at once, missing ones when the frame ends.
  CHECK(out.samples[0].sensor_id == 1);
  CHECK(out.samples[0].status == SensorStatus::invalid);
  CHECK(out.samples[1].sensor_id == 0);
  CHECK(out.samples[1].status == SensorStatus::missing);
  CHECK(c.counters().malformed == 1);
}

TEST_CASE("candump lines parse and format like can-utils") {
  auto r = parse_candump_line("(1436509052.249713) can0 181#0102030405060708", "x", 1);
  REQUIRE(r.ok());
  CHECK(r->seconds == 1436509052);
  CHECK(r->nanos == 249713000);
  CHECK(r->iface == "can0");
  CHECK(r->frame.id == 0x181);
  CHECK(r->frame.dlc == 8);
  CHECK(r->frame.data[7] == 8);
  CHECK(format_candump_line(*r) == "(1436509052.249713) can0 181#0102030405060708");

  auto n9 = parse_candump_line("(0000000001.123456789) vcan1 12345678#beef R", "x", 2);
  REQUIRE(n9.ok());
  CHECK(n9->nanos == 123456789);
  CHECK(n9->frame.extended);
  CHECK(n9->frame.id == 0x12345678);
  CHECK(n9->frame.dlc == 2);

  auto err = parse_candump_line("(1.2345) can0 080#00", "log.txt", 3);
  REQUIRE(!err.ok());
  CHECK(err.error().to_string() ==
        "log.txt: line 3: timestamp has 4 fractional digits; canplayer accepts exactly 6 or 9");
  auto ef = parse_candump_line("(1.000000) can0 20000004#0004000000000000", "x", 4);
  REQUIRE(ef.ok());
  CHECK(ef->frame.error);
  CHECK(ef->frame.id == 4);
  CHECK(format_candump_line(*ef) == "(0000000001.000000) can0 20000004#0004000000000000");
  // Found by fuzz_candump: a NUL inside the interface name did not survive formatting.
  static constexpr char kNulName[] = "(1.000000) ca\x01\0\0n0 080#00";
  CHECK_FALSE(parse_candump_line(std::string(kNulName, sizeof kNulName - 1), "x", 1).ok());
  auto rtr = parse_candump_line("(1.000000) can0 700#R", "x", 5);
  REQUIRE(rtr.ok());
  CHECK(rtr->frame.rtr);
  for (const char* bad :
       {"", "(1.000000)", "(1.000000) can0", "(1.000000) can0 1234#00", "(1.000000) can0 800#00",
        "(1.000000) can0 080#0", "(1.000000) can0 080##100",
        "(1.000000) can0 080#000000000000000000", "1.000000 can0 080#00", "(1.000000) can0 080#zz",
        "(1.000000) can0 080#00 junk", "(1.000000) averyveryverylongname 080#00"})
    CHECK_FALSE(parse_candump_line(bad, "x", 1).ok());
}

TEST_CASE("candump reader cuts lines across its read buffer and names the line of an error") {
  const std::string dir = BISECTOR_TEST_TMP;
  std::filesystem::create_directories(dir);
  // ~140 kB: several refills of the 64 KiB buffer, so lines straddle its edges.
  std::vector<CandumpRecord> written;
  std::string text = "# a comment\n\n";
  for (int k = 0; k < 3000; ++k) {
    CandumpRecord r;
    r.seconds = 1700000000 + k / 1000;
    r.nanos = uint32_t(k % 1000) * 1000000u;
    r.iface = k % 2 ? "can0" : "vcan12";
    r.frame.id = 0x180 + uint32_t(k % 16);
    r.frame.dlc = uint8_t(k % 9);
    for (int i = 0; i < r.frame.dlc; ++i) r.frame.data[size_t(i)] = uint8_t(k * 31 + i);
    written.push_back(r);
    text += format_candump_line(r) + (k % 3 == 0 ? "\r\n" : "\n");
  }
  text.pop_back();  // the last line ends without a newline
  if (text.back() == '\r') text.pop_back();
  const std::string good = dir + "/reader_good.log";
  std::ofstream(good, std::ios::binary) << text;
  auto rd = CandumpReader::open(good);
  REQUIRE(rd.ok());
  size_t n = 0;
  for (;;) {
    auto rec = (*rd)->next();
    REQUIRE(rec.ok());
    if (!*rec) break;
    REQUIRE(n < written.size());
    CHECK(**rec == written[n]);
    ++n;
  }
  CHECK(n == written.size());
  CHECK((*rd)->line() == written.size() + 2);
  CHECK_FALSE((*rd)->next().value().has_value());  // stays at the end

  // A bad line deep in the file: the error names the file and its line.
  std::string bad_text = text;
  const size_t at = bad_text.find('\n', bad_text.size() / 2) + 1;  // start of some line
  const size_t line_no =
      size_t(std::count(bad_text.begin(), bad_text.begin() + long(at), '\n')) + 1;
  bad_text.insert(at, "(1.000000) can0 080#0g\n");
  const std::string bad = dir + "/reader_bad.log";
  std::ofstream(bad, std::ios::binary) << bad_text;
  auto rb = CandumpReader::open(bad);
  REQUIRE(rb.ok());
  for (size_t i = 0;; ++i) {
    auto rec = (*rb)->next();
    if (!rec.ok()) {
      CHECK(rec.error().to_string() ==
            bad + ": line " + std::to_string(line_no) + ": bad hex digit in data");
      CHECK(i == line_no - 3);  // two lines of comment and blank before the records
      break;
    }
    REQUIRE(rec->has_value());
  }

  // A line longer than 4096 bytes is an error, not a hang or a huge allocation.
  const std::string longer = dir + "/reader_long.log";
  std::ofstream(longer, std::ios::binary)
      << format_candump_line(written[0]) << "\n(1.000000) can0 080#" << std::string(5000, '0')
      << "\n";
  auto rl = CandumpReader::open(longer);
  REQUIRE(rl.ok());
  REQUIRE((*rl)->next().ok());
  auto too_long = (*rl)->next();
  REQUIRE_FALSE(too_long.ok());
  CHECK(too_long.error().to_string() == longer + ": line 2: line longer than 4096 bytes");
}
