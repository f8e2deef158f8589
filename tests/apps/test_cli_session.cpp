// The session subcommands end to end through the real binary: info, export csv, annotate,
// record (to the end, for --seconds, interrupted by SIGINT, killed by SIGKILL).
#include <bisector/replay/session.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "cli_run.h"

using namespace bisector;
using namespace bisector::replay;

using test::Run;
using test::run;
using test::slurp;

namespace {

std::string tmp(const std::string& name) { return test::tmp_path("cli_session_", name); }

// 2 s of 16 sensors at 240 Hz from host time 10 s, frames numbered from 1000.
std::string make_session_file(const std::string& name) {
  const std::string path = tmp(name + ".bsn");
  SessionWriter w(path, SessionMetadata{"subject A", "box", "cli test", 240.0, {{"k", "v"}}},
                  default_rig());
  for (int f = 0; f < 480; ++f)
    for (uint16_t id = 0; id < 16; ++id) {
      SensorSample s;
      s.sensor_id = id;
      s.frame_no = uint64_t(1000 + f);
      s.host_time = 10.0 + f / 240.0;
      s.device_time = f / 240.0;
      s.position = {0.1 * id, 0.001 * f, 1.0 / 3.0};
      s.status = (id == 15 && f % 10 == 0) ? SensorStatus::missing : SensorStatus::ok;
      w.write(s);
    }
  w.close();
  return path;
}

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    std::string bin = BISECTOR_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

}  // namespace

TEST_CASE("bisector info describes a session as text and JSON") {
  const std::string path = make_session_file("info");
  const Run r = run("info " + path);
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("subject A"));
  CHECK_THAT(r.out, Catch::Contains("7680 in 480 frames"));
  CHECK_THAT(r.out, Catch::Contains("240.000 Hz nominal"));
  CHECK_THAT(r.out, Catch::Contains("damage     none"));
  CHECK_THAT(r.out, Catch::Contains("head"));
  const Run j = run("info --json " + path);
  INFO(j.out);
  REQUIRE(j.code == 0);
  CHECK(j.out.front() == '{');
  CHECK_THAT(j.out, Catch::Contains("\"frames\" : 480") || Catch::Contains("\"frames\": 480"));
  CHECK_THAT(j.out, Catch::Contains("\"missing\" : 48") || Catch::Contains("\"missing\": 48"));
  const Run bad = run("info " + path + ".nope");
  CHECK(bad.code == 1);
  CHECK_THAT(bad.out, Catch::Contains("bisector: error:") && Catch::Contains("cannot open"));
}

TEST_CASE("bisector info reports damage") {
  const std::string path = make_session_file("info_damaged");
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 100);
  const Run r = run("info " + path);
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("damage     at byte") && Catch::Contains("truncated"));
}

TEST_CASE("bisector export csv writes one exact row per sample") {
  const std::string path = make_session_file("export");
  const std::string csv = tmp("export.csv");
  const Run r = run("export csv " + path + " -o " + csv);
  INFO(r.out);
  REQUIRE(r.code == 0);
  std::istringstream in(slurp(csv));
  std::string line;
  REQUIRE(std::getline(in, line));
  CHECK(line == "sensor_id,status,quality,frame_no,device_time,host_time,x,y,z,qw,qx,qy,qz");
  size_t rows = 0;
  std::string first;
  while (std::getline(in, line)) {
    if (rows == 0) first = line;
    ++rows;
  }
  CHECK(rows == 480 * 16);
  // Row 1: sensor 0 of frame 1000; z = 1/3 must read back to the same double.
  CHECK(first.rfind("0,ok,1,1000,0,10,0,0,", 0) == 0);
  const double z = std::strtod(first.substr(first.find(",0,0,") + 5).c_str(), nullptr);
  CHECK(z == 1.0 / 3.0);
  const Run to_stdout = run("export csv " + path);
  CHECK(std::count(to_stdout.out.begin(), to_stdout.out.end(), '\n') == 480 * 16 + 1);
}

TEST_CASE("bisector annotate adds, lists and removes segments") {
  const std::string path = make_session_file("annotate");
  const auto size0 = std::filesystem::file_size(path);
  Run r = run("annotate " + path + " --segment 0.5 1.25 pick_up --object box");
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("#1"));
  r = run("annotate " + path + " --segment f:1120 f:1240 put_down");
  REQUIRE(r.code == 0);
  r = run("annotate " + path + " --list");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out,
             Catch::Contains("pick_up") && Catch::Contains("box") && Catch::Contains("put_down"));
  CHECK_THAT(r.out, Catch::Contains("0.500") && Catch::Contains("1.250"));

  auto rs = read_session(path);
  REQUIRE(rs.ok());
  REQUIRE(rs->session.annotations.size() == 2);
  CHECK(rs->session.annotations[0].start == 10.5);  // seconds into the recording -> host time
  CHECK(rs->session.annotations[1].start == 10.0 + 120 / 240.0);  // frame 1120's host time
  CHECK(rs->session.annotations[1].end == 10.0 + 240 / 240.0);
  CHECK(std::filesystem::file_size(path) > size0);

  r = run("annotate " + path + " --remove 1");
  REQUIRE(r.code == 0);
  r = run("annotate " + path + " --list");
  CHECK_THAT(r.out, !Catch::Contains("pick_up") && Catch::Contains("put_down"));
  r = run("annotate " + path + " --remove 1");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("no annotation 1"));
  r = run("annotate " + path + " --segment f:5 1.0 hold");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("no frame 5"));
  r = run("annotate " + path + " --segment 2 1 hold");
  CHECK(r.code == 1);
  r = run("annotate " + path + " --segment abc 1 hold");
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("bad segment time 'abc'"));
  r = run("annotate " + path);
  CHECK(r.code == 1);
}

