// The CAN hub driver through the real SocketCAN read path (Asio stream descriptor) fed by
// the emulated hub over socketpair(AF_UNIX, SOCK_SEQPACKET); the candump log round trip
// (our writer, canplayer's format rules, our reader); a real CAN socket where the kernel
// has one.
#include <bisector/drivers/canhub/can_source.h>
#include <bisector/drivers/canhub/candump.h>
#include <bisector/drivers/emulators/canhub_emulator.h>
#include <bisector/drivers/offline_sources.h>
#include <bisector/drivers/open.h>

#include "playback_test_util.h"
#include "polhemus_test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>

#include <thread>

#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::test;
using Kind = SourceEvent::Kind;

namespace {

// A hub that can be unplugged: the factory hands the emulator a fresh socketpair end.
struct HubRig {
  emulators::CanHubEmulator hub;
  std::atomic<bool> present{true};
  std::unique_ptr<canhub::CanHubSource> src;

  explicit HubRig(canhub::CanHubOptions o = {}, emulators::CanHubEmulatorOptions e = {})
      : hub(std::move(e)) {
    o.watchdog = std::chrono::milliseconds(300);
    o.backoff_initial = std::chrono::milliseconds(20);
    o.backoff_max = std::chrono::milliseconds(100);
    auto factory = [this]() -> Result<std::unique_ptr<CanTransport>> {
      if (!present) return Error{"hub not connected", "test", {}, {}};
      int sv[2];
      if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) != 0)
        return Error{"socketpair failed", "test", {}, {}};
      // Room for ~1 s of frames, as a CAN socket's queue with a raised rcvbuf would have: the
      // default holds ~25 ms, and a test reader starved for longer (sanitizers, a busy
      // machine) would lose frames that the tests count. SO_SNDBUFFORCE needs root.
      const int bytes = 8 << 20;
      if (::setsockopt(sv[1], SOL_SOCKET, SO_SNDBUFFORCE, &bytes, sizeof bytes) != 0)
        ::setsockopt(sv[1], SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
      hub.attach(sv[1]);
      return adopt_can_descriptor(sv[0], "socketpair");
    };
    auto first = factory();
    src = std::make_unique<canhub::CanHubSource>(factory, std::move(*first), o);
  }
};

}  // namespace

TEST_CASE("can: 16 sensors at 240 Hz through the socket read path") {
  HubRig r;
  SampleBatch all;
  REQUIRE(
      collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 16 * 120; }));
  REQUIRE(!all.events.empty());
  // The first event that is not a note: the hub's node-state heartbeat ("hub node 1:
  // operational", an info) may arrive in a read before the first sync, which is what makes
  // the source announce the connection.
  const auto first = std::find_if(all.events.begin(), all.events.end(),
                                  [](const SourceEvent& e) { return e.kind != Kind::info; });
  REQUIRE(first != all.events.end());
  CHECK(first->kind == Kind::connected);
  const auto motion = emulators::default_motion();
  for (const auto& s : all.samples) {
    REQUIRE(s.sensor_id < 16);
    REQUIRE(s.status == SensorStatus::ok);
    const auto truth = motion(s.sensor_id + 1, s.frame_no);
    CHECK((s.position - truth->position).norm() < 2e-4);  // 0.1 mm units
    // Protocol v1 rebuilds qw from x, y, z in 1/32767 units: near |qw| = 0 that costs up to
    // sqrt(3 / 32767^2 * 2) ~ 0.0075 in qw, about 0.015 rad; elsewhere ~1e-4 rad.
    CHECK(s.orientation.angularDistance(truth->orientation) < 0.015);
  }
  CHECK(r.src->nominal_rate() == 240.0);
}

TEST_CASE("can: the emulated hub streams a recorded session, every frame of it") {
  HubRig r({}, emulators::hub_options(load_playback("playback-can")));
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 15.0, has_full_pass));
  // 0.1 mm position units (half a unit of rounding); the orientation bound of the test above.
  check_playback(all, 0.5e-4 + 1e-9, 0.015);
}

TEST_CASE("can: a lost half is a missing sample; counter jumps are dropped frames") {
  HubRig r;
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  r.hub.drop_orientation(5);
  r.hub.skip_frames(10);
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) {
    bool missing = false;
    for (const auto& s : b.samples) missing = missing || s.status == SensorStatus::missing;
    return missing && count_events(b, Kind::dropped_frames) >= 1;
  }));
  for (const auto& s : all.samples)
    if (s.status == SensorStatus::missing) CHECK(s.sensor_id == 5);
  for (const auto& e : all.events)
    if (e.kind == Kind::dropped_frames) CHECK(e.count == 10);
}

TEST_CASE("can: hub unplugged and back, gap recorded; silent hub trips the watchdog") {
  HubRig r;
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  r.present = false;
  r.hub.detach();
  REQUIRE(collect(*r.src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::disconnected) >= 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  r.present = true;
  REQUIRE(collect(*r.src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::reconnected) >= 1; }));
  r.hub.stall(0.6);
  REQUIRE(collect(*r.src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::reconnected) >= 2; }));
  double t_disc = 0, t_rec = 0;
  std::vector<std::string> why;
  for (const auto& e : all.events) {
    if (e.kind == Kind::disconnected) {
      why.push_back(e.message);
      if (t_disc == 0) t_disc = e.time;
    }
    if (e.kind == Kind::reconnected && t_rec == 0) t_rec = e.time;
  }
  REQUIRE(why.size() == 2);
  CHECK(why[0].find("device lost") != std::string::npos);
  CHECK(why[1].find("watchdog") != std::string::npos);
  CHECK(t_rec - t_disc >= 0.3);
  CHECK(r.src->stats().reconnects == 2);
}

