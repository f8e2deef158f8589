// `bisector eval-online`: the online recognizer scored over annotated continuous sessions.
#include "cli_common.h"
#include "commands.h"

#include <bisector/live/run.h>
#include <bisector/rig.h>
#include <bisector/live/sinks.h>
#include <bisector/recognizer/online_study.h>
#include <bisector/text_file.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace bisector::apps {
namespace {

struct EvalOnlineArgs {
  std::string db;
  std::vector<std::string> sessions;
  std::string out;
  std::string config;
  double feature_rate = 0;
  double threshold_scale = 0;
  std::vector<double> sweep, sweep_penalty, sweep_wait;
  std::string object;
  bool verbose = false;
  bool explain = false;
  bool calibrate_by_subject = false;
  std::string write_config;
};

std::string grid_text(const std::vector<double>& grid) {
  std::string g;
  for (double x : grid) g += fmt::format(" {:g}", x);
  return g;
}

void print_calibration(const recognizer::Calibration& c, const std::vector<double>& grid) {
  std::cout << fmt::format("\nthreshold scale calibrated on the other subjects (grid:{}):\n", grid_text(grid));
  std::cout << fmt::format("{:<10} {:>8} {:>5} {:>4} {:>4} {:>4}\n", "subject", "scale", "F1-in", "TP", "FP", "FN");
  for (const auto& s : c.subjects)
    std::cout << fmt::format("{:<10} {:>8.3f} {:>5.2f} {:>4} {:>4} {:>4}\n", s.subject, s.scale, s.f1_others,
                             s.held_out.tp, s.held_out.fp, s.held_out.fn);
  std::cout << fmt::format("held-out subjects pooled: precision {:.3f}  recall {:.3f}  F1 {:.3f}\n", c.pooled.precision,
                           c.pooled.recall, c.pooled.f1);
  std::cout << fmt::format("over every subject: scale {:g}, precision {:.3f}  recall {:.3f}  F1 {:.3f}\n", c.scale_all,
                           c.all.precision, c.all.recall, c.all.f1);
}

/// The calibration's scale into a pipeline config: the --config given (else the bundled
/// default, so the file is complete) with [recognizer] threshold_scale set, written whole or
/// not at all.
void write_calibrated_config(const std::string& path, const std::string& config, const recognizer::Calibration& c) {
  const std::string base = config.empty() ? config_dir() + "/pipeline/default.toml" : config;
  std::ifstream in(base, std::ios::binary);
  if (!in) throw BisectorError(Error{"cannot open pipeline config", base, {}, {}});
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  auto out = with_config_value(text, base, "recognizer", "threshold_scale", c.scale_all);
  if (!out) throw BisectorError(out.error());
  const std::string header = fmt::format(
      "# bisector eval-online --calibrate-by-subject: [recognizer] threshold_scale {:g} has the best F1 ({:.3f}) over\n"
      "# the sessions of {} subjects; chosen on the other subjects, the held-out F1 was {:.3f}.\n",
      c.scale_all, c.all.f1, c.subjects.size(), c.pooled.f1);
  if (auto st = write_text_file(path, header + *out); !st) throw BisectorError(st.error());
  std::cout << fmt::format("wrote {} ([recognizer] threshold_scale = {:g}): use it with --config\n", path, c.scale_all);
}

void print_explanations(const std::vector<recognizer::SegmentExplanation>& ex) {
  std::string file;
  for (const auto& e : ex) {
    if (e.file != file) std::cout << fmt::format("\n{}:\n", file = e.file);
    std::string line;
    for (const auto& c : e.classes)
      line += fmt::format("  {}={:.4f}/{}", c.label, c.distance, c.threshold ? fmt::format("{:.4f}", *c.threshold) : "-");
    std::cout << fmt::format("  {:<10} {:6.2f}-{:6.2f} ({} frames):{}\n", e.segment.label, e.segment.start,
                             e.segment.end, e.frames, line);
  }
}

void print_sweep(const std::vector<recognizer::SweepRow>& rows) {
  std::cout << fmt::format("\n{:>8} {:>6} {:>8} {:>4} {:>4} {:>4} {:>9} {:>7} {:>6} {:>8}\n", "penalty", "wait",
                           "scale", "TP", "FP", "FN", "precision", "recall", "F1", "latency");
  for (const auto& r : rows) {
    const auto& sc = r.score;
    std::cout << fmt::format("{:>8.5f} {:>6.2f} {:>8.3f} {:>4} {:>4} {:>4} {:>9.3f} {:>7.3f} {:>6.3f} {:>7.2f}s\n",
                             r.stretch_penalty, r.max_wait, r.threshold_scale, sc.tp, sc.fp, sc.fn, sc.precision,
                             sc.recall, sc.f1, sc.median_latency);
  }
}


/// One session replayed through the live pipeline: its events scored, printed, written.
struct SessionRun {
  live::OnlineRunResult result;
  recognizer::OnlineScore score;
  recognizer::EarlyScore early;
};

SessionRun replay_session(const EvalOnlineArgs& a, const PipelineConfig& cfg, const std::string& file, bool keep) {
  live::OnlineRunOptions o;
  o.source = "replay:" + file + "?factor=0";
  o.db_path = a.db;
  o.cfg = cfg;
  o.console = false;
  o.log_to_db = false;
  o.object = a.object;
  o.keep_features = keep;
  o.handle_signals = false;
  SessionRun r{live::run_online(o), {}, {}};
  r.score = recognizer::score_events(r.result.events, r.result.truth);
  r.early = recognizer::score_early(r.result.provisional, r.result.truth, 0.5);
  return r;
}

void print_session(const SessionRun& s, bool verbose) {
  if (!verbose) return;
  for (const auto& t : s.result.truth)
    std::cout << fmt::format("    true  {:<10} {:7.2f}-{:7.2f}\n", t.label, t.start, t.end);
  for (size_t e = 0; e < s.result.events.size(); ++e) {
    const auto& ev = s.result.events[e];
    std::cout << fmt::format("    event {:<10} {:7.2f}-{:7.2f} at {:7.2f} score {:.3f} clip {} {}\n", ev.label,
                             ev.start_time, ev.end_time, ev.emitted_at, ev.score, ev.best_clip,
                             s.score.event_match[e] >= 0 ? "ok" : "FALSE");
  }
}

void write_events(std::ofstream& out, const std::string& file, const SessionRun& s) {
  auto write = [&](const std::string& event) {
    nlohmann::ordered_json j;
    j["session"] = file;
    j["event"] = nlohmann::ordered_json::parse(event);
    out << j.dump() << "\n";
  };
  for (const auto& e : s.result.events) write(live::event_json(e));
  for (const auto& p : s.result.provisional) write(live::provisional_json(p));
}

void print_totals(const recognizer::OnlineScore& total, const recognizer::EarlyScore& early, size_t sessions,
                  double stream, double wall) {
  std::cout << fmt::format("\n{:<10} {:>4} {:>4} {:>4} {:>12}\n", "class", "TP", "FP", "FN", "half-way");
  for (const auto& [k, v] : total.per_class) {
    const auto it = early.per_class.find(k);
    const std::string hw =
        it == early.per_class.end() ? "-" : fmt::format("{}/{}", it->second.tp, it->second.tp + it->second.fn);
    std::cout << fmt::format("{:<10} {:>4} {:>4} {:>4} {:>12}\n", k, v.tp, v.fp, v.fn, hw);
  }
  std::cout << fmt::format(
      "\nsegments: precision {:.3f}  recall {:.3f}  F1 {:.3f}  median latency {:.3f} s  ({} sessions, "
      "{:.0f} s replayed in {:.1f} s)\n",
      total.precision, total.recall, total.f1, total.median_latency, sessions, stream, wall);
  std::cout << fmt::format("early recognition: the provisional label is right at half-way through {} of {} true "
                           "segments ({:.3f})\n",
                           early.right, early.segments, early.rate());
}

void write_summary(const std::string& path, const recognizer::OnlineScore& total, const recognizer::EarlyScore& early,
                   size_t sessions) {
  nlohmann::ordered_json j;
  j["sessions"] = sessions;
  j["tp"] = total.tp;
  j["fp"] = total.fp;
  j["fn"] = total.fn;
  j["precision"] = total.precision;
  j["recall"] = total.recall;
  j["f1"] = total.f1;
  j["median_latency_s"] = total.median_latency;
  j["early_segments"] = early.segments;
  j["early_right"] = early.right;
  j["early_rate"] = early.rate();
  std::ofstream(path) << j.dump(2) << "\n";
}

void run_eval_online(const EvalOnlineArgs& a) {
  namespace fs = std::filesystem;
  const std::vector<std::string> files = session_files(a.sessions, "eval-online");
  PipelineConfig cfg = config_or_default(a.config);
  if (a.feature_rate > 0) cfg.live.feature_rate = a.feature_rate;
  if (a.threshold_scale > 0) cfg.recognizer.threshold_scale = a.threshold_scale;
  if (a.calibrate_by_subject && a.sweep.empty())
    throw BisectorError("--calibrate-by-subject needs the candidate scales as --sweep");
  if (!a.write_config.empty() && !a.calibrate_by_subject)
    throw BisectorError("--write-config writes the scale --calibrate-by-subject chooses: give both");
  const bool keep = !a.sweep.empty() || a.explain || a.calibrate_by_subject;
  recognizer::OnlineScore total;
  recognizer::EarlyScore early;
  std::ofstream events;
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    events.open(fs::path(a.out) / "events.jsonl");
  }
  double stream = 0, wall = 0;
  std::vector<recognizer::ReplayedSession> kept;
  for (size_t i = 0; i < files.size(); ++i) {
    SessionRun s = replay_session(a, cfg, files[i], keep);
    total.add(s.score);
    early.add(s.early);
    stream += s.result.counters.stream_seconds;
    wall += s.result.counters.wall_seconds;
    std::cout << fmt::format("[{}/{}] {}: {} events, {} true segments, TP {} FP {} FN {}, right at half-way {}/{}\n",
                             i + 1, files.size(), fs::path(files[i]).filename().string(), s.result.events.size(),
                             s.result.truth.size(), s.score.tp, s.score.fp, s.score.fn, s.early.right,
                             s.early.segments)
              << std::flush;
    print_session(s, a.verbose);
    if (events) write_events(events, files[i], s);
    if (keep)
      kept.push_back({files[i], s.result.subject, s.result.object, std::move(s.result.features),
                      s.result.truth});
  }
  total.finalise();
  print_totals(total, early, files.size(), stream, wall);
  if (a.explain) {
    recognizer::SetupCache setups(a.db, cfg);
    print_explanations(recognizer::explain(kept, setups));
  }
  if (a.calibrate_by_subject) {
    const recognizer::Calibration c = recognizer::calibrate_by_subject(kept, a.db, cfg, a.sweep);
    print_calibration(c, a.sweep);
    if (!a.write_config.empty()) write_calibrated_config(a.write_config, a.config, c);
  }
  if (!a.sweep.empty()) print_sweep(recognizer::sweep(kept, a.db, cfg, a.sweep, a.sweep_penalty, a.sweep_wait));
  if (!a.out.empty()) write_summary((fs::path(a.out) / "summary.json").string(), total, early, files.size());
}

}  // namespace

