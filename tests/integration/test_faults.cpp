// Fault injection through the real code paths of the live pipeline, one test per fault, each
// with the outcome docs/reliability.md documents: a feature worker throws; the source (the
// Polhemus serial driver over a pseudo-terminal) disconnects mid-stream and comes back; the
// SQLite database is locked by another process while events arrive; the disk fills while
// recording; a sink blocks; the feature stage is slow.
#include <bisector/drivers/emulators/pty_device.h>
#include <bisector/drivers/serial_transport.h>
#include <bisector/live/pipeline.h>
#include <bisector/live/sinks.h>
#include <bisector/replay/replay_source.h>
#include <bisector/replay/session.h>

#include "../apps/cli_run.h"
#include "../drivers/polhemus_test_util.h"
#include "live_test_support.h"

#include <sys/mount.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include "test_tmp.h"

using namespace bisector;
namespace fs = std::filesystem;

namespace {

struct CountingSink : live::EventSink {
  std::vector<double> times;
  bool closed = false;
  bool throw_on_feature = false;
  void on_event(const recognizer::InteractionEvent&) override {}
  void on_feature(const pipeline::FrameFeature& f) override {
    times.push_back(f.time);
    if (throw_on_feature && times.size() == 3) throw BisectorError("injected sink fault");
  }
  void close(const live::LiveCounters&) override { closed = true; }
};

PipelineConfig fast_config() {
  PipelineConfig cfg = default_pipeline_config();
  cfg.live.feature_rate = 10.0;
  cfg.live.feature_threads = 2;
  return cfg;
}

/// What a recording holds, read back as `bisector info` and salvage read it.
struct Recorded {
  size_t samples = 0;
  std::vector<drivers::SourceEvent> events;
  std::optional<replay::Damage> damage;
};
Recorded read_back(const std::string& path) {
  auto r = replay::SessionReader::open(path);
  REQUIRE(r.ok());
  Recorded out;
  replay::SessionRecord rec;
  while ((*r)->next(rec)) {
    if (rec.kind == replay::SessionRecord::Kind::samples) out.samples += rec.samples.size();
    if (rec.kind == replay::SessionRecord::Kind::event) out.events.push_back(rec.event);
  }
  out.damage = (*r)->damage();
  return out;
}

std::string scratch(const std::string& name) {
  const std::string p = test::tmp_path("faults-", name);
  fs::remove_all(p);
  return p;
}

/// A tmpfs of `kb` kilobytes mounted for the test's lifetime (needs root: CI's machine and
/// this one run the tests as root); unmounted however the test ends.
struct SmallDisk {
  std::string dir;
  bool mounted = false;
  explicit SmallDisk(const std::string& name, int kb) : dir(scratch(name)) {
    fs::create_directories(dir);
    const std::string opts = "size=" + std::to_string(kb) + "k";
    mounted = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted) ::umount2(dir.c_str(), MNT_DETACH);
  }
};

}  // namespace

TEST_CASE("fault: a stage that throws ends the live run promptly with its error, never a hang") {
  auto session = test::make_clip("fault");
  replay::ReplayOptions ro;
  ro.factor = 0.0;
  replay::ReplaySource source(session, ro, "fault");
  live::LiveOptions lo;
  lo.cfg = fast_config();
  CountingSink sink;
  SECTION("a feature worker throws on the 5th frame; the recording is closed and readable") {
    lo.record_path = scratch("worker-throws.bsn");
    auto n = std::make_shared<std::atomic<int>>(0);
    lo.feature_fault = [n](const RigFrame&) {
      if (++*n == 5) throw BisectorError("injected feature fault");
    };
    live::OnlinePipeline pipeline(source, session->rig, std::nullopt, lo);
    pipeline.add_sink(&sink);
    const std::string error = test::run_bounded(pipeline, std::chrono::seconds(30));
    CHECK(error.find("injected feature fault") != std::string::npos);
    CHECK(sink.closed);             // the sinks were closed
    CHECK(sink.times.size() <= 4);  // features in order up to the failed frame, no further
    CHECK(std::is_sorted(sink.times.begin(), sink.times.end()));
    // The recording holds every sample read before the run stopped, and ends cleanly.
    const auto c = pipeline.counters();
    CHECK(c.samples > 0);
    CHECK(c.recorded == c.samples);
    const Recorded rec = read_back(lo.record_path);
    CHECK_FALSE(rec.damage);
    CHECK(rec.samples == c.samples);
  }
  SECTION("a sink throws") {
    sink.throw_on_feature = true;
    live::OnlinePipeline pipeline(source, session->rig, std::nullopt, lo);
    pipeline.add_sink(&sink);
    const std::string error = test::run_bounded(pipeline, std::chrono::seconds(30));
    CHECK(error.find("injected sink fault") != std::string::npos);
    CHECK(sink.times.size() == 3);
  }
}

