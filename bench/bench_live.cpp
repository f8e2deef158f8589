// The live pipeline at a rig's data rate: 16 sensors at 240 Hz replayed at factor 1 *as a live
// device* (replay:FILE?factor=1&live=1: frames the feature workers cannot keep up with are
// dropped and counted, exactly as with hardware), through frame assembly, the feature workers
// on every core, incremental key-frames and the online recognizer against a database of the
// session object's clips. Same-run baselines, printed as ratios:
//   - the feature rate sustained: feature frames / recording seconds against the configured rate;
//   - ingest: samples delivered against samples recorded, and frames dropped (goal: none);
//   - latency from a sample's arrival to its frame's feature and to an event (p50, p99);
//   - factor 0 (as fast as possible, nothing dropped): recording seconds per wall second.
//   - the same with the monitor (bisector live --monitor): its sink alone, and its sink with a
//     WebSocket client reading everything on a thread of its own (BM_LiveMonitor): the
//     throughput cost of the monitor, as ratios to the run without it.
// The session and the database are generated in-process (seeded): BISECTOR_BENCH_DB names an
// existing database instead (its clips of the session's object are used), and
// BISECTOR_BENCH_INTERACTIONS the number of interactions in the session (default 6).
#include <benchmark/benchmark.h>
#include <bisector/monitor/client.h>
#include <bisector/monitor/live_monitor.h>
#include <bisector/monitor/server.h>
#include <bisector/pipeline_config.h>
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/recognizer/online_eval.h>
#include <bisector/live/run.h>
#include <bisector/replay/session.h>
#include <bisector/synth/generator.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

using namespace bisector;
using namespace bisector::recognizer;
using namespace bisector::live;
namespace fs = std::filesystem;

