// `bisector eval-online`: the online recognizer scored over annotated continuous sessions.
#include "commands.h"

#include <bisector/recognizer/online_run.h>
#include <bisector/recognizer/online_sinks.h>

#include <fmt/format.h>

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
};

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
  cmd->callback([a] {
    namespace fs = std::filesystem;
    std::vector<std::string> files;
    for (const auto& s : a->sessions) {
      if (fs::is_directory(s)) {
        for (const auto& e : fs::directory_iterator(s))
          if (e.path().extension() == ".bsn") files.push_back(e.path().string());
      } else {
        files.push_back(s);
      }
    }
    std::sort(files.begin(), files.end());
    PipelineConfig cfg = default_pipeline_config();
    if (!a->config.empty()) {
      auto c = load_pipeline_config(a->config);
      if (!c) throw BisectorError(c.error());
      cfg = *c;
    }
    if (a->feature_rate > 0) cfg.live.feature_rate = a->feature_rate;
    if (a->threshold_scale > 0) cfg.recognizer.threshold_scale = a->threshold_scale;
    recognizer::OnlineScore total;
    std::ofstream events;
    if (!a->out.empty()) {
      fs::create_directories(a->out);
      events.open(fs::path(a->out) / "events.jsonl");
    }
    double stream = 0, wall = 0;
    for (size_t i = 0; i < files.size(); ++i) {
      recognizer::OnlineRunOptions o;
      o.source = "replay:" + files[i] + "?factor=0";
      o.db_path = a->db;
      o.cfg = cfg;
      o.console = false;
      o.log_to_db = false;
      auto r = recognizer::run_online(o);
      auto s = recognizer::score_events(r.events, r.truth);
      total.add(s);
      stream += r.counters.stream_seconds;
      wall += r.counters.wall_seconds;
      std::cout << fmt::format("[{}/{}] {}: {} events, {} true segments, TP {} FP {} FN {}\n", i + 1,
                               files.size(), fs::path(files[i]).filename().string(), r.events.size(),
                               r.truth.size(), s.tp, s.fp, s.fn)
                << std::flush;
      if (events)
        for (const auto& e : r.events)
          events << "{\"session\":\"" << files[i] << "\",\"event\":" << recognizer::event_json(e) << "}\n";
    }
    total.finalise();
    std::cout << fmt::format("\n{:<10} {:>4} {:>4} {:>4}\n", "class", "TP", "FP", "FN");
    for (const auto& [k, v] : total.per_class) std::cout << fmt::format("{:<10} {:>4} {:>4} {:>4}\n", k, v.tp, v.fp, v.fn);
    std::cout << fmt::format(
        "\nsegments: precision {:.3f}  recall {:.3f}  F1 {:.3f}  median latency {:.3f} s  ({} sessions, "
        "{:.0f} s replayed in {:.1f} s)\n",
        total.precision, total.recall, total.f1, total.median_latency, files.size(), stream, wall);
    if (!a->out.empty()) {
      std::ofstream j(fs::path(a->out) / "summary.json");
      j << fmt::format(
          "{{\"sessions\":{},\"tp\":{},\"fp\":{},\"fn\":{},\"precision\":{:.4f},\"recall\":{:.4f},\"f1\":{:.4f},"
          "\"median_latency_s\":{:.4f}}}\n",
          files.size(), total.tp, total.fp, total.fn, total.precision, total.recall, total.f1, total.median_latency);
    }
  });
}

}  // namespace bisector::apps
