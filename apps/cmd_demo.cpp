// `bisector demo`: the main job on bundled (generated) data. Makes a synthetic labelled
// dataset and its database, a continuous session with several interactions, replays it in
// real time through the live pipeline, prints what it recognises and scores it.
#include "commands.h"

#include <bisector/monitor/live_monitor.h>

#include <bisector/live/run.h>
#include <bisector/live/sinks.h>
#include <bisector/synth/generator.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace bisector::apps {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string dir = "bisector-demo";
  bool fast = false;
  // Sized for the README's 5-minute budget on 2 cores: the whole 185-clip table is generated
  // (seconds), and the database indexes the clips of the session's object (indexing costs one
  // IBS per frame), as a rig with that object on it would use.
  int clips = 185;
  double rate = 30.0;
  std::string object = "box";
  int interactions = 6;
  uint64_t seed = 3;
  double feature_rate = 10.0;
  std::string monitor;
  std::string monitor_token_file;
};

/// Runs another subcommand of this binary (the same one), so each step is what a user types.
void run_self(const std::string& args) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string cmd = "'" + self + "' " + args;
  std::cout << "$ bisector " << args << "\n" << std::flush;
  const int rc = std::system(cmd.c_str());
  if (rc != 0) throw BisectorError("step failed (exit " + std::to_string(rc) + "): bisector " + args);
}

/// Step 1: the labelled synthetic dataset, unless an earlier run made it.
void make_dataset(const DemoArgs& a, const fs::path& dataset) {
  std::cout << "== 1. labelled synthetic dataset (" << a.clips << " clips at " << a.rate << " Hz) in " << dataset << "\n";
  if (fs::exists(dataset / "manifest.tsv")) {
    std::cout << "  (already there)\n";
    return;
  }
  synth::DatasetOptions d;
  d.seed = a.seed;
  d.clips = a.clips;
  d.rate = a.rate;
  auto rep = synth::generate_dataset(dataset.string(), d, [](int done, int total) {
    if (done == total || done % 20 == 0) std::cout << "  generated " << done << "/" << total << "\n" << std::flush;
  });
  std::cout << fmt::format("  {} clips, {:.0f} s of motion\n", rep.rows.size(), rep.session_seconds);
}

/// Step 2: the interaction database of the demo object's clips (from the manifest: id, file,
/// class, object, ...).
void make_database(const DemoArgs& a, const fs::path& dataset, const fs::path& db) {
  std::cout << "== 2. interaction database " << db << "\n";
  std::string inputs;
  std::ifstream man(dataset / "manifest.tsv");
  int n = 0;
  for (std::string line; std::getline(man, line);) {
    std::vector<std::string> col;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, '\t');) col.push_back(c);
    if (col.size() > 3 && col[3] == a.object) {
      inputs += " '" + (dataset / col[1]).string() + "'";
      ++n;
    }
  }
  if (n == 0) throw BisectorError("the dataset has no clips of the object '" + a.object + "'");
  std::cout << fmt::format("  {} clips of the object '{}'\n", n, a.object);
  run_self("index" + inputs + " -o '" + db.string() + "' --methods multi_pfh --rate " + fmt::format("{}", a.feature_rate));
}

/// Step 3: the continuous session (the first of an earlier run's, or a new one).
std::string make_session(const DemoArgs& a, const fs::path& cont) {
  std::cout << "== 3. a continuous session with " << a.interactions << " interactions\n";
  std::vector<std::string> files;
  if (fs::exists(cont))
    for (const auto& e : fs::directory_iterator(cont))
      if (e.path().extension() == ".bsn") files.push_back(e.path().string());
  if (files.empty()) {
    synth::ContinuousOptions c;
    c.seed = a.seed + 1000;
    c.sessions = 1;
    c.interactions = a.interactions;
    c.rate = 120.0;
    c.object = a.object;
    files = synth::generate_continuous(cont.string(), c);
  }
  if (files.empty()) throw BisectorError("no continuous session was generated in " + cont.string());
  std::sort(files.begin(), files.end());
  run_self("info '" + files.front() + "'");
  return files.front();
}

