// `bisector emulate` through the real binary: a recorded session streamed by the emulated
// Polhemus behind a pty (recorded back with `bisector record --source polhemus-serial:LINK`)
// and by the emulated CAN hub as a candump log (recorded back from candump:LOG); either way
// every frame of the session comes back.
#include <bisector/replay/session.h>

#include "../drivers/playback_test_util.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include "test_tmp.h"

extern char** environ;

using namespace bisector;
using namespace bisector::drivers;

namespace {

std::string tmp_file(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/cli_emulate_" + name;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The binary with `args`, its output in `log`; returns the exit code.
int run_logged(const std::string& args, const std::string& log) {
  const int st =
      std::system((std::string(BISECTOR_BINARY) + " " + args + " > " + log + " 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

SampleBatch session_samples(const std::string& path) {
  auto rs = replay::read_session(path);
  REQUIRE(rs.ok());
  SampleBatch b;
  b.samples = rs->session.samples;
  b.events = rs->session.events;
  return b;
}

}  // namespace

TEST_CASE("emulate candump: the hub's log of a session records back to the session") {
  const std::string session = test::write_playback_session("cli_emulate_can");
  const std::string log = tmp_file("hub.log"), out = tmp_file("can.bsn"), txt = tmp_file("1.txt");
  // Two passes of the session (600 hub frames), so frames past the first pass loop.
  REQUIRE(run_logged("emulate candump --session " + session + " -o " + log +
                         " --seconds 2.5 --iface vcan3 --start 1766300000",
                     txt) == 0);
  INFO(slurp(txt));
  CHECK(slurp(txt).find("wrote 19803 CAN frames (600 hub frames of 16 sensors at 240 Hz") !=
        std::string::npos);
  const std::string first_line = slurp(log).substr(0, 40);
  CHECK(first_line.rfind("(1766300000.000000) vcan3 701#05", 0) == 0);
  REQUIRE(run_logged("record --source 'candump:" + log + "?factor=0' -o " + out, txt) == 0);
  const SampleBatch got = session_samples(out);
  CHECK(got.samples.size() == 600u * 16u);
  test::check_playback(got, 0.5e-4 + 1e-9, 0.015);

  CHECK(run_logged("emulate candump --session /nonexistent.bsn -o " + log, txt) != 0);
  CHECK(slurp(txt).find("/nonexistent.bsn") != std::string::npos);
  CHECK(run_logged("emulate candump --session " + session + " -o " + log +
                       " --iface averyveryverylongname",
                   txt) != 0);
}

TEST_CASE("emulate serial: a pty Polhemus streams the session to polhemus-serial:") {
  const std::string session = test::write_playback_session("cli_emulate_tty");
  const std::string link = tmp_file("tty"), out = tmp_file("tty.bsn"),
                    emu_log = tmp_file("emu.txt"), txt = tmp_file("2.txt");
  std::filesystem::remove(link);
  const std::string bin = BISECTOR_BINARY;
  std::vector<std::string> args = {bin,      "emulate", "serial",    "--session", session,
                                   "--link", link,      "--seconds", "20"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, emu_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  REQUIRE(posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), environ) == 0);
  posix_spawn_file_actions_destroy(&fa);
  for (int i = 0; i < 100 && !std::filesystem::exists(link); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(std::filesystem::exists(link));

  const int code =
      run_logged("record --source polhemus-serial:" + link + " -o " + out + " --seconds 1.5", txt);
  kill(pid, SIGTERM);
  int st = 0;
  REQUIRE(waitpid(pid, &st, 0) == pid);
  INFO("record: " << slurp(txt) << "\nemulate: " << slurp(emu_log));
  REQUIRE(code == 0);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 0);
  CHECK(slurp(emu_log).find("open it with --source polhemus-serial:" + link) != std::string::npos);
  CHECK(slurp(emu_log).find("emulated Polhemus stopped") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(link));  // the emulator removes its link
  const SampleBatch got = session_samples(out);
  test::check_playback(got, 2e-7, 1e-6);
}
