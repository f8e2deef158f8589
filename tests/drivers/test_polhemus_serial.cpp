// The Polhemus driver through the real serial transport (Boost.Asio) against the emulated
// device behind a pseudo-terminal: start-up, streaming, garbage, watchdog, unplug, resets.
#include <bisector/drivers/emulators/pty_device.h>
#include <bisector/drivers/serial_transport.h>

#include "playback_test_util.h"
#include "polhemus_test_util.h"

#include <catch2/catch.hpp>

#include <thread>

#include <filesystem>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::test;
using Kind = SourceEvent::Kind;

namespace {

struct Rig {
  std::shared_ptr<emulators::EmulatedPolhemus> dev;
  std::unique_ptr<emulators::PtyPolhemus> pty;
  std::unique_ptr<polhemus::PolhemusSource> src;

  explicit Rig(const std::string& name, emulators::EmulatedPolhemusOptions o = {},
               std::function<void(emulators::EmulatedPolhemus&)> before = {},
               bool flow_control = false) {
    std::filesystem::create_directories(BISECTOR_TEST_TMP);
    dev = std::make_shared<emulators::EmulatedPolhemus>(std::move(o));
    if (before) before(*dev);
    pty = std::make_unique<emulators::PtyPolhemus>(dev, std::string(BISECTOR_TEST_TMP) + "/" + name,
                                                   flow_control);
    const std::string path = pty->link_path();
    src = std::make_unique<polhemus::PolhemusSource>(
        [path] {
          return open_serial({path, 115200});
        },
        fast_options());
  }
};

}  // namespace

TEST_CASE("serial: start-up sequence, then 16 stations streaming at 240 Hz") {
  Rig r("tty-startup");
  SampleBatch all;
  REQUIRE(
      collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 16 * 120; }));
  const auto cmds = r.dev->commands();
  const std::vector<std::string> expect = {"P", "F1", "U1", "O*,8,9,11,3,7", "^U0", "Q0", "C"};
  REQUIRE(cmds == expect);
  REQUIRE(!all.events.empty());
  CHECK(all.events[0].kind == Kind::connected);
  CHECK(all.events[0].message.find("16 active stations") != std::string::npos);
  CHECK(r.src->stations().size() == 16);
  // Every station, in metres, matching the emulated motion.
  const auto motion = emulators::default_motion();
  std::array<int, 16> per{};
  for (const auto& s : all.samples) {
    REQUIRE(s.sensor_id < 16);
    ++per[s.sensor_id];
    const auto truth = motion(s.sensor_id + 1, s.frame_no);
    CHECK((s.position - truth->position).norm() < 1e-5);
    CHECK(s.orientation.angularDistance(truth->orientation) < 1e-5);
  }
  for (int n : per) CHECK(n >= 100);
  // Device time runs at 240 Hz from Q0; host time follows it.
  const auto& a = all.samples.front();
  const auto& b = all.samples.back();
  CHECK((b.device_time - a.device_time) == Approx((b.frame_no - a.frame_no) / 240.0).margin(0.002));
  CHECK(b.host_time <= steady_seconds());
  CHECK(b.host_time > steady_seconds() - 1.0);
  CHECK(r.src->stats().samples >= 16 * 120);
}

TEST_CASE("serial: the emulated unit streams a recorded session, every frame of it") {
  // With RTS/CTS: a host that falls behind for more than the pty's few kB (~20 ms) must not
  // lose bytes here; what this test is about is that every frame arrives intact.
  Rig r("tty-playback", emulators::polhemus_options(load_playback("playback-serial")), {}, true);
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 15.0, has_full_pass));
  // f32 centimetres and f32 quaternions on the wire.
  check_playback(all, 2e-7, 1e-6);
}