namespace {

const std::string kObject = "box";

struct Fixture {
  std::string session;  // 240 Hz, 16 sensors, continuous
  std::string db;
  double seconds = 0.0;
  size_t samples = 0;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    const fs::path dir = fs::temp_directory_path() / ("bisector-bench-live-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    synth::ContinuousOptions c;
    c.seed = 21;
    c.sessions = 1;
    c.interactions = std::getenv("BISECTOR_BENCH_INTERACTIONS")
                         ? std::atoi(std::getenv("BISECTOR_BENCH_INTERACTIONS"))
                         : 6;
    c.rate = 240.0;
    c.object = kObject;
    const auto files = synth::generate_continuous((dir / "continuous").string(), c);
    x.session = files.at(0);
    auto rs = replay::read_session(x.session);
    if (!rs.ok()) throw BisectorError(rs.error().to_string());
    x.samples = rs->session.samples.size();
    x.seconds = rs->session.samples.back().host_time - rs->session.samples.front().host_time;

    if (const char* env = std::getenv("BISECTOR_BENCH_DB")) {
      x.db = env;
    } else {
      // The box's clips of the 185-clip table (30 Hz is what the database needs: the index
      // gives the features 10 frames per second), indexed as `bisector index --rate 10`.
      std::vector<std::string> clips;
      for (const auto& spec : synth::default_dataset_specs(1, 185, 30.0)) {
        if (spec.object != kObject) continue;
        const std::string p = (dir / (spec.id + ".bsn")).string();
        synth::write_session(p, synth::generate_clip(spec));
        clips.push_back(p);
      }
      x.db = (dir / "box.db").string();
      auto db = Database::open(x.db);
      if (!db.ok()) throw BisectorError(db.error().to_string());
      auto& database = db.value();
      IndexOptions io;
      io.methods = {"multi_pfh"};
      io.rate = 10.0;
      const auto rep = index_sessions(database, clips, io);
      std::printf("database: %d box clips indexed in %.1f s\n", rep.clips, rep.seconds);
    }
    std::printf("session: %.1f s, %zu samples (16 sensors at 240 Hz = %.0f samples/s)\n", x.seconds,
                x.samples, x.samples / x.seconds);
    return x;
  }();
  return f;
}

struct RunFigures {
  OnlineRunResult r;
  OnlineScore score;
};
std::map<std::string, RunFigures> g_runs;

RunFigures run(double factor, bool live, double feature_rate, std::vector<EventSink*> sinks = {}) {
  const Fixture& f = fixture();
  OnlineRunOptions o;
  o.sinks = std::move(sinks);
  o.source = "replay:" + f.session + "?factor=" + std::to_string(factor) + (live ? "&live=1" : "");
  o.db_path = f.db;
  o.cfg = default_pipeline_config();
  o.cfg.live.feature_rate = feature_rate;
  o.console = false;
  o.log_to_db = false;
  o.handle_signals = false;
  RunFigures x;
  x.r = run_online(o);
  x.score = score_events(x.r.events, x.r.truth);
  return x;
}

void report(benchmark::State& state, const RunFigures& x, double feature_rate) {
  const auto& c = x.r.counters;
  state.counters["drops"] = static_cast<double>(c.dropped);
  state.counters["sustained"] = c.features / c.stream_seconds / feature_rate;
  state.counters["x_realtime"] = c.stream_seconds / c.wall_seconds;
  state.counters["feat_p50_ms"] = c.feature_latency.p50_ms;
  state.counters["feat_p99_ms"] = c.feature_latency.p99_ms;
  state.counters["event_p50_ms"] = c.event_latency.p50_ms;
  state.counters["event_p99_ms"] = c.event_latency.p99_ms;
  state.counters["F1"] = x.score.f1;
  state.counters["events"] = static_cast<double>(x.r.events.size());
  state.counters["latency_vs_truth_s"] = x.score.median_latency;
}

// range(0) = 1: real time as a live device; 0: as fast as possible (the replay waits for the
// consumer: nothing dropped). range(1): the feature rate, Hz.
void BM_Live(benchmark::State& state) {
  const bool realtime = state.range(0) != 0;
  const double rate = static_cast<double>(state.range(1));
  fixture();
  for (auto _ : state) {
    auto x = run(realtime ? 1.0 : 0.0, realtime, rate);
    report(state, x, rate);
    g_runs[(realtime ? "factor 1, live, " : "factor 0, ") + std::to_string(int(rate)) + " Hz"] = std::move(x);
  }
}
BENCHMARK(BM_Live)
    ->ArgNames({"realtime", "rate"})
    ->Args({1, 10})
    ->Args({1, 30})
    ->Args({0, 10})
    ->Args({0, 30})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

/// The page's assets, or a stand-in index.html (the bench serves no page, only the stream).
std::string web_dir() {
  std::string d = monitor::find_web_dir();
  if (!d.empty()) return d;
  const fs::path t = fs::temp_directory_path() / ("bisector-bench-web-" + std::to_string(::getpid()));
  fs::create_directories(t);
  std::ofstream(t / "index.html") << "<!doctype html>";
  return t.string();
}

struct MonitorFigures {
  uint64_t messages = 0, bytes = 0, dropped = 0;
};
std::map<std::string, MonitorFigures> g_monitor;

// range(0): 1 factor 1 as a live device, 0 as fast as possible; range(1): 0 the monitor's sink
// with no client, 1 with a WebSocket client reading every message. Features at 10 Hz.
void BM_LiveMonitor(benchmark::State& state) {
  const bool realtime = state.range(0) != 0;
  const bool client = state.range(1) != 0;
  const double rate = 10.0;
  const Fixture& f = fixture();
  for (auto _ : state) {
    auto rs = replay::read_session(f.session);
    monitor::ServerOptions so;
    so.web_dir = web_dir();
    monitor::LiveMonitorOptions mo;
    mo.cfg = default_pipeline_config();
    mo.cfg.live.feature_rate = rate;
    monitor::LiveMonitor mon(so, rs->session.rig, mo);
    std::atomic<bool> done{false};
    MonitorFigures mf;
    std::thread reader;
    if (client) {
      monitor::ClientOptions co;
      co.port = mon.server().port();
      auto c = std::make_shared<monitor::Client>(co);
      reader = std::thread([c, &done, &mf] {
        while (!done && !c->closed())
          if (auto m = c->read(0.2)) {
            ++mf.messages;
            mf.bytes += m->data.size();
          }
      });
      while (mon.server().clients() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    auto x = run(realtime ? 1.0 : 0.0, realtime, rate, {&mon});
    done = true;
    if (reader.joinable()) reader.join();
    mf.dropped = mon.server().stats().dropped;
    report(state, x, rate);
    state.counters["client_MB"] = static_cast<double>(mf.bytes) / 1e6;
    state.counters["client_lost"] = static_cast<double>(mf.dropped);
    const std::string name = std::string(realtime ? "factor 1, live, " : "factor 0, ") + "10 Hz, monitor" + (client ? "+client" : "");
    g_runs[name] = std::move(x);
    g_monitor[name] = mf;
  }
}
BENCHMARK(BM_LiveMonitor)
    ->ArgNames({"realtime", "client"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

// The sink's own cost on the ingest thread: LiveMonitor::on_frame per assembled frame (240 a
// second from a 240 Hz rig), with a client connected and reading. Its poses go out at most 60
// times a second of wall time, so most calls only note the frame.
void BM_MonitorOnFrame(benchmark::State& state) {
  monitor::ServerOptions so;
  so.web_dir = web_dir();
  monitor::LiveMonitorOptions mo;
  mo.ibs_rate = 0;  // the IBS thread is measured by the runs above, not here
  monitor::LiveMonitor mon(so, default_rig(), mo);
  monitor::ClientOptions co;
  co.port = mon.server().port();
  auto c = std::make_shared<monitor::Client>(co);
  std::atomic<bool> done{false};
  std::thread reader([c, &done] {
    while (!done && !c->closed()) c->read(0.2);
  });
  while (mon.server().clients() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  RigFrame frame;
  for (auto& v : frame.bone_valid) v = true;
  frame.object_valid = true;
  for (auto _ : state) {
    frame.time += 1.0 / 240;
    ++frame.frame_no;
    mon.on_frame(frame);
  }
  done = true;
  reader.join();
  state.counters["share_of_a_core_at_240Hz"] =
      benchmark::Counter(static_cast<double>(state.iterations()) / 240.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_MonitorOnFrame)->Unit(benchmark::kNanosecond)->MinTime(1.0)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  const Fixture& f = fixture();
  std::printf("\n%u hardware threads; session %.1f s (%zu samples, 16 sensors at 240 Hz)\n",
              std::thread::hardware_concurrency(), f.seconds, f.samples);
  std::printf("%-22s %9s %8s %8s %10s %12s %12s %6s %11s %5s\n", "run", "samples", "dropped",
              "decim.", "sustained", "feature ms", "event ms", "vs end", "x realtime", "F1");
  for (const auto& [name, x] : g_runs) {
    const auto& c = x.r.counters;
    const double rate = c.features / c.stream_seconds;
    std::printf("%-22s %9.3f %8llu %8llu %6.1f Hz %5.1f/%6.1f %5.0f/%6.0f %5.2fs %11.1f %5.2f\n",
                name.c_str(), double(c.samples) / double(f.samples),
                static_cast<unsigned long long>(c.dropped),
                static_cast<unsigned long long>(c.decimated), rate, c.feature_latency.p50_ms,
                c.feature_latency.p99_ms, c.event_latency.p50_ms, c.event_latency.p99_ms,
                x.score.median_latency, c.stream_seconds / c.wall_seconds, x.score.f1);
  }
  std::printf(
      "samples: delivered / recorded (1 = none lost); sustained: feature frames per recording "
      "second;\nfeature ms: p50/p99 wall time from a sample's arrival to its frame's feature; "
      "event ms: p50/p99\nwall time from the arrival of the frame at an event's end to the event; "
      "vs end: median of event\ntime minus true segment end (recording time, as eval-online); x "
      "realtime: recording seconds\nper wall second.\n");
  // The monitor's cost: each monitor run against the same run without it.
  for (const auto& [name, mf] : g_monitor) {
    const std::string base = name.substr(0, name.find(", monitor"));
    const auto b = g_runs.find(base), m = g_runs.find(name);
    if (b == g_runs.end() || m == g_runs.end()) continue;
    const auto &cb = b->second.r.counters, &cm = m->second.r.counters;
    std::printf("%-34s features %.3f x, x-realtime %.3f x, pipeline drops %llu (without: %llu), client got %llu messages / %.1f MB, lost %llu\n",
                name.c_str(), double(cm.features) / double(std::max<uint64_t>(cb.features, 1)),
                (cm.stream_seconds / cm.wall_seconds) / (cb.stream_seconds / cb.wall_seconds),
                static_cast<unsigned long long>(cm.dropped), static_cast<unsigned long long>(cb.dropped),
                static_cast<unsigned long long>(mf.messages), mf.bytes / 1e6, static_cast<unsigned long long>(mf.dropped));
  }
  return 0;
}
