// The replay source: lossless ordered delivery, timing at factor 1 and 4, ranges, looping,
// stop() and spec parsing (open_source: tests/live/test_sources.cpp).
#include <bisector/replay/replay_source.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <thread>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::replay;
using namespace std::chrono_literals;

namespace {

using Clock = std::chrono::steady_clock;

// `seconds` of `sensors` sensors at 240 Hz starting at host time t0.
std::shared_ptr<Session> make_session(double seconds, int sensors = 16, double t0 = 50.0) {
  auto s = std::make_shared<Session>();
  s->rig = default_rig();
  s->metadata.sample_rate = 240.0;
  const int frames = int(seconds * 240.0 + 0.5);
  s->samples.reserve(size_t(frames * sensors));
  for (int f = 0; f < frames; ++f)
    for (int id = 0; id < sensors; ++id) {
      SensorSample x;
      x.sensor_id = uint16_t(id);
      x.frame_no = uint64_t(f);
      x.host_time = t0 + f / 240.0;
      x.device_time = f / 240.0;
      x.position = {double(f), double(id), 0.0};
      s->samples.push_back(x);
    }
  return s;
}

// Reads until end; returns every sample delivered.
std::vector<SensorSample> drain(drivers::Source& src, size_t limit = SIZE_MAX) {
  std::vector<SensorSample> out;
  drivers::SampleBatch b;
  while (out.size() < limit) {
    b.clear();
    const auto st = src.read(b, 2000ms);
    out.insert(out.end(), b.samples.begin(), b.samples.end());
    if (st == drivers::ReadStatus::end) break;
  }
  return out;
}

}  // namespace

TEST_CASE("factor 0 delivers every sample of a long session, in order") {
  auto s = make_session(60.0);  // 230400 samples
  ReplaySource src(s, ReplayOptions{0.0, -1, -1, false, 256});
  CHECK_FALSE(src.is_live());
  CHECK(src.nominal_rate() == 240.0);
  CHECK(src.now() == s->samples.front().host_time);
  drivers::SampleBatch b;
  size_t next = 0;
  while (true) {
    b.clear();
    const auto st = src.read(b, 100ms);
    if (st == drivers::ReadStatus::end) break;
    REQUIRE(st == drivers::ReadStatus::data);
    REQUIRE(b.samples.size() <= 256);
    for (const auto& x : b.samples) {
      REQUIRE(next < s->samples.size());
      REQUIRE(x.host_time == s->samples[next].host_time);
      REQUIRE(x.sensor_id == s->samples[next].sensor_id);
      REQUIRE(x.frame_no == s->samples[next].frame_no);
      ++next;
    }
    REQUIRE(src.now() == b.samples.back().host_time);  // recording time of the last delivered
  }
  CHECK(next == s->samples.size());
  CHECK(src.stats().samples == s->samples.size());
  b.clear();
  CHECK(src.read(b, 10ms) == drivers::ReadStatus::end);  // stays ended
}