TEST_CASE("serial: garbage in the stream is skipped and counted as a resync") {
  Rig r("tty-garbage");
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  r.dev->inject_garbage(37);
  REQUIRE(collect(*r.src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::resync) >= 1; }));
  const size_t before = all.samples.size();
  REQUIRE(collect(*r.src, all, 5.0,
                  [&](const SampleBatch& b) { return b.samples.size() >= before + 160; }));
  CHECK(r.src->stats().resyncs >= 1);
  for (const auto& e : all.events)
    if (e.kind == Kind::resync) CHECK(e.count >= 30);  // a few garbage bytes may frame
}

TEST_CASE("serial: a stalled device trips the watchdog, is reset and streams again") {
  Rig r("tty-stall");
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  r.dev->stall(steady_seconds(), 0.8);
  REQUIRE(collect(*r.src, all, 8.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::reconnected) >= 1; }));
  const size_t n = all.samples.size();
  REQUIRE(
      collect(*r.src, all, 5.0, [&](const SampleBatch& b) { return b.samples.size() >= n + 160; }));
  bool watchdog = false;
  for (const auto& e : all.events)
    if (e.kind == Kind::disconnected) watchdog = e.message.find("watchdog") != std::string::npos;
  CHECK(watchdog);
  CHECK(count_events(all, Kind::reset) >= 1);  // the reopen after a watchdog resets (F0)
  CHECK(r.src->stats().reconnects == 1);
}

TEST_CASE("serial: unplug mid-stream, reconnect when back, gap recorded") {
  Rig r("tty-unplug");
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  r.pty->unplug();
  REQUIRE(collect(*r.src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::disconnected) >= 1; }));
  const double t_unplug = steady_seconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  r.pty->replug();
  REQUIRE(collect(*r.src, all, 8.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::reconnected) >= 1; }));
  const size_t n = all.samples.size();
  REQUIRE(
      collect(*r.src, all, 5.0, [&](const SampleBatch& b) { return b.samples.size() >= n + 160; }));
  double t_disc = 0, t_rec = 0;
  for (const auto& e : all.events) {
    if (e.kind == Kind::disconnected) t_disc = e.time;
    if (e.kind == Kind::reconnected) t_rec = e.time;
  }
  CHECK(t_disc <= t_unplug);
  CHECK(t_rec - t_disc >= 0.4);
  // No sample falls inside the gap.
  for (const auto& s : all.samples)
    CHECK((s.host_time <= t_disc + 0.01 || s.host_time >= t_rec - 0.05));
  // The replugged unit came up with power-on defaults and got the whole start-up again.
  const auto cmds = r.dev->commands();
  CHECK(std::count(cmds.begin(), cmds.end(), std::string("F1")) >= 2);
}

TEST_CASE("serial: a unit that does not answer gets an escalating reset") {
  Rig r("tty-wedged", {}, [](emulators::EmulatedPolhemus& d) { d.wedge(2); });
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 10.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  std::vector<uint64_t> levels;
  for (const auto& e : all.events)
    if (e.kind == Kind::reset) levels.push_back(e.count);
  CHECK(levels == std::vector<uint64_t>{1, 2});
  const auto cmds = r.dev->commands();
  CHECK(std::find(cmds.begin(), cmds.end(), "^Y") != cmds.end());
}

TEST_CASE("serial: frames the device lost show up as dropped frames") {
  Rig r("tty-drop");
  SampleBatch all;
  REQUIRE(collect(*r.src, all, 5.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  r.dev->skip_frames(25);
  REQUIRE(collect(*r.src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::dropped_frames) >= 1; }));
  for (const auto& e : all.events)
    if (e.kind == Kind::dropped_frames) CHECK(e.count >= 25);
  CHECK(r.src->stats().dropped_frames >= 25);
}

TEST_CASE("serial: a missing port is a clear error") {
  auto t = open_serial({"/nonexistent/ttyUSB9", 115200});
  REQUIRE(!t.ok());
  CHECK(t.error().to_string().find("/nonexistent/ttyUSB9") != std::string::npos);
}