/// Step 5: each true segment recognised or missed, the false alarms, the scores.
void print_comparison(const live::OnlineRunResult& r) {
  std::cout << "\n== 5. recognised vs true segments\n";
  auto s = recognizer::score_events(r.events, r.truth);
  for (size_t t = 0; t < r.truth.size(); ++t) {
    const auto& seg = r.truth[t];
    int hit = -1;
    for (size_t e = 0; e < r.events.size(); ++e)
      if (s.event_match[e] == static_cast<int>(t)) hit = static_cast<int>(e);
    if (seg.label == "other")
      std::cout << fmt::format("  true {:<10} {:6.2f}-{:6.2f} s  (a distractor: not reported, not scored)\n",
                               seg.label, seg.start, seg.end);
    else if (hit >= 0)
      std::cout << fmt::format("  true {:<10} {:6.2f}-{:6.2f} s  ->  recognised at {:6.2f} s (latency {:+.2f} s)\n",
                               seg.label, seg.start, seg.end, r.events[hit].emitted_at,
                               r.events[hit].emitted_at - seg.end);
    else
      std::cout << fmt::format("  true {:<10} {:6.2f}-{:6.2f} s  ->  missed\n", seg.label, seg.start, seg.end);
  }
  for (size_t e = 0; e < r.events.size(); ++e)
    if (s.event_match[e] < 0)
      std::cout << fmt::format("  false alarm: {} {:.2f}-{:.2f} s\n", r.events[e].label, r.events[e].start_time,
                               r.events[e].end_time);
  std::cout << fmt::format("\nprecision {:.2f}  recall {:.2f}  F1 {:.2f}  median latency {:.2f} s  ({} templates, thresholds {})\n",
                           s.precision, s.recall, s.f1, s.median_latency, r.templates, r.threshold_origin);
  std::cout << live::counters_text(r.counters) << "\n";
}

int demo(const DemoArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path dir = fs::absolute(a.dir);
  fs::create_directories(dir);
  const fs::path dataset = dir / "dataset";
  const fs::path db = dir / "interactions.db";
  make_dataset(a, dataset);
  make_database(a, dataset, db);
  const std::string session = make_session(a, dir / "continuous");

  std::cout << "== 4. live pipeline: replaying " << (a.fast ? "as fast as possible" : "in real time")
            << " (features at " << a.feature_rate << " Hz)\n" << std::flush;
  live::OnlineRunOptions o;
  o.source = "replay:" + session + "?factor=" + (a.fast ? "0" : "1");
  o.db_path = db.string();
  o.cfg = default_pipeline_config();
  o.cfg.live.feature_rate = a.feature_rate;
  std::unique_ptr<monitor::LiveMonitor> mon;
  if (!a.monitor.empty()) {
    mon = monitor::start_live_monitor(a.monitor, a.monitor_token_file, o.source, {}, o.cfg, "demo");
    o.sinks.push_back(mon.get());
  }
  print_comparison(live::run_online(o));
  std::cout << fmt::format("the interaction log is in {} (bisector db list-log --db '{}')\n", db.string(), db.string());
  std::cout << fmt::format("demo took {:.0f} s\n",
                           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}

}  // namespace

void register_demo(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  auto* cmd = app.add_subcommand(
      "demo",
      "The main job on generated data: a labelled synthetic dataset (the paper's 185 clips) and its\n"
      "interaction database, then a continuous session of several interactions replayed in real\n"
      "time through the live pipeline; prints each interaction as it is recognised, then compares\n"
      "with the true segments (precision, recall, latency). Reuses what an earlier run made in --dir.");
  cmd->add_option("--dir", a->dir, "Working folder for the dataset, database and session")->capture_default_str();
  cmd->add_flag("--fast", a->fast, "Replay as fast as possible instead of in real time");
  cmd->add_option("--clips", a->clips, "Clips in the database's dataset")->capture_default_str();
  cmd->add_option("--rate", a->rate, "Sample rate of the dataset clips, Hz")->capture_default_str();
  cmd->add_option("--interactions", a->interactions, "Interactions in the continuous session")->capture_default_str();
  cmd->add_option("--object", a->object, "The object of the session (its clips make the database)")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of everything generated")->capture_default_str();
  cmd->add_option("--monitor", a->monitor, "Watch the live run in the browser: serve the monitor on [ADDR:]PORT");
  cmd->add_option("--monitor-token-file", a->monitor_token_file, "The monitor's token (see `bisector live --help`)");
  cmd->add_option("--feature-rate", a->feature_rate, "Feature frames per second in the live run")->capture_default_str();
  cmd->callback([a] { demo(*a); });
}

}  // namespace bisector::apps