TEST_CASE("factor 1 plays in real time and never delivers a sample early") {
  auto s = make_session(0.5, 2);
  ReplaySource src(s, ReplayOptions{1.0, -1, -1, false, 64});
  const double t0 = s->samples.front().host_time;
  drivers::SampleBatch b;
  size_t n = 0;
  Clock::time_point start;
  bool first = true;
  while (true) {
    b.clear();
    const auto st = src.read(b, 50ms);
    if (first) {
      start = Clock::now();
      first = false;
    }
    if (st == drivers::ReadStatus::end) break;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    for (const auto& x : b.samples) REQUIRE(x.host_time - t0 <= elapsed + 0.01);
    if (!b.samples.empty()) {
      const double now = src.now();
      CHECK(now >= b.samples.back().host_time);
      CHECK(now - t0 <= elapsed + 0.05);
    }
    n += b.samples.size();
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  CHECK(n == s->samples.size());
  CHECK(elapsed >= 0.45);
  CHECK(elapsed < 1.5);  // tolerant: the machine is shared
}

TEST_CASE("factor 4 plays four times faster") {
  auto s = make_session(1.0, 1);
  ReplaySource src(s, ReplayOptions{4.0, -1, -1, false, 64});
  const auto start = Clock::now();
  CHECK(drain(src).size() == s->samples.size());
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  CHECK(elapsed >= 0.22);
  CHECK(elapsed < 0.9);
}

TEST_CASE("a slow consumer at factor 1 loses nothing") {
  auto s = make_session(0.3, 4);
  ReplaySource src(s, ReplayOptions{1.0, -1, -1, false, 1000});
  std::vector<SensorSample> got;
  drivers::SampleBatch b;
  while (true) {
    b.clear();
    const auto st = src.read(b, 100ms);
    got.insert(got.end(), b.samples.begin(), b.samples.end());
    if (st == drivers::ReadStatus::end) break;
    std::this_thread::sleep_for(60ms);  // slower than the data arrives
  }
  REQUIRE(got.size() == s->samples.size());
  for (size_t i = 0; i < got.size(); ++i) REQUIRE(got[i].host_time == s->samples[i].host_time);
}

TEST_CASE("start and end select a range of the recording") {
  auto s = make_session(2.0, 2);
  ReplaySource src(s, ReplayOptions{0.0, 0.5, 1.0, false, 64});
  const auto got = drain(src);
  REQUIRE(got.size() == 120 * 2);  // frames 120 .. 239
  CHECK(got.front().frame_no == 120);
  CHECK(got.back().frame_no == 239);
  CHECK_THAT(src.describe(), Catch::Contains("from 0.5 s") && Catch::Contains("to 1 s"));
}

TEST_CASE("loop repeats the range with host time, device time and frame numbers increasing") {
  auto s = make_session(2.0, 2);
  ReplaySource src(s, ReplayOptions{0.0, 0.5, 1.0, true, 64});
  const auto got = drain(src, 120 * 2 * 3 + 10);  // three and a bit passes
  REQUIRE(got.size() >= 120 * 2 * 3);
  for (size_t i = 1; i < got.size(); ++i) {
    INFO("sample " << i);
    if (got[i].sensor_id == 0) {
      REQUIRE(got[i].host_time > got[i - 1].host_time);
      REQUIRE(got[i].frame_no == got[i - 1].frame_no + 1);
      REQUIRE(got[i].device_time > got[i - 1].device_time);
    }
  }
  // Pass k is pass 0 shifted by k * (end - start) = 0.5 s.
  CHECK(got[240].host_time == Approx(got[0].host_time + 0.5));
  CHECK(got[480].host_time == Approx(got[0].host_time + 1.0));
  CHECK(got[240].position.x() == got[0].position.x());
  CHECK(got[480 + 1].frame_no == got[1].frame_no + 240);
  src.stop();
  drivers::SampleBatch b;
  CHECK(src.read(b, 10ms) == drivers::ReadStatus::end);
}

TEST_CASE("the replay source reports its session's metadata and labels; live sources nothing") {
  auto s = make_session(1.0);
  s->metadata.subject = "s07";
  s->metadata.object = "box";
  s->metadata.notes = "two pick-ups";
  s->metadata.extra["generator"] = "synth 3";
  s->annotations.push_back({1, 50.1, 50.4, "pick_up", "box"});
  s->annotations.push_back({2, 50.6, 50.9, "put_down", ""});
  ReplaySource src(s, ReplayOptions{}, "labelled");
  const drivers::StreamInfo info = static_cast<const drivers::Source&>(src).stream_info();
  CHECK(info.subject == "s07");
  CHECK(info.object == "box");
  CHECK(info.notes == "two pick-ups");
  CHECK(info.extra.at("generator") == "synth 3");
  REQUIRE(info.labels.size() == 2);
  CHECK(info.labels[0].label == "pick_up");
  CHECK(info.labels[0].start == 50.1);
  CHECK(info.labels[0].end == 50.4);
  CHECK(info.labels[0].object == "box");
  CHECK(info.labels[1].label == "put_down");
  // A source that knows nothing beyond its samples (the Source default, as live drivers).
  struct Bare : drivers::Source {
    std::string describe() const override { return "bare"; }
    bool is_live() const override { return true; }
    drivers::ReadStatus read(drivers::SampleBatch&, std::chrono::milliseconds) override { return drivers::ReadStatus::end; }
    void stop() override {}
    double now() const override { return 0.0; }
    drivers::SourceStats stats() const override { return {}; }
  } bare;
  CHECK(bare.stream_info().labels.empty());
  CHECK(bare.stream_info().subject.empty());
}

TEST_CASE("stop() makes a blocked read return end promptly") {
  auto s = make_session(1.0, 1);
  ReplaySource src(s, ReplayOptions{0.001, -1, -1, false, 1});  // next sample is ~4 s away
  drivers::SampleBatch b;
  REQUIRE(src.read(b, 100ms) == drivers::ReadStatus::data);
  std::thread stopper([&] {
    std::this_thread::sleep_for(100ms);
    src.stop();
  });
  const auto t = Clock::now();
  b.clear();
  const auto st = src.read(b, 10000ms);
  const double waited = std::chrono::duration<double>(Clock::now() - t).count();
  stopper.join();
  CHECK(st == drivers::ReadStatus::end);
  CHECK(waited < 2.0);
}

TEST_CASE("a read with nothing due times out") {
  auto s = make_session(1.0, 1);
  ReplaySource src(s, ReplayOptions{0.01, -1, -1, false, 1});
  drivers::SampleBatch b;
  REQUIRE(src.read(b, 100ms) == drivers::ReadStatus::data);
  b.clear();
  CHECK(src.read(b, 30ms) == drivers::ReadStatus::timeout);
  CHECK(b.samples.empty());
}

TEST_CASE("recorded events are delivered in time order among the samples") {
  auto s = make_session(0.5, 2);
  s->events.push_back({drivers::SourceEvent::Kind::dropped_frames, 50.25, 4, ""});
  s->events.push_back({drivers::SourceEvent::Kind::resync, 50.1, 9, ""});
  ReplaySource src(s, ReplayOptions{0.0, -1, -1, false, 16});
  drivers::SampleBatch b;
  std::vector<double> event_times;
  double last_sample = 0.0;
  while (true) {
    b.clear();
    const auto st = src.read(b, 100ms);
    for (const auto& e : b.events) {
      CHECK(e.time <= (b.samples.empty() ? 1e9 : b.samples.back().host_time));
      CHECK(e.time >= last_sample - 1.0 / 240.0);
      event_times.push_back(e.time);
    }
    if (!b.samples.empty()) last_sample = b.samples.back().host_time;
    if (st == drivers::ReadStatus::end) break;
  }
  REQUIRE(event_times.size() == 2);
  CHECK(event_times[0] == 50.1);
  CHECK(event_times[1] == 50.25);
  CHECK(src.stats().resyncs == 1);
  CHECK(src.stats().dropped_frames == 4);
}

TEST_CASE("replay specs parse, and bad ones say what is wrong") {
  auto p = parse_replay_spec("replay:/data/a?b.bsn?factor=2.5&start=1&end=3&loop=1&batch=8");
  REQUIRE(p.ok());
  CHECK(p->first == "/data/a?b.bsn");
  CHECK(p->second.factor == 2.5);
  CHECK(p->second.start == 1.0);
  CHECK(p->second.end == 3.0);
  CHECK(p->second.loop);
  CHECK(p->second.batch == 8);
  CHECK_FALSE(p->second.live);
  auto live = parse_replay_spec("replay:x.bsn?live=1&factor=1");
  REQUIRE(live.ok());
  CHECK(live->second.live);
  CHECK_THAT(parse_replay_spec("replay:x?live=2").error().message, Catch::Contains("live='2'"));
  auto plain = parse_replay_spec("x.bsn");
  REQUIRE(plain.ok());
  CHECK(plain->first == "x.bsn");
  CHECK(plain->second.factor == 1.0);
  CHECK_THAT(parse_replay_spec("replay:x?speed=2").error().message,
             Catch::Contains("unknown replay option 'speed'"));
  CHECK_THAT(parse_replay_spec("replay:x?factor=fast").error().message,
             Catch::Contains("not a number"));
  CHECK_THAT(parse_replay_spec("replay:x?factor=-1").error().message, Catch::Contains(">= 0"));
  CHECK_THAT(parse_replay_spec("replay:x?start=3&end=2").error().message,
             Catch::Contains("after start"));
  CHECK_THAT(parse_replay_spec("replay:x?loop=maybe").error().message, Catch::Contains("loop"));
  CHECK_THAT(parse_replay_spec("replay:?factor=1").error().message, Catch::Contains("no file"));
  CHECK_FALSE(open_replay("replay:/nonexistent/file.bsn").ok());
  CHECK_THAT(open_replay("replay:/nonexistent/file.bsn").error().to_string(),
             Catch::Contains("cannot open"));
}

TEST_CASE("a replay source refuses a missing file and a negative factor") {
  const std::string path = std::string(BISECTOR_TEST_TMP) + "/replay_source_refuse.bsn";
  auto s = make_session(0.1, 16);
  {
    SessionWriter w(path, s->metadata, s->rig);
    w.write(s->samples);
  }
  CHECK_THROWS_AS(ReplaySource(path + ".missing"), BisectorError);
  CHECK_THROWS_AS(ReplaySource(s, ReplayOptions{-2.0}), BisectorError);
  CHECK_NOTHROW(ReplaySource(path));
}