TEST_CASE("fault: the disk fills while recording: the run ends naming the file, the file is readable") {
  SmallDisk disk("small-disk", 64);
  if (!disk.mounted) {
    WARN("SKIPPED: cannot mount a tmpfs here (not root?): " << std::strerror(errno));
    return;
  }
  // Several seconds of 16 sensors is some hundreds of kB: far more than 64 kB.
  auto session = test::make_clip("disk_full");
  const std::string path = disk.dir + "/rec.bsn";
  SECTION("the pipeline") {
    replay::ReplayOptions ro;
    ro.factor = 0.0;
    replay::ReplaySource source(session, ro, "disk-full");
    live::LiveOptions lo;
    lo.cfg = fast_config();
    lo.record_path = path;
    live::OnlinePipeline pipeline(source, session->rig, std::nullopt, lo);
    CountingSink sink;
    pipeline.add_sink(&sink);
    const std::string error = test::run_bounded(pipeline, std::chrono::seconds(30));
    INFO(error);
    CHECK(error.find(std::strerror(ENOSPC)) != std::string::npos);
    CHECK(error.find(path) != std::string::npos);
    CHECK(sink.closed);
    const auto c = pipeline.counters();
    CHECK(c.recorded < session->samples.size());
    // What reached the file before the disk was full reads back; at worst its last record is
    // cut short (the reader stops there, salvage copies what is before it).
    const Recorded rec = read_back(path);
    CHECK(rec.samples > 0);
    CHECK(rec.samples <= c.recorded);
  }
  SECTION("bisector live: a non-zero exit and the error on stderr") {
    const std::string in = scratch("disk-full-in.bsn");
    {
      replay::SessionWriter w(in, session->metadata, session->rig);
      w.write(session->samples);
      w.close();
    }
    const auto r = test::run("live --source 'replay:" + in + "?factor=0' --feature-rate 5 --record " + path);
    INFO(r.out);
    CHECK(r.code != 0);
    CHECK(r.out.find("bisector: error:") != std::string::npos);
    CHECK(r.out.find(std::strerror(ENOSPC)) != std::string::npos);
    CHECK(r.out.find(path) != std::string::npos);
    CHECK(read_back(path).samples > 0);
  }
}

TEST_CASE("fault: a sink blocks: ingest and the recording go on, frames are dropped and counted") {
  auto session = test::make_clip("sink_blocks");
  replay::ReplayOptions ro;
  ro.factor = 2.0;  // paced as a device, twice as fast
  ro.live = true;
  replay::ReplaySource source(session, ro, "sink-blocks");
  live::LiveOptions lo;
  lo.cfg = fast_config();
  lo.cfg.live.queue_frames = 4;
  lo.record_path = scratch("sink-blocks.bsn");
  live::OnlinePipeline pipeline(source, session->rig, std::nullopt, lo);
  struct BlockingSink : live::EventSink {
    live::OnlinePipeline* p = nullptr;
    size_t features = 0;
    uint64_t samples_before = 0, samples_after = 0;
    void on_event(const recognizer::InteractionEvent&) override {}
    void on_feature(const pipeline::FrameFeature&) override {
      if (++features != 3) return;
      samples_before = p->counters().samples;
      std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // 3 s of stream
      samples_after = p->counters().samples;
    }
  } sink;
  sink.p = &pipeline;
  pipeline.add_sink(&sink);
  const std::string error = test::run_bounded(pipeline, std::chrono::seconds(60));
  REQUIRE(error.empty());
  const auto c = pipeline.counters();
  // While the sink was blocked the source was still read: 1.5 s at 2x is 3 s of stream; a
  // stalled ingest would have read nothing (at least 1 s of it, on a busy machine).
  const double rate = session->metadata.sample_rate * static_cast<double>(session->rig.sensor_ids().size());
  INFO("samples read while the sink blocked " << sink.samples_after - sink.samples_before);
  CHECK(static_cast<double>(sink.samples_after - sink.samples_before) > rate);
  // Every sample read is in the recording; the frames the feature stage could not take were
  // dropped and counted, and every frame is accounted for.
  CHECK(c.samples == session->samples.size());
  CHECK(c.recorded == c.samples);
  CHECK(read_back(lo.record_path).samples == c.samples);
  CHECK(c.dropped > 0);
  CHECK(c.features + c.decimated + c.dropped == c.frames);
  CHECK(c.features == sink.features);
}

TEST_CASE("fault: a slow feature stage costs no recorded sample") {
  auto session = test::make_clip("slow_features");
  replay::ReplayOptions ro;
  ro.factor = 2.0;
  ro.live = true;
  replay::ReplaySource source(session, ro, "slow-features");
  live::LiveOptions lo;
  lo.cfg = fast_config();
  lo.cfg.live.queue_frames = 4;
  lo.record_path = scratch("slow-features.bsn");
  // Every feature takes 0.3 s more: two workers manage ~7 frames a second of the 20 offered.
  lo.feature_fault = [](const RigFrame&) { std::this_thread::sleep_for(std::chrono::milliseconds(300)); };
  live::OnlinePipeline pipeline(source, session->rig, std::nullopt, lo);
  CountingSink sink;
  pipeline.add_sink(&sink);
  REQUIRE(test::run_bounded(pipeline, std::chrono::seconds(60)).empty());
  const auto c = pipeline.counters();
  CHECK(c.samples == session->samples.size());
  CHECK(c.recorded == c.samples);
  CHECK(read_back(lo.record_path).samples == c.samples);
  CHECK(c.dropped > 0);
  CHECK(c.features + c.decimated + c.dropped == c.frames);
}