TEST_CASE("can: candump log round trip: live source writes it, the offline source reads it") {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  const std::string log = std::string(BISECTOR_TEST_TMP) + "/hub.log";
  SampleBatch live;
  {
    canhub::CanHubOptions o;
    o.candump_path = log;
    o.iface = "can0";
    HubRig r(o);
    REQUIRE(collect(*r.src, live, 5.0,
                    [](const SampleBatch& b) { return b.samples.size() >= 16 * 60; }));
    r.src->stop();
    SampleBatch rest;
    while (r.src->read(rest, std::chrono::milliseconds(10)) != ReadStatus::end) {
    }
    live.samples.insert(live.samples.end(), rest.samples.begin(), rest.samples.end());
  }
  // Every line obeys canplayer's rules: "(SECONDS.UUUUUU) IFACE ID#DATA".
  std::ifstream in(log);
  std::string line;
  size_t lines = 0;
  while (std::getline(in, line)) {
    ++lines;
    REQUIRE(line.size() > 20);
    REQUIRE(line[0] == '(');
    const auto dot = line.find('.'), close = line.find(')');
    REQUIRE(close - dot - 1 == 6);
    REQUIRE(line.substr(close, 7) == ") can0 ");
  }
  REQUIRE(lines > 16 * 2 * 60);
  auto src = open_candump(log, {0.0, {}});
  REQUIRE(src.ok());
  SampleBatch replayed;
  while ((*src)->read(replayed, std::chrono::milliseconds(10)) != ReadStatus::end) {
  }
  // The log holds what the live source decoded (the log may hold a few more frames).
  REQUIRE(replayed.samples.size() >= live.samples.size());
  size_t matched = 0;
  for (size_t i = 0; i < live.samples.size(); ++i) {
    const auto& a = live.samples[i];
    const auto& b = replayed.samples[i];
    if (a.frame_no == b.frame_no && a.sensor_id == b.sensor_id && a.status == b.status &&
        (a.position - b.position).norm() < 1e-12 && a.device_time == b.device_time)
      ++matched;
  }
  CHECK(matched == live.samples.size());
  CHECK(!(*src)->is_live());
  // canplayer itself, where installed, must parse it too (it needs a CAN socket to play,
  // so only the parser is exercised: log2long shares canplayer's parse_canframe).
  if (std::system("command -v log2long > /dev/null 2>&1") == 0) {
    const std::string cmd = "log2long < " + log + " > " + log + ".long";
    CHECK(std::system(cmd.c_str()) == 0);
    std::ifstream l(log + ".long");
    size_t n = 0;
    while (std::getline(l, line)) ++n;
    CHECK(n == lines);
  }
}

TEST_CASE("can: a malformed candump line ends the stream with the file and line") {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  const std::string log = std::string(BISECTOR_TEST_TMP) + "/bad.log";
  {
    std::ofstream o(log);
    o << "(1.000000) can0 080#0000000000001078\n(1.0001) can0 180#00\n";
  }
  auto src = open_candump(log, {0.0, {}});
  REQUIRE(src.ok());
  SampleBatch b;
  while ((*src)->read(b, std::chrono::milliseconds(10)) != ReadStatus::end) {
  }
  bool named = false;
  for (const auto& e : b.events)
    named = named || e.message.find("bad.log: line 2:") != std::string::npos;
  CHECK(named);
  CHECK_FALSE(open_candump("/nonexistent/x.log").ok());
}

TEST_CASE("can: a real SocketCAN interface (skipped where the kernel has no AF_CAN)") {
  if (!socketcan_available()) {
    WARN(
        "SKIPPED: this kernel has no AF_CAN sockets (no SocketCAN, no vcan); the socket read "
        "path is tested over socketpair above");
    return;
  }
  auto t = open_socketcan("vcan0");
  if (!t.ok()) {
    WARN("SKIPPED: no vcan0 interface: " << t.error().to_string());
    return;
  }
  canhub::CanFrame f = canhub::encode_heartbeat(1, canhub::kStateOperational);
  CHECK((*t)->write(f).ok());
}

TEST_CASE("can: driver specs parse and fail clearly") {
  auto p = parse_spec("polhemus-serial:/dev/ttyUSB0?baud=57600", "polhemus-serial");
  REQUIRE(p.ok());
  CHECK(p->body == "/dev/ttyUSB0");
  CHECK(p->options.at("baud") == "57600");
  CHECK_FALSE(open_driver_source("polhemus-serial:/dev/ttyUSB0?speed=1").ok());
  CHECK_FALSE(open_driver_source("candump:/x?factor=abc").ok());
  auto can = open_driver_source("can:nonexistent0");
  REQUIRE_FALSE(can.ok());
  CHECK(can.error().to_string().find("nonexistent0") != std::string::npos);
}
