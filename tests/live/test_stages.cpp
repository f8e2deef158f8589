// The live stages' shared pieces (live/src/stages.h): the ordered hand-off of feature results
// and the counters. The stages themselves run end to end in tests/integration (replay,
// faults, hang).
#include "stages.h"

#include <catch2/catch.hpp>

#include <chrono>
#include <future>
#include <thread>

using namespace bisector;
using namespace bisector::live::stages;
using namespace std::chrono_literals;

namespace {
FrameJob frame_at(double t) {
  FrameJob j;
  j.frame.time = t;
  j.arrival = t;
  return j;
}
FeatureJob feature_at(double t) {
  FeatureJob j;
  j.feature.time = t;
  j.feature.valid = true;
  return j;
}
}  // namespace

TEST_CASE("Reorder: results put out of order come out in frame order; the end once the workers are done") {
  FrameQueue frames(8, pipeline::Backpressure::wait);
  for (int i = 0; i < 3; ++i) frames.push(frame_at(i));
  frames.close();
  Reorder r(8, 2);
  std::vector<std::pair<uint64_t, FrameJob>> taken;
  while (auto j = r.take(frames, 10ms)) taken.push_back(std::move(*j));
  REQUIRE(taken.size() == 3);
  for (uint64_t i = 0; i < 3; ++i) CHECK(taken[i].first == i);  // numbered in queue order
  CHECK(frames.closed_and_empty());
  FeatureJob out;
  CHECK(r.next(out, 1ms) == Reorder::Next::waiting);
  r.put(2, feature_at(2));
  r.put(1, feature_at(1));
  CHECK(r.next(out, 1ms) == Reorder::Next::waiting);  // frame 0 still missing
  r.put(0, feature_at(0));
  for (double t : {0.0, 1.0, 2.0}) {
    REQUIRE(r.next(out, 1ms) == Reorder::Next::result);
    CHECK(out.feature.time == t);
  }
  r.worker_done();
  CHECK(r.next(out, 1ms) == Reorder::Next::waiting);  // one worker still running
  r.worker_done();
  CHECK(r.next(out, 1ms) == Reorder::Next::end);
}

TEST_CASE("Reorder: workers take no frame while the limit of results waits; abort wakes every wait") {
  FrameQueue frames(8, pipeline::Backpressure::wait);
  for (int i = 0; i < 4; ++i) frames.push(frame_at(i));
  Reorder r(2, 1);
  auto a = r.take(frames, 10ms);
  auto b = r.take(frames, 10ms);
  REQUIRE(a);
  REQUIRE(b);
  r.put(b->first, feature_at(1));  // frame 1 waits for frame 0
  r.put(a->first + 10, feature_at(9));
  CHECK_FALSE(r.take(frames, 20ms));  // two results wait: no room
  CHECK(frames.size() == 2);          // and no frame was taken
  // A worker blocked waiting for room and the recognizer waiting for frame 0 both wake on abort.
  auto worker = std::async(std::launch::async, [&] { return r.take(frames, 10s).has_value(); });
  auto consumer = std::async(std::launch::async, [&] {
    FeatureJob out;
    Reorder::Next n;
    while ((n = r.next(out, 10s)) == Reorder::Next::result) {
    }
    return n;
  });
  std::this_thread::sleep_for(50ms);
  const auto t0 = std::chrono::steady_clock::now();
  r.abort();
  REQUIRE(worker.wait_for(2s) == std::future_status::ready);
  REQUIRE(consumer.wait_for(2s) == std::future_status::ready);
  CHECK(std::chrono::steady_clock::now() - t0 < 1s);  // woken, not timed out
  CHECK_FALSE(worker.get());
  CHECK(consumer.get() == Reorder::Next::end);
  CHECK(r.aborted());
}

TEST_CASE("Counters: what the stages add is in the snapshot, with latencies") {
  Counters c;
  drivers::SampleBatch batch;
  batch.samples.resize(5);
  drivers::SourceEvent resync;
  resync.kind = drivers::SourceEvent::Kind::resync;
  resync.count = 0;  // counted as one
  drivers::SourceEvent dropped;
  dropped.kind = drivers::SourceEvent::Kind::dropped_frames;
  dropped.count = 7;
  batch.events = {resync, dropped};
  c.add_read(batch);
  c.add_decimated();
  c.add_recorded(5);
  FeatureJob f = feature_at(2.5);
  f.arrival = 1.0;
  f.done = 1.02;
  c.add_feature(f);
  f.feature.valid = false;
  c.add_feature(f);
  c.set_keyframes(3);
  c.add_event(0.1);
  c.add_event(std::nullopt);
  c.set_wall(4.0);
  const live::LiveCounters s = c.snapshot();
  CHECK(s.samples == 5);
  CHECK(s.resyncs == 1);
  CHECK(s.device_dropped_frames == 7);
  CHECK(s.decimated == 1);
  CHECK(s.recorded == 5);
  CHECK(s.features == 2);
  CHECK(s.invalid_features == 1);
  CHECK(s.stream_seconds == 2.5);
  CHECK(s.keyframes == 3);
  CHECK(s.events == 2);
  CHECK(s.event_latency.count == 1);
  CHECK(s.event_latency.p50_ms == Approx(100.0));
  CHECK(s.feature_latency.count == 2);
  CHECK(s.feature_latency.max_ms == Approx(20.0));
  CHECK(s.wall_seconds == 4.0);
}