TEST_CASE("fault: the source disconnects mid-stream and comes back: the run goes on, the gap recorded") {
  // The Polhemus driver over its real serial transport, the emulated unit behind a pty.
  auto dev = std::make_shared<drivers::emulators::EmulatedPolhemus>();
  fs::create_directories(BISECTOR_TEST_TMP);
  drivers::emulators::PtyPolhemus pty(dev, scratch("tty-pipeline"));
  const std::string port = pty.link_path();
  drivers::polhemus::PolhemusSource source([port] { return drivers::open_serial({port, 115200}); },
                                           drivers::test::fast_options());
  live::LiveOptions lo;
  lo.cfg = fast_config();
  lo.cfg.live.feature_rate = 5.0;
  lo.record_path = scratch("disconnect.bsn");
  live::OnlinePipeline pipeline(source, default_rig(), std::nullopt, lo);
  CountingSink sink;
  pipeline.add_sink(&sink);
  std::thread fault([&] {
    auto wait_for = [&](auto done, double seconds) {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
      while (!done() && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      return done();
    };
    const bool streaming = wait_for([&] { return pipeline.counters().samples >= 16 * 120; }, 10.0);
    pty.unplug();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    pty.replug();
    const uint64_t at_replug = pipeline.counters().samples;
    const bool back = wait_for([&] { return pipeline.counters().samples >= at_replug + 16 * 120; }, 10.0);
    CHECK(streaming);
    CHECK(back);
    pipeline.stop();
  });
  const std::string error = test::run_bounded(pipeline, std::chrono::seconds(40));
  fault.join();
  CHECK(error.empty());
  const auto c = pipeline.counters();
  CHECK(c.recorded == c.samples);
  const Recorded rec = read_back(lo.record_path);
  CHECK_FALSE(rec.damage);
  CHECK(rec.samples == c.samples);
  auto count = [&](drivers::SourceEvent::Kind k) {
    return std::count_if(rec.events.begin(), rec.events.end(), [k](const auto& e) { return e.kind == k; });
  };
  CHECK(count(drivers::SourceEvent::Kind::disconnected) >= 1);
  CHECK(count(drivers::SourceEvent::Kind::reconnected) >= 1);
  CHECK(sink.closed);
}

TEST_CASE("fault: the SQLite database is locked by another process while events arrive: none is lost") {
  const std::string db = scratch("locked.db");
  fs::remove(db + "-spill.db");
  { REQUIRE(recognizer::Database::open(db).ok()); }
  // A second process, the sqlite3 shell, takes the write lock and holds it for 3 s.
  const std::string marker = scratch("locked.marker");
  const std::string cmd = "sqlite3 '" + db + "'";
  FILE* holder = popen(cmd.c_str(), "w");
  REQUIRE(holder != nullptr);
  std::fprintf(holder, "BEGIN EXCLUSIVE;\nINSERT INTO meta(key, value) VALUES('locked-by', 'test');\n"
                       ".shell touch '%s'\n", marker.c_str());
  std::fflush(holder);
  for (int i = 0; i < 200 && !fs::exists(marker); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(fs::exists(marker));

  recognizer::LogWriterOptions lw;
  lw.memory_capacity = 4;  // so that the wait also goes through the spill file
  live::DatabaseLogSink sink(db, "locked-test", lw, 30.0);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 30; ++i) {
    recognizer::InteractionEvent e;
    e.label = "pick_up";
    e.start_time = i;
    e.end_time = i + 0.5;
    e.start_frame = static_cast<uint64_t>(i * 10);
    e.end_frame = static_cast<uint64_t>(i * 10 + 5);
    sink.on_event(e);  // never waits for the database
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // 30 events in about 1.5 s, none of them held up by the lock.
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(2500));
  const auto during = sink.status();
  CHECK(during.written == 0);
  CHECK(during.spilled > 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  std::fprintf(holder, "COMMIT;\n.quit\n");
  pclose(holder);
  sink.close({});
  const auto st = sink.status();
  CHECK(st.written == 30);
  CHECK(st.pending() == 0);
  auto d = recognizer::Database::open(db);
  REQUIRE(d.ok());
  auto log = d->list_log(0);  // newest first
  REQUIRE(log.ok());
  REQUIRE(log->size() == 30);
  for (size_t i = 0; i < 30; ++i) CHECK((*log)[29 - i].frame_begin == static_cast<int64_t>(i * 10));
}
