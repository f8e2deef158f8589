// `bisector eval --db DB --out DIR`: the paper's motion-retrieval evaluation (§5.4) for each
// feature method in the database: leave-one-out PR curves, AP per class, mAP, the plots.
#include <bisector/recognizer/eval.h>
#include <bisector/recognizer/indexer.h>
#include <bisector/viz/canvas.h>
#include <bisector/viz/plots.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "cli_common.h"
#include "commands.h"

namespace bisector::apps {
namespace {

struct EvalArgs {
  std::string db = "interactions.db";
  std::string out;
  std::string methods;
  int threads = 0;
  std::string config;
  std::string queries;  // another database whose clips are the queries
  std::string group;    // leave-one-group-out: subject, session
  bool same_object = false;  // rank only clips of the query's object
  bool no_plots = false;     // the summary alone (a bisector without Cairo cannot draw)
};

std::vector<recognizer::Sequence> sequences(const recognizer::FeatureMethod& method,
                                            const std::vector<recognizer::ClipRecord>& recs,
                                            int& empty) {
  std::vector<recognizer::Sequence> seqs;
  for (const auto& r : recs) {
    auto s = recognizer::sequence_of(method, r);
    if (!s.ok()) throw BisectorError(s.error());
    empty += s->frames == 0;
    seqs.push_back(std::move(s.value()));
  }
  return seqs;
}

recognizer::Database open_db(const std::string& path) {
  if (!recognizer::Database::is_server_target(path) && !std::filesystem::exists(path)) throw BisectorError(Error{"no such database", path, {}, {}});
  auto db = recognizer::Database::open(path);
  if (!db.ok()) throw BisectorError(db.error());
  return std::move(*db);
}

void print_result(const recognizer::MethodResult& res, double sep, int empty) {
  std::printf("%-11s %4d clips  mAP %.3f  top-1 %d/%d  (", res.method.c_str(), res.clips, res.map,
              res.top1, res.queries);
  for (const auto& c : res.classes)
    if (c.queries) std::printf(" %s %.3f %d/%d", c.label.c_str(), c.ap, c.top1, c.queries);
  std::printf(" )");
  if (sep > 0) std::printf("  inter/intra distance %.2f", sep);
  if (empty) std::printf("  [%d clips without key-frames]", empty);
  std::printf("\n");
}

void run_eval(const EvalArgs& a) {
  // The plots are part of eval's output: say so before the distances take their time.
  if (!a.no_plots)
    if (Status st = viz::drawing_available(); !st.ok())
      throw BisectorError(st.error().message + " (--no-plots writes the summary alone)");
  const PipelineConfig cfg = config_or_default(a.config);
  if (!a.queries.empty() && !a.group.empty())
    throw BisectorError("--queries and --group go separately: queries from another database are never "
                        "in the ranked one");
  auto db = open_db(a.db);
  std::optional<recognizer::Database> qdb;
  if (!a.queries.empty()) qdb.emplace(open_db(a.queries));
  std::vector<std::string> methods;
  if (a.methods.empty()) {
    auto info = (qdb ? *qdb : db).info();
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
    auto recs = db.clip_records(name);
    if (!recs.ok()) throw BisectorError(recs.error());
    int empty = 0;
    const auto seqs = sequences(*method, *recs, empty);
    std::vector<std::string> labels;
    for (const auto& r : *recs) labels.push_back(r.label);
    if (qdb) {
      // Cross-domain: every query clip ranked against the whole database.
      auto qrecs = qdb->clip_records(name);
      if (!qrecs.ok()) throw BisectorError(qrecs.error());
      if (qrecs->empty()) throw BisectorError(Error{"no clips of method " + name, a.queries, {}, {}});
      const auto qseqs = sequences(*method, *qrecs, empty);
      std::vector<std::string> qlabels;
      for (const auto& r : *qrecs) qlabels.push_back(r.label);
      const auto d = recognizer::cross_distance_matrix(*method, qseqs, seqs, cfg.dtw.window_fraction,
                                                       a.threads);
      std::vector<std::string> qobjects;
      for (const auto& r : *qrecs) qobjects.push_back(r.object);
      auto res = recognizer::evaluate_retrieval(name, d, qlabels, labels, [&](size_t q, size_t j) {
        return a.same_object && qobjects[q] != (*recs)[j].object;
      });
      print_result(res, 0.0, empty);
      results.push_back(std::move(res));
      continue;
    }
    const auto d = recognizer::distance_matrix(*method, seqs, cfg.dtw.window_fraction, a.threads);
    std::vector<std::string> groups;
    if (!a.group.empty()) {
      auto g = recognizer::clip_groups(*recs, a.group);
      if (!g) throw BisectorError(g.error());
      groups = std::move(*g);
    }
    auto res = a.same_object
                   ? recognizer::evaluate_retrieval(name, d, labels, labels,
                                                    [&](size_t q, size_t j) {
                                                      return q == j || (*recs)[q].object != (*recs)[j].object ||
                                                             (!groups.empty() && groups[q] == groups[j]);
                                                    })
               : groups.empty() ? recognizer::evaluate_distances(name, d, labels)
                                : recognizer::evaluate_distances_grouped(name, d, labels, groups);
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
    print_result(res, sep, empty);
    const std::string png = a.out + "/matrix-" + name + ".png";
    const std::string title = fmt::format("{} (mAP {:.3f})", name, res.map);
    if (!a.no_plots)
      if (auto st = viz::write_matrix_plot(png, title, d, labels); !st.ok())
        throw BisectorError(st.error());
    results.push_back(std::move(res));
  }
  if (!a.no_plots)
    if (auto st = viz::write_pr_plot(a.out + "/pr.png", results); !st.ok())
      throw BisectorError(st.error());
  const std::string scope = a.same_object ? " Only clips of the query's object are ranked (--same-object)." : "";
  const std::string note =
      (!a.queries.empty()
          ? "Queries: every clip of " + a.queries + " of pick_up, put_down, hold and step_over, "
                "ranked against every clip of " + a.db + " (\"other\" clips are distractors)."
          : "Database: " + a.db +
                (a.group.empty() ? ". Leave-one-out" : ". Leave-one-" + a.group + "-out (a query never sees a clip of its own " + a.group + ")") +
                " over every clip of pick_up, put_down, hold and step_over; \"other\" clips are distractors.") +
      scope;
  if (auto st = recognizer::write_eval_summary(a.out, results, note); !st.ok())
    throw BisectorError(st.error());
  std::printf("wrote %s/{summary.md,summary.json%s}\n", a.out.c_str(),
              a.no_plots ? "" : ",pr.png,matrix-*.png");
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
  cmd->add_option("--queries", a->queries,
                  "Cross-domain retrieval: the clips of this database (e.g. real captures) are the "
                  "queries, ranked against every clip of --db (e.g. the synthetic dataset)");
  cmd->add_option("--group", a->group,
                  "Leave-one-group-out instead of leave-one-out: 'subject' (a query never sees a "
                  "clip of its own subject, from the session files' metadata) or 'session'");
  cmd->add_flag("--same-object", a->same_object,
                "Rank only the clips of the query's object, as the live recognizer matches only the "
                "templates of the rig's object (with --queries: the query's object in its database)");
  cmd->add_flag("--no-plots", a->no_plots,
                "Write summary.md and summary.json only, no PNG plots (a bisector built without "
                "Cairo can do no more)");
  cmd->callback([a] { run_eval(*a); });
}

}  // namespace bisector::apps
