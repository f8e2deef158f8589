// SourceQueue (drivers/src/source_queue.h), the hand-over between a driver's device thread
// and Source::read(): order, batching, the bound and its counted drops, timeouts, stop.
#include "source_queue.h"

#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

using namespace bisector;
using namespace bisector::drivers;
using detail::SourceQueue;
using namespace std::chrono_literals;

namespace {

SampleBatch samples(uint64_t first, uint64_t n) {
  SampleBatch b;
  for (uint64_t i = 0; i < n; ++i) {
    SensorSample s;
    s.frame_no = first + i;
    s.host_time = static_cast<double>(first + i) * 0.01;
    b.samples.push_back(s);
  }
  return b;
}

SourceEvent event(SourceEvent::Kind k, double t) {
  SourceEvent e;
  e.kind = k;
  e.time = t;
  return e;
}

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST_CASE("source queue: everything pushed comes out once, in order, in one take") {
  SourceQueue q;
  auto a = samples(0, 3);
  a.events.push_back(event(SourceEvent::Kind::connected, 0.0));
  q.push(std::move(a));
  CHECK(a.samples.empty());  // the pushed batch is left empty for reuse
  CHECK(a.events.empty());
  q.push(samples(3, 2));
  SampleBatch out;
  REQUIRE(q.pop(out, 0ms) == ReadStatus::data);
  REQUIRE(out.samples.size() == 5);
  for (size_t i = 0; i < 5; ++i) CHECK(out.samples[i].frame_no == i);
  REQUIRE(out.events.size() == 1);
  CHECK(out.events[0].kind == SourceEvent::Kind::connected);
  SampleBatch again;
  CHECK(q.pop(again, 0ms) == ReadStatus::timeout);
  CHECK(again.samples.empty());
}

TEST_CASE("source queue: an empty batch is not data") {
  SourceQueue q;
  q.push(SampleBatch{});
  SampleBatch out;
  CHECK(q.pop(out, 10ms) == ReadStatus::timeout);
}

TEST_CASE("source queue: pop waits up to its timeout, and wakes at once for a push") {
  SourceQueue q;
  SampleBatch out;
  auto t0 = std::chrono::steady_clock::now();
  CHECK(q.pop(out, 100ms) == ReadStatus::timeout);
  CHECK(since(t0) >= 0.09);
  std::thread producer([&] {
    std::this_thread::sleep_for(50ms);
    q.push(samples(7, 1));
  });
  t0 = std::chrono::steady_clock::now();
  CHECK(q.pop(out, 5000ms) == ReadStatus::data);
  CHECK(since(t0) < 2.0);
  producer.join();
  REQUIRE(out.samples.size() == 1);
  CHECK(out.samples[0].frame_no == 7);
}

TEST_CASE("source queue: past its bound the oldest samples go, counted in an info event") {
  SourceQueue q(10);
  q.push(samples(0, 8));
  q.push(samples(8, 8));  // 16 queued, bound 10: frames 0..5 go
  SampleBatch out;
  REQUIRE(q.pop(out, 0ms) == ReadStatus::data);
  REQUIRE(out.samples.size() == 10);
  CHECK(out.samples.front().frame_no == 6);
  CHECK(out.samples.back().frame_no == 15);
  REQUIRE(out.events.size() == 1);
  CHECK(out.events[0].kind == SourceEvent::Kind::info);
  CHECK(out.events[0].count == 6);
  CHECK(out.events[0].message.find("6 samples dropped") != std::string::npos);
  CHECK(out.events[0].time == Approx(0.06));
  // The count is reported once.
  q.push(samples(16, 1));
  SampleBatch next;
  REQUIRE(q.pop(next, 0ms) == ReadStatus::data);
  CHECK(next.events.empty());
}

TEST_CASE("source queue: after stop, what is queued is still read, then the end") {
  SourceQueue q;
  q.push(samples(0, 2));
  q.stop();
  CHECK(q.stopped());
  SampleBatch out;
  CHECK(q.pop(out, 0ms) == ReadStatus::data);
  CHECK(out.samples.size() == 2);
  CHECK(q.pop(out, 0ms) == ReadStatus::end);
}

TEST_CASE("source queue: stop wakes a waiting reader and a sleeping device thread at once") {
  SourceQueue q;
  std::thread stopper([&] {
    std::this_thread::sleep_for(50ms);
    q.stop();
  });
  auto t0 = std::chrono::steady_clock::now();
  SampleBatch out;
  CHECK(q.pop(out, 10000ms) == ReadStatus::end);
  CHECK(since(t0) < 5.0);
  stopper.join();

  SourceQueue q2;
  CHECK(q2.sleep_for(20ms));  // not stopped: sleeps the whole time, says so
  std::thread stopper2([&] {
    std::this_thread::sleep_for(50ms);
    q2.stop();
  });
  t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(q2.sleep_for(10000ms));
  CHECK(since(t0) < 5.0);
  stopper2.join();
}
