// `bisector record --candump LOG` through the real binary: recording a session from a CAN
// source also writes a can-utils log, frame for frame what the source read, in the format
// canplayer plays back.
#include <bisector/drivers/canhub/candump.h>
#include <bisector/drivers/canhub/codec.h>
#include <bisector/drivers/emulators/canhub_emulator.h>
#include <bisector/drivers/open.h>
#include <bisector/replay/session.h>

#include "cli_run.h"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::canhub;

namespace {

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/cli_candump_" + name;
}

// Runs the binary with `args`; returns its exit code and what it printed (stdout + stderr),
// read through a pipe: ctest runs these cases in parallel, so no shared output file.
std::pair<int, std::string> bisector_cli(const std::string& args) {
  auto r = test::run(args);
  return {r.code, r.out};
}

std::vector<CandumpRecord> read_log(const std::string& path) {
  auto rd = CandumpReader::open(path);
  REQUIRE(rd.ok());
  std::vector<CandumpRecord> v;
  for (;;) {
    auto r = (*rd)->next();
    REQUIRE(r.ok());
    if (!*r) break;
    v.push_back(**r);
  }
  return v;
}

// 2 s of the emulated hub (16 sensors at 240 Hz, a heartbeat every second) as candump -l
// logs it, with a comment on top; returns the records as read back.
std::vector<CandumpRecord> write_hub_log(const std::string& path) {
  {
    CandumpWriter w(path);
    emulators::write_hub_log(w, {}, 480, 1766300000.0, "can1");
  }
  const auto recs = read_log(path);
  std::ifstream in(path);
  std::stringstream ss;
  ss << "# recorded by the test\n" << in.rdbuf();
  in.close();
  std::ofstream(path) << ss.str();
  REQUIRE(recs.size() == 480u * 33u + 2u);
  return recs;
}

}  // namespace

TEST_CASE("record --candump from a candump: source copies the log frame by frame") {
  const std::string in = tmp_path("in.log"), out = tmp_path("out.log"), session = tmp_path("s.bsn");
  std::filesystem::remove(out);
  const auto input = write_hub_log(in);
  const auto [code, text] = bisector_cli("record --source 'candump:" + in + "?factor=0' -o " +
                                         session + " --candump " + out);
  INFO(text);
  REQUIRE(code == 0);
  CHECK(text.find("recorded 7680 samples") != std::string::npos);
  CHECK(text.find("wrote the CAN frames read to " + out) != std::string::npos);

  // Every frame of the input, in order, with its time stamp and interface.
  const auto copy = read_log(out);
  REQUIRE(copy.size() == input.size());
  for (size_t i = 0; i < input.size(); ++i) {
    INFO("frame " << i);
    REQUIRE(copy[i] == input[i]);
  }
  // canplayer's rules: 6 fractional digits, 10-digit seconds; log2long (can-utils, the parser
  // canplayer uses) reads every line where installed.
  std::ifstream lines(out);
  std::string line;
  size_t n = 0;
  while (std::getline(lines, line)) {
    ++n;
    REQUIRE(line.substr(0, 12).find('.') == 11);
    REQUIRE(line.substr(18, 7) == ") can1 ");
  }
  CHECK(n == input.size());
  if (std::system("command -v log2long > /dev/null 2>&1") == 0) {
    CHECK(std::system(("log2long < " + out + " > " + out + ".long").c_str()) == 0);
    std::ifstream l(out + ".long");
    size_t m = 0;
    while (std::getline(l, line)) ++m;
    CHECK(m == input.size());
  }

  // The session holds what the hub codec decodes from the same frames.
  auto rs = replay::read_session(session);
  REQUIRE(rs.ok());
  HubCodec codec;
  SampleBatch direct;
  for (const auto& r : input) codec.feed(r.frame, r.time() - input.front().time(), direct);
  codec.flush(direct);
  REQUIRE(rs->session.samples.size() == direct.samples.size());
  for (size_t i = 0; i < direct.samples.size(); ++i) {
    const auto& a = rs->session.samples[i];
    const auto& b = direct.samples[i];
    REQUIRE(a.sensor_id == b.sensor_id);
    REQUIRE(a.frame_no == b.frame_no);
    REQUIRE(a.position == b.position);
  }
}

TEST_CASE("record --candump stops at --seconds with the log covering the session") {
  const std::string in = tmp_path("in2.log"), out = tmp_path("out2.log"),
                    session = tmp_path("s2.bsn");
  const auto input = write_hub_log(in);
  const auto [code, text] = bisector_cli("record --source 'candump:" + in + "?factor=0' -o " +
                                         session + " --seconds 0.5 --candump " + out);
  INFO(text);
  REQUIRE(code == 0);
  const auto copy = read_log(out);
  // A prefix of the input: at least the 0.5 s recorded (121 hub frames of 33 frames each, one
  // heartbeat), at most what the source had read ahead.
  REQUIRE(copy.size() >= 120u * 33u);
  REQUIRE(copy.size() <= input.size());
  for (size_t i = 0; i < copy.size(); ++i) REQUIRE(copy[i] == input[i]);
}

TEST_CASE("record --candump refuses non-CAN sources and bad paths, naming them") {
  const std::string session = tmp_path("s3.bsn"), in = tmp_path("in3.log");
  write_hub_log(in);
  auto [code, text] = bisector_cli("record --source replay:" + tmp_path("nothing.bsn") + " -o " +
                                   session + " --candump " + tmp_path("x.log"));
  CHECK(code != 0);
  CHECK(text.find("only be written from a CAN source") != std::string::npos);
  CHECK(text.find("replay:") != std::string::npos);

  std::tie(code, text) = bisector_cli("record --source 'candump:" + in +
                                      "?candump=a.log' -o " + session + " --candump b.log");
  CHECK(code != 0);
  CHECK(text.find("already names a candump log") != std::string::npos);

  std::tie(code, text) = bisector_cli("record --source 'candump:" + in + "' -o " +
                                      session + " --candump /nonexistent/dir/out.log");
  CHECK(code != 0);
  CHECK(text.find("/nonexistent/dir/out.log") != std::string::npos);

  // The spec composition itself.
  CHECK(*with_candump_log("can:can0", "hub.log") == "can:can0?candump=hub.log");
  CHECK(*with_candump_log("candump:in.log?factor=0", "o.log") ==
        "candump:in.log?factor=0&candump=o.log");
  CHECK_FALSE(with_candump_log("polhemus-usb", "o.log").ok());
  CHECK_FALSE(with_candump_log("can:can0", "a&b.log").ok());
}
