// `bisector live`: the main job on any source: samples in, labelled interactions out.
#include "cli_common.h"
#include "commands.h"

#include <bisector/monitor/live_monitor.h>
#include <bisector/live/run.h>
#include <bisector/live/sinks.h>
#include <bisector/live/sources.h>

#include <fmt/format.h>

#include <chrono>
#include <csignal>
#include <iostream>
#include <map>

namespace bisector::apps {
namespace {

struct LiveArgs {
  std::string source;
  std::string db;
  std::string rig;
  std::string object;
  std::string config;
  std::string record;
  std::string json;
  std::string log_spill;
  std::string monitor;
  std::string monitor_token_file;
  bool json_features = false;
  bool print = false;
  bool no_log = false;
  double seconds = 0;
  double threshold_scale = 0;
  double feature_rate = 0;
};

volatile std::sig_atomic_t g_stop = 0;

/// --print: check a stream without the pipeline: a line per second with each sensor's rate,
/// status and position, and the source's events as they come.
int print_stream(const LiveArgs& a) {
  auto src = live::open_source(a.source);
  if (!src) throw BisectorError(src.error());
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::cout << "streaming " << (*src)->describe() << " (Ctrl-C to stop)\n";
  drivers::SampleBatch batch;
  std::map<uint16_t, std::pair<int, SensorSample>> per_sensor;
  auto t0 = std::chrono::steady_clock::now(), last = t0;
  uint64_t total = 0;
  while (!g_stop) {
    batch.clear();
    auto st = (*src)->read(batch, std::chrono::milliseconds(100));
    for (const auto& e : batch.events)
      std::cout << fmt::format("  event {} at {:.3f} s: {} {}\n", drivers::event_kind_name(e.kind), e.time, e.count, e.message);
    for (const auto& s : batch.samples) {
      auto& [n, lastS] = per_sensor[s.sensor_id];
      ++n;
      lastS = s;
    }
    total += batch.samples.size();
    auto now = std::chrono::steady_clock::now();
    double dt = std::chrono::duration<double>(now - last).count();
    if (dt >= 1.0 || st == drivers::ReadStatus::end) {
      std::cout << fmt::format("t={:.1f} s  samples {}\n", (*src)->now(), total);
      for (auto& [id, v] : per_sensor) {
        const SensorSample& s = v.second;
        std::cout << fmt::format("  sensor {:2}  {:6.1f} Hz  {:<12} pos [{:7.3f} {:7.3f} {:7.3f}] m  q [{:.3f} {:.3f} {:.3f} {:.3f}]\n",
                                 id, v.first / std::max(dt, 1e-3), status_name(s.status), s.position.x(),
                                 s.position.y(), s.position.z(), s.orientation.w(), s.orientation.x(),
                                 s.orientation.y(), s.orientation.z());
        v.first = 0;
      }
      last = now;
    }
    if (st == drivers::ReadStatus::end) break;
    if (a.seconds > 0 && std::chrono::duration<double>(now - t0).count() >= a.seconds) break;
  }
  return 0;
}

}  // namespace

void register_live(CLI::App& app) {
  auto a = std::make_shared<LiveArgs>();
  auto* cmd = app.add_subcommand(
      "live",
      "Run the live pipeline on a source and print the interactions it recognises.\n"
      "Samples -> frames (rig calibration) -> IBS features -> key-frames -> subsequence DTW against\n"
      "every clip of the database. Events are printed, optionally written as JSON lines, and\n"
      "logged into the database's interaction log (review with `bisector db list-log`).\n"
      "Live sources drop frames (counted) when features fall behind; replay never drops.");
  cmd->add_option("--source", a->source, "Source spec:\n" + live::source_usage())->required();
  cmd->add_option("--db", a->db,
                  "Interaction database (from `bisector index`): a file (SQLite), or a PostgreSQL\n"
                  "server as postgresql://USER@HOST[:PORT]/DBNAME[?sslmode=require] (password from\n"
                  "~/.pgpass or PGPASSFILE, never on the command line). Without it only features run");
  cmd->add_option("--rig", a->rig, "Rig config for hardware sources (replay uses the session's rig)");
  cmd->add_option("--object", a->object,
                  "Match against the database's clips of this object only (default: the rig's "
                  "object when the database has clips of it; '*': every clip)");
  cmd->add_option("--config", a->config, "Pipeline config TOML (default: config/pipeline/default.toml)");
  cmd->add_option("--record", a->record, "Also record every raw sample to this session file");
  cmd->add_option("--json", a->json, "Write events as JSON lines to this file ('-' for stdout)");
  cmd->add_flag("--json-features", a->json_features, "With --json: also one line per feature frame");
  cmd->add_flag("--print", a->print, "Only check the stream: per-sensor rate, status and pose once a second");
  cmd->add_flag("--no-log", a->no_log, "Do not write events into the database's interaction log");
  cmd->add_option("--log-spill", a->log_spill,
                  "While the database is unreachable, logged events wait in memory, then in this\n"
                  "local SQLite file, and are written when it is back (default: DB-spill.db beside\n"
                  "a file; ~/.local/state/bisector/log-spill-HASH.db for a server)");
  cmd->add_option("--monitor", a->monitor,
                  "Serve the live monitor page on [ADDR:]PORT (default address 127.0.0.1; port 0:\n"
                  "any free one, printed). Another address needs a token (docs/monitor.md)");
  cmd->add_option("--monitor-token-file", a->monitor_token_file,
                  "The monitor's token, first line of this file (else $BISECTOR_MONITOR_TOKEN, else\n"
                  "generated and printed once for a non-loopback address)");
  cmd->add_option("--seconds", a->seconds, "With --print: stop after this many seconds");
  cmd->add_option("--threshold-scale", a->threshold_scale, "Multiply every class threshold (stricter < 1 < looser)");
  cmd->add_option("--feature-rate", a->feature_rate, "Frames per second given to the feature stage");
  cmd->callback([a] {
    if (a->print) {
      print_stream(*a);
      return;
    }
    live::OnlineRunOptions o;
    o.source = a->source;
    o.db_path = a->db;
    o.rig_path = a->rig;
    o.object = a->object;
    o.cfg = config_or_default(a->config);
    if (a->threshold_scale > 0) o.cfg.recognizer.threshold_scale = a->threshold_scale;
    if (a->feature_rate > 0) o.cfg.live.feature_rate = a->feature_rate;
    o.record_path = a->record;
    o.json_path = a->json;
    o.json_features = a->json_features;
    o.log_to_db = !a->no_log;
    o.log_spill = a->log_spill;
    o.console = a->json != "-";
    std::unique_ptr<monitor::LiveMonitor> mon;
    if (!a->monitor.empty()) {
      mon = monitor::start_live_monitor(a->monitor, a->monitor_token_file, a->source, a->rig, o.cfg, "live");
      o.sinks.push_back(mon.get());
    }
    auto r = live::run_online(o);
    std::FILE* out = a->json == "-" ? stderr : stdout;
    std::fprintf(out, "\n%s\n", live::counters_text(r.counters).c_str());
    if (!r.truth.empty()) {
      auto s = recognizer::score_events(r.events, r.truth);
      std::fprintf(out, "against the session's %zu annotated segments: precision %.2f recall %.2f F1 %.2f, median latency %.2f s\n",
                   r.truth.size(), s.precision, s.recall, s.f1, s.median_latency);
    }
  });
}

}  // namespace bisector::apps
