// The Polhemus driver through the real libusb transport against the emulated device behind
// umockdev: enumeration by vid/pid, endpoints from the descriptors, serial number, start-up,
// streaming 16 stations, zero-length packets, garbage, unplug/replug, pre-firmware units.
#if BISECTOR_NO_UMOCKDEV
#include <catch2/catch.hpp>
TEST_CASE("usb: emulated device tests (skipped: built without umockdev or libusb)") {
  WARN("SKIPPED: configure with libusb-1.0 and umockdev (libumockdev-dev) to run these");
}
#else
#include <bisector/drivers/polhemus/commands.h>
#include <bisector/drivers/usb_transport.h>

#include "playback_test_util.h"
#include "polhemus_test_util.h"
#include "umockdev_polhemus.h"

#include <catch2/catch.hpp>

#include <thread>

using namespace bisector;
using namespace bisector::drivers;
using namespace bisector::drivers::test;
using Kind = SourceEvent::Kind;

namespace {

std::unique_ptr<polhemus::PolhemusSource> usb_source(const UsbOptions& o = {}) {
  auto first = open_polhemus_usb(o);
  if (!first) FAIL(first.error().to_string());
  return std::make_unique<polhemus::PolhemusSource>([o] { return open_polhemus_usb(o); },
                                                    std::move(*first), fast_options());
}

}  // namespace

TEST_CASE("usb: the emulated unit enumerates with its ids and serial") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus usb(dev);
  auto list = list_polhemus_usb();
  REQUIRE(list.ok());
  REQUIRE(list->size() == 1);
  CHECK((*list)[0].product_id == 0xff12);
  CHECK((*list)[0].product == "Liberty");
  CHECK((*list)[0].serial == "LY0042");
  CHECK_FALSE((*list)[0].needs_firmware);
  auto wrong = open_polhemus_usb({"NOPE"});
  REQUIRE_FALSE(wrong.ok());
  CHECK(wrong.error().message.find("serial NOPE") != std::string::npos);
}

TEST_CASE("usb: start-up and 16 stations streaming through async bulk reads") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus usb(dev);
  auto src = usb_source({"LY0042"});
  SampleBatch all;
  REQUIRE(
      collect(*src, all, 8.0, [](const SampleBatch& b) { return b.samples.size() >= 16 * 60; }));
  const std::vector<std::string> expect = {"P", "F1", "U1", "O*,8,9,11,3,7", "^U0", "Q0", "C"};
  CHECK(dev->commands() == expect);
  CHECK(all.events.at(0).kind == Kind::connected);
  CHECK(src->describe().find("Liberty") != std::string::npos);
  const auto motion = emulators::default_motion();
  for (const auto& s : all.samples) {
    const auto truth = motion(s.sensor_id + 1, s.frame_no);
    CHECK((s.position - truth->position).norm() < 1e-5);
  }
}

TEST_CASE("usb: a write of a multiple of wMaxPacketSize is followed by a zero-length packet") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus usb(dev);
  auto t = open_polhemus_usb({});
  REQUIRE(t.ok());
  REQUIRE((*t)->write(std::string(63, 'x') + "\r").ok());  // 64 bytes
  CHECK(usb.zero_length_packets() == 1);
  REQUIRE((*t)->write(polhemus::encode_command("F1")).ok());
  CHECK(usb.zero_length_packets() == 1);
  CHECK(usb.out_bytes() == 67);
}

TEST_CASE("usb: garbage, then unplug and replug with the gap recorded") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus usb(dev);
  auto src = usb_source();
  SampleBatch all;
  REQUIRE(collect(*src, all, 8.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  dev->inject_garbage(29);
  REQUIRE(collect(*src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::resync) >= 1; }));
  usb.unplug();
  REQUIRE(collect(*src, all, 5.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::disconnected) >= 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  usb.plug();
  REQUIRE(collect(*src, all, 8.0,
                  [](const SampleBatch& b) { return count_events(b, Kind::reconnected) >= 1; }));
  const size_t n = all.samples.size();
  REQUIRE(
      collect(*src, all, 5.0, [&](const SampleBatch& b) { return b.samples.size() >= n + 160; }));
  CHECK(src->stats().reconnects == 1);
}

TEST_CASE("usb: the emulated unit streams a recorded session, every frame of it") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>(
      emulators::polhemus_options(load_playback("playback-usb")));
  UmockdevPolhemus usb(dev);
  auto src = usb_source();
  SampleBatch all;
  REQUIRE(collect(*src, all, 15.0, has_full_pass));
  // f32 centimetres and f32 quaternions on the wire.
  check_playback(all, 2e-7, 1e-6);
}

TEST_CASE("usb: a unit without its firmware is detected and named") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus usb(dev, 0xff11);
  auto t = open_polhemus_usb({});
  REQUIRE_FALSE(t.ok());
  CHECK(t.error().message.find("Liberty") != std::string::npos);
  CHECK(t.error().message.find("firmware is not loaded") != std::string::npos);
}
TEST_CASE("usb: a stalled bulk IN endpoint is cleared and the stream goes on") {
  auto dev = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus usb(dev);
  auto src = usb_source();
  SampleBatch all;
  REQUIRE(collect(*src, all, 8.0, [](const SampleBatch& b) { return b.samples.size() >= 160; }));
  usb.stall_next_in();
  // The event thread clears the halt (outside the transfer callback) and resubmits the read.
  const size_t n = all.samples.size();
  REQUIRE(collect(*src, all, 5.0, [&](const SampleBatch& b) { return b.samples.size() >= n + 320; }));
  CHECK(usb.halts_cleared() == 1);
  CHECK(count_events(all, Kind::disconnected) == 0);
  CHECK(src->stats().reconnects == 0);
}

TEST_CASE("usb: unplugging a second identical unit leaves this one streaming") {
  auto dev_a = std::make_shared<emulators::EmulatedPolhemus>();
  auto dev_b = std::make_shared<emulators::EmulatedPolhemus>();
  UmockdevPolhemus a(dev_a, 0xff12, {2, 1, "LY0042"});
  UmockdevPolhemus b(dev_b, 0xff12, {3, 2, "LY0043"}, &a);
  auto list = list_polhemus_usb();
  REQUIRE(list.ok());
  REQUIRE(list->size() == 2);
  auto src_a = usb_source({"LY0042"});
  SampleBatch all_a;
  REQUIRE(collect(*src_a, all_a, 8.0, [](const SampleBatch& x) { return x.samples.size() >= 160; }));
  // Unit B leaves: A's transport hears of it (same vendor and product), but it is not A.
  b.unplug();
  const size_t n = all_a.samples.size();
  REQUIRE(collect(*src_a, all_a, 5.0, [&](const SampleBatch& x) { return x.samples.size() >= n + 480; }));
  CHECK(count_events(all_a, Kind::disconnected) == 0);
  CHECK(src_a->stats().reconnects == 0);
  // And A's own departure is still seen.
  a.unplug();
  REQUIRE(collect(*src_a, all_a, 5.0,
                  [](const SampleBatch& x) { return count_events(x, Kind::disconnected) >= 1; }));
}

#endif
