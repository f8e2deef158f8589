// `bisector eval --db DB --out DIR`: the paper's motion-retrieval evaluation (§5.4) for each
// feature method in the database: leave-one-out PR curves, AP per class, mAP, the plots.
#include <bisector/recognizer/eval.h>
#include <bisector/recognizer/indexer.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.h"

namespace bisector::apps {
namespace {

struct EvalArgs {
  std::string db = "interactions.db";
  std::string out;
  std::string methods;
  int threads = 0;
  std::string config;
};

void run_eval(const EvalArgs& a) {
  PipelineConfig cfg = default_pipeline_config();
  if (!a.config.empty()) {
    auto c = load_pipeline_config(a.config);
    if (!c.ok()) throw BisectorError(c.error());
    cfg = *c;
  }
  if (!std::filesystem::exists(a.db)) throw BisectorError(Error{"no such database", a.db, {}, {}});
  auto db = recognizer::Database::open(a.db);
  if (!db.ok()) throw BisectorError(db.error());
  std::vector<std::string> methods;
  if (a.methods.empty()) {
    auto info = db->info();
    if (!info.ok()) throw BisectorError(info.error());
    for (const auto& m : recognizer::method_names())
      if (info->clips.count(m)) methods.push_back(m);
  } else {
    methods = recognizer::parse_method_list(a.methods);
  }
  if (methods.empty()) throw BisectorError(Error{"the database has no clips", a.db, {}, {}});
  std::filesystem::create_directories(a.out);
  std::vector<recognizer::MethodResult> results;
  for (const auto& name : methods) {
    const auto method = recognizer::make_method(name, cfg);
    auto recs = db->clip_records(name);
    if (!recs.ok()) throw BisectorError(recs.error());
    std::vector<recognizer::Sequence> seqs;
    std::vector<std::string> labels;
    int empty = 0;
    for (const auto& r : *recs) {
      auto s = recognizer::sequence_of(*method, r);
      if (!s.ok()) throw BisectorError(s.error());
      empty += s->frames == 0;
      seqs.push_back(std::move(s.value()));
      labels.push_back(r.label);
    }
    const auto d = recognizer::distance_matrix(*method, seqs, cfg.dtw.window_fraction, a.threads);
    auto res = recognizer::evaluate_distances(name, d, labels);
    // Separation: mean distance between clips of different classes over the mean within a
    // class (the four classes only); > 1 means classes are apart.
    double intra = 0, inter = 0;
    long ni = 0, ne = 0;
    for (size_t i = 0; i < labels.size(); ++i)
      for (size_t j = i + 1; j < labels.size(); ++j) {
        const auto ci = recognizer::eval_class(labels[i]), cj = recognizer::eval_class(labels[j]);
        if (ci == "other" || cj == "other" || !std::isfinite(d[i][j])) continue;
        (ci == cj ? intra : inter) += d[i][j];
        ++(ci == cj ? ni : ne);
      }
    const double sep = ni && ne && intra > 0 ? (inter / ne) / (intra / ni) : 0.0;
    std::printf("%-11s %4d clips  mAP %.3f  (", name.c_str(), res.clips, res.map);
    for (const auto& c : res.classes) std::printf(" %s %.3f", c.label.c_str(), c.ap);
    std::printf(" )  inter/intra distance %.2f", sep);
    if (empty) std::printf("  [%d clips without key-frames]", empty);
    std::printf("\n");
    const std::string png = a.out + "/matrix-" + name + ".png";
    if (auto st = recognizer::write_matrix_plot(
            png, fmt::format("{} (mAP {:.3f})", name, res.map), d, labels);
        !st.ok())
      throw BisectorError(st.error());
    results.push_back(std::move(res));
  }
  if (auto st = recognizer::write_pr_plot(a.out + "/pr.png", results); !st.ok())
    throw BisectorError(st.error());
  const std::string note = "Database: " + a.db +
                           ". Leave-one-out over every clip of pick_up, "
                           "put_down, hold and step_over; \"other\" clips are distractors.";
  if (auto st = recognizer::write_eval_summary(a.out, results, note); !st.ok())
    throw BisectorError(st.error());
  std::printf("wrote %s/{summary.md,summary.json,pr.png,matrix-*.png}\n", a.out.c_str());
}

}  // namespace

void register_eval(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand(
      "eval",
      "Reproduce the paper's motion-retrieval evaluation (§5.4) on an indexed database: "
      "leave-one-out retrieval of every pick_up, put_down, hold and step_over clip (\"other\" "
      "clips are distractors), per class the averaged precision-recall curve and average "
      "precision, and the mean (mAP), for each feature method. Writes summary.md, "
      "summary.json, pr.png (Fig. 14) and matrix-<method>.png (Fig. 13).");
  cmd->add_option("--db", a->db, "The interaction database")->capture_default_str();
  cmd->add_option("--out", a->out, "Directory for the summary and the plots")->required();
  cmd->add_option("--methods", a->methods,
                  "Comma-separated methods to evaluate (default: every method in the database)");
  cmd->add_option("--threads", a->threads, "Threads for the distance matrices (0 = all cores)");
  cmd->add_option("--config", a->config, "Pipeline config TOML (dtw.window_fraction is used)");
  cmd->callback([a] { run_eval(*a); });
}

}  // namespace bisector::apps
