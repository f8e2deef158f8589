// `bisector emulate`: the emulated devices of the tests, for people without a rig. `serial`
// puts the emulated Polhemus behind a pseudo-terminal (open it with polhemus-serial:LINK);
// `candump` writes the log the CAN hub would have sent (play it with candump:LOG, or onto a
// bus with canplayer). Both stream a recorded session's frames at its rate.
#include <bisector/drivers/emulators/canhub_emulator.h>
#include <bisector/drivers/emulators/pty_device.h>
#include <bisector/replay/session_playback.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>

#include "commands.h"

namespace bisector::apps {
namespace {

drivers::emulators::Playback load(const std::string& session) {
  auto p = replay::playback_from_session_file(session);
  if (!p.ok()) throw BisectorError(p.error());
  return std::move(*p);
}

// Serves the pty until SIGINT/SIGTERM or `seconds` (0: no limit). The signals are blocked
// before the device thread starts, so only this thread takes them, through sigtimedwait.
void serve_serial(const std::string& session, std::string link, double seconds) {
  const auto pb = load(session);
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  sigset_t old;
  pthread_sigmask(SIG_BLOCK, &stop, &old);
  if (link.empty()) link = (std::filesystem::temp_directory_path() / "bisector-polhemus").string();
  {
    drivers::emulators::PtyPolhemus pty(
        std::make_shared<drivers::emulators::EmulatedPolhemus>(polhemus_options(pb)), link,
        /*flow_control=*/true);
    std::printf(
        "emulated Polhemus Liberty: %d stations at %.0f Hz from %s (%llu frames, looping)\n"
        "open it with --source polhemus-serial:%s (Ctrl-C stops)\n",
        __builtin_popcount(pb.station_mask), pb.rate, session.c_str(),
        static_cast<unsigned long long>(pb.frames), link.c_str());
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      double wait = 0.2;
      if (seconds > 0) {
        const double left =
            seconds - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (left <= 0) break;
        wait = std::min(wait, left);
      }
      timespec ts{static_cast<time_t>(wait), static_cast<long>(std::fmod(wait, 1.0) * 1e9)};
      if (sigtimedwait(&stop, nullptr, &ts) > 0) break;
    }
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  std::printf("emulated Polhemus stopped\n");
}

void write_candump(const std::string& session, const std::string& out, double seconds,
                   const std::string& iface, double start) {
  const auto pb = load(session);
  const auto frames =
      seconds > 0 ? static_cast<uint64_t>(std::llround(seconds * pb.rate)) : pb.frames;
  if (start < 0)
    start = std::floor(
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  drivers::canhub::CandumpWriter log(out);
  const uint64_t lines =
      drivers::emulators::write_hub_log(log, hub_options(pb), frames, start, iface);
  log.close();
  std::printf("wrote %llu CAN frames (%llu hub frames of %d sensors at %.0f Hz from %s) to %s\n",
              static_cast<unsigned long long>(lines), static_cast<unsigned long long>(frames),
              pb.sensors, pb.rate, session.c_str(), out.c_str());
}

}  // namespace

void register_emulate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "emulate",
      "Emulated devices streaming a recorded session, for trying the drivers without a rig");
  cmd->require_subcommand(1);
  struct Opts {
    std::string session, link, out, iface = "can0";
    double seconds = 0.0, start = -1.0;
  };
  auto o = std::make_shared<Opts>();
  auto* serial = cmd->add_subcommand(
      "serial",
      "A Polhemus Liberty behind a pseudo-terminal: answers the start-up commands and streams "
      "the session's frames (station N = sensor N-1), looping, until Ctrl-C; with hardware "
      "flow control, so a host that falls behind loses nothing");
  serial->add_option("--session", o->session, "The session to stream")->required();
  serial->add_option("--link", o->link,
                     "Path of the symlink to the pty (default: $TMPDIR/bisector-polhemus)");
  serial->add_option("--seconds", o->seconds, "Stop after this long (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  serial->callback([o] { serve_serial(o->session, o->link, o->seconds); });

  auto* candump = cmd->add_subcommand(
      "candump",
      "Write the candump -l log the CAN sensor hub would send while streaming the session");
  candump->add_option("--session", o->session, "The session to stream")->required();
  candump->add_option("-o,--output", o->out, "The log to write")->required();
  candump
      ->add_option("--seconds", o->seconds,
                   "How much to write (0: one pass of the session; longer loops it)")
      ->check(CLI::NonNegativeNumber);
  candump->add_option("--iface", o->iface, "Interface name in the log (at most 15 characters)")
      ->check(CLI::Validator(
          [](std::string& v) {
            const bool ok =
                !v.empty() && v.size() <= 15 && v.find_first_of(" \t\r\n") == std::string::npos;
            return ok ? std::string() : "not an interface name: " + v;
          },
          "IFACE"))
      ->capture_default_str();
  candump->add_option("--start", o->start,
                      "Wall-clock time of the first frame, Unix seconds (default: now)");
  candump->callback([o] { write_candump(o->session, o->out, o->seconds, o->iface, o->start); });
}

}  // namespace bisector::apps