void register_eval_online(CLI::App& app) {
  auto a = std::make_shared<EvalOnlineArgs>();
  auto* cmd = app.add_subcommand(
      "eval-online",
      "Score the online recognizer on annotated sessions (e.g. `bisector synth --continuous`):\n"
      "each is replayed as fast as possible through the live pipeline; a detection is correct when\n"
      "it has the class of a true segment and IoU >= 0.5 with it. Prints segment precision, recall,\n"
      "F1 and detection latency (event time minus true segment end), per class and overall.");
  cmd->add_option("--db", a->db, "Interaction database")->required();
  cmd->add_option("sessions", a->sessions, "Annotated session files or folders of them")->required();
  cmd->add_option("--out", a->out, "Write summary.json and events.jsonl here");
  cmd->add_option("--config", a->config, "Pipeline config TOML");
  cmd->add_option("--feature-rate", a->feature_rate, "Feature frames per second");
  cmd->add_option("--threshold-scale", a->threshold_scale, "Multiply every class threshold");
  cmd->add_option("--object", a->object,
                  "Match against the clips of this object only (default: the session rig's object; "
                  "'*': every clip)");
  cmd->add_option("--sweep", a->sweep,
                  "Also score these threshold scales (e.g. --sweep 0.5 0.75 1 1.5): features are "
                  "computed once per session and the recognizer re-run on them, one table row each");
  cmd->add_option("--sweep-penalty", a->sweep_penalty,
                  "With --sweep: also these recognizer.stretch_penalty values (rows for every pair)");
  cmd->add_option("--sweep-wait", a->sweep_wait,
                  "With --sweep: also these recognizer.max_wait values, s (how long a match may wait "
                  "for a better overlapping one: latency against F1)");
  cmd->add_flag("-v,--verbose", a->verbose, "Print every event and true segment");
  cmd->add_flag("--calibrate-by-subject", a->calibrate_by_subject,
                "Per-lab threshold calibration, scored on held-out subjects: for each subject (the "
                "sessions' metadata), the --sweep scale with the best F1 on the other subjects' "
                "sessions is applied to its own; prints the chosen scales and the pooled held-out F1, "
                "then the scale with the best F1 over every subject");
  cmd->add_option("--write-config", a->write_config,
                  "With --calibrate-by-subject: write a pipeline config (the --config given, else the "
                  "bundled default; its comments dropped) with [recognizer] threshold_scale set to the scale with "
                  "the best F1 over every subject, for `bisector live --config`");
  cmd->add_flag("--explain", a->explain,
                "For every true segment, the best aligned distance of each class's templates over "
                "the stream's frames inside it (+-0.5 s), against the class threshold (why a "
                "segment was missed or confused)");
  cmd->callback([a] { run_eval_online(*a); });
}

}  // namespace bisector::apps