TEST_CASE("bisector record copies a replay, whole or for --seconds") {
  const std::string in = make_session_file("record_in");
  append_annotation(in, {0, 10.2, 10.4, "hold", "box"}).value();
  const std::string out = tmp("record_out.bsn");
  Run r = run("record --source 'replay:" + in + "?factor=0' -o " + out);
  INFO(r.out);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("recorded 7680 samples"));
  auto a = read_session(in), b = read_session(out);
  REQUIRE(b.ok());
  CHECK_FALSE(b->damage);
  REQUIRE(b->session.samples.size() == a->session.samples.size());
  for (size_t i = 0; i < a->session.samples.size(); ++i)
    REQUIRE(b->session.samples[i].host_time == a->session.samples[i].host_time);
  CHECK(b->session.metadata.subject == "subject A");
  CHECK(b->session.annotations.size() == 1);

  r = run("record --source 'replay:" + in + "?factor=0' -o " + out + " --seconds 0.5");
  REQUIRE(r.code == 0);
  b = read_session(out);
  REQUIRE(b.ok());
  CHECK(b->session.samples.size() == 120 * 16);  // frames with t - first < 0.5 s

  r = run("record --source 'teleport:x' -o " + out);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("unknown source"));
}

TEST_CASE("bisector record stops cleanly on SIGINT and survives SIGKILL") {
  const std::string in = make_session_file("record_sig_in");
  for (int sig : {SIGINT, SIGKILL}) {
    INFO("signal " << sig);
    const std::string out = tmp("record_sig_out_" + std::to_string(sig) + ".bsn");
    const std::string log = tmp("record_sig_" + std::to_string(sig) + ".log");
    std::filesystem::remove(out);  // a stale file would satisfy the wait below
    const pid_t pid =
        spawn({"record", "--source", "replay:" + in + "?factor=1&loop=1", "-o", out}, log);
    REQUIRE(pid > 0);
    // Wait (on a loaded machine, as long as it takes) until the header and at least one
    // chunk are in the file: the recorder is running, its signal handler installed, and there
    // is data to check. file_size() reports a missing file as (uintmax_t)-1 through `ec`: that
    // is "not yet", not "big enough" (the wait used to end at once, and a slow start under
    // the sanitizers got the SIGINT before the handler existed).
    auto recorded_bytes = [&] {
      std::error_code ec;
      const auto n = std::filesystem::file_size(out, ec);
      return ec ? uintmax_t(0) : n;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (recorded_bytes() < 40000 && std::chrono::steady_clock::now() < deadline &&
           waitpid(pid, nullptr, WNOHANG) == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    INFO(slurp(log));
    REQUIRE(recorded_bytes() >= 40000);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    REQUIRE(kill(pid, sig) == 0);
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    auto rs = read_session(out);
    REQUIRE(rs.ok());
    const auto& s = rs->session.samples;
    REQUIRE(s.size() % 16 == 0);  // whole frames: chunks cut on frame boundaries
    for (size_t i = 1; i < s.size(); ++i) REQUIRE(s[i].host_time >= s[i - 1].host_time);
    if (sig == SIGINT) {
      const std::string said = slurp(log);
      INFO(said);
      REQUIRE(WIFEXITED(status));
      CHECK(WEXITSTATUS(status) == 0);
      CHECK_FALSE(rs->damage);
      CHECK(s.size() > 16 * 24);  // more than a chunk: the wait saw two in the file
      CHECK_THAT(said, Catch::Contains("(interrupted)"));
      // Every sample the recorder took before the stop is in the file.
      const auto at = said.find("recorded ");
      REQUIRE(at != std::string::npos);
      CHECK(std::stoull(said.substr(at + 9)) == s.size());
      CHECK_THAT(
          said, Catch::Contains("(" + std::to_string(std::filesystem::file_size(out)) + " bytes)"));
    } else {
      REQUIRE(WIFSIGNALED(status));
      CHECK(s.size() > 16 * 24);  // the chunks written before the kill survive it
      // All but at most the last chunk: the file's end is no more than one record away.
      if (rs->damage)
        CHECK(std::filesystem::file_size(out) - rs->damage->offset <= 12 + 4 + 88 * 16 * 25);
    }
  }
}
