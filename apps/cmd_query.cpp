// `bisector query`: the k database clips nearest to a session segment by DTW over key-frames
// (§4.2), or, with --frame, single-frame retrieval (§5.3).
#include <bisector/recognizer/indexer.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"

namespace bisector::apps {
namespace {

struct QueryArgs {
  std::string db = "interactions.db";
  std::string session;
  std::string frame;
  int segment = -2;  // -2: the first labelled segment if any, else the whole session
  int k = 10;
  std::string method = std::string(recognizer::kDefaultMethod);
  bool json = false;
  std::string config;
  int threads = 0;
  bool brute_force = false;
  double rate = -1.0;  // < 0: the rate the database was indexed at (else the config's)
};

std::string json_str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\')
      o += '\\', o += c;
    else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else
      o += c;
  }
  return o + "\"";
}

void run_query(const QueryArgs& a) {
  if (a.session.empty() == a.frame.empty())
    throw BisectorError("give exactly one of --session FILE or --frame FILE:N");
  PipelineConfig cfg = default_pipeline_config();
  if (!a.config.empty()) {
    auto c = load_pipeline_config(a.config);
    if (!c.ok()) throw BisectorError(c.error());
    cfg = *c;
  }
  const auto method = recognizer::make_method(a.method, cfg);
  if (!std::filesystem::exists(a.db)) throw BisectorError(Error{"no such database", a.db, {}, {}});
  auto db = recognizer::Database::open(a.db);
  if (!db.ok()) throw BisectorError(db.error());
  auto recs = db->clip_records(method->name());
  if (!recs.ok()) throw BisectorError(recs.error());
  if (recs->empty())
    throw BisectorError(
        Error{"the database has no clips of method " + method->name(), a.db, {}, {}});
  std::vector<recognizer::Sequence> seqs;
  for (const auto& r : *recs) {
    auto s = recognizer::sequence_of(*method, r);
    if (!s.ok()) throw BisectorError(s.error());
    seqs.push_back(std::move(s.value()));
  }
  recognizer::IndexOptions opts;
  opts.config = cfg;
  opts.threads = a.threads;
  opts.rate = a.rate;
  if (opts.rate < 0) {
    auto stored = recognizer::indexed_rate(*db);
    if (!stored.ok()) throw BisectorError(stored.error());
    if (stored->has_value()) opts.rate = **stored;
  }
  recognizer::EngineCache engines(cfg);

  struct Row {
    size_t clip;
    double distance;
    int keyframe = -1;
  };
  std::vector<Row> rows;
  std::string query_desc;
  recognizer::SearchStats st;
  if (!a.session.empty()) {
    auto s = recognizer::load_session(a.session, cfg);
    if (!s.ok()) throw BisectorError(s.error());
    int seg = a.segment;
    if (seg == -2) seg = s->read.session.annotations.empty() ? -1 : 0;
    auto q = recognizer::query_sequence(*s, seg, *method, engines, opts);
    if (!q.ok()) throw BisectorError(q.error());
    const auto nn =
        a.brute_force
            ? recognizer::knn_brute_force(*method, *q, seqs, a.k, cfg.dtw.window_fraction, &st)
            : recognizer::knn_pruned(*method, *q, seqs, a.k, cfg.dtw.window_fraction, &st);
    for (const auto& n : nn) rows.push_back({n.index, n.distance});
    query_desc = a.session +
                 (seg >= 0 ? " segment " + std::to_string(seg) + " (" +
                                 s->read.session.annotations[seg].label + ")"
                           : " (whole session)") +
                 ", " + std::to_string(q->frames) + " key-frames";
  } else {
    const auto colon = a.frame.rfind(':');
    if (colon == std::string::npos) throw BisectorError("--frame wants FILE:N (N = frame index)");
    const std::string file = a.frame.substr(0, colon);
    long n = -1;
    try {
      n = std::stol(a.frame.substr(colon + 1));
    } catch (const std::exception&) {
    }
    auto s = recognizer::load_session(file, cfg);
    if (!s.ok()) throw BisectorError(s.error());
    if (n < 0 || n >= static_cast<long>(s->frames.size()))
      throw BisectorError(Error{"frame " + a.frame.substr(colon + 1) + " is not in 0.." +
                                    std::to_string(static_cast<long>(s->frames.size()) - 1),
                                file,
                                {},
                                {}});
    const auto mf = recognizer::compute_method_frames(
        {method.get()}, s->frames, {static_cast<int>(n)}, s->read.session.rig,
        method->uses_ibs() ? &engines.get(s->read.session.rig) : nullptr, 1);
    if (!mf[0][0].valid)
      throw BisectorError(Error{"frame " + std::to_string(n) + " has no valid " + method->name() +
                                    " feature" +
                                    (mf[0][0].ibs ? ": " + mf[0][0].ibs->invalid_reason : ""),
                                file,
                                {},
                                {}});
    for (const auto& m : recognizer::frame_retrieval(*method, mf[0][0].flat.data(), seqs, a.k))
      rows.push_back({m.index, m.distance, m.keyframe});
    query_desc = file + " frame " + std::to_string(n);
  }
  if (a.json) {
    std::printf(
        "{\"query\": %s, \"method\": %s, \"mode\": \"%s\", \"candidates\": %zu, "
        "\"dtw_evaluations\": %zu, \"results\": [",
        json_str(query_desc).c_str(), json_str(method->name()).c_str(),
        a.session.empty() ? "frame" : "motion", seqs.size(), st.dtw_started);
    for (size_t i = 0; i < rows.size(); ++i) {
      const auto& r = (*recs)[rows[i].clip];
      std::printf(
          "%s{\"rank\": %zu, \"clip\": %lld, \"class\": %s, \"object\": %s, "
          "\"distance\": %.9g, \"session\": %s, \"segment\": %d",
          i ? ", " : "", i + 1, static_cast<long long>(r.id), json_str(r.label).c_str(),
          json_str(r.object).c_str(), rows[i].distance, json_str(r.session_path).c_str(),
          r.segment);
      if (rows[i].keyframe >= 0) {
        const auto& k = r.keyframes[0];
        std::printf(
            ", \"keyframe\": %d, \"keyframe_time\": %.4f", rows[i].keyframe,
            rows[i].keyframe < static_cast<int>(k.times.size()) ? k.times[rows[i].keyframe] : 0.0);
      }
      std::printf("}");
    }
    std::printf("]}\n");
    return;
  }
  std::printf("query: %s; method %s; %zu clips", query_desc.c_str(), method->name().c_str(),
              seqs.size());
  if (!a.session.empty()) std::printf(", %zu DTWs evaluated", st.dtw_started);
  std::printf("\n%4s  %6s  %-12s  %-12s  %12s  %s\n", "rank", "clip", "class", "object", "distance",
              a.session.empty() ? "key-frame  source" : "source");
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = (*recs)[rows[i].clip];
    const std::string src = std::filesystem::path(r.session_path).filename().string() +
                            (r.segment >= 0 ? "#" + std::to_string(r.segment) : "");
    std::printf("%4zu  %6lld  %-12s  %-12s  %12.6g  ", i + 1, static_cast<long long>(r.id),
                r.label.c_str(), r.object.c_str(), rows[i].distance);
    if (rows[i].keyframe >= 0) std::printf("%9d  ", rows[i].keyframe);
    std::printf("%s\n", src.c_str());
  }
}

}  // namespace

void register_query(CLI::App& app) {
  auto a = std::make_shared<QueryArgs>();
  auto* cmd = app.add_subcommand(
      "query",
      "Retrieve the database clips most similar to a motion (DTW over key-frames, paper §4.2) "
      "or to a single frame (each clip's most similar key-frame, §5.3).");
  cmd->add_option("--db", a->db, "The interaction database (from `bisector index`)")
      ->capture_default_str();
  cmd->add_option("--session", a->session, "Query by motion: a session file (.bsn)");
  cmd->add_option("--segment", a->segment,
                  "Which labelled segment of --session is the query (0-based; -1 = the whole "
                  "session; default: the first segment, or the whole session if it has none)");
  cmd->add_option("--frame", a->frame,
                  "Query by one frame instead: FILE:N, frame N (0-based, assembled frames) of a "
                  "session file");
  cmd->add_option("-k", a->k, "How many clips to list (0 = all, for --frame)")
      ->capture_default_str();
  cmd->add_option("--method", a->method,
                  "Feature method: multi_pfh (ours), multi, pfh, pos, rela_coor, rela_dis, "
                  "rela_trans; the database must have been indexed with it")
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "Print JSON instead of a table");
  cmd->add_option("--config", a->config,
                  "Pipeline config TOML (default: config/pipeline/default.toml); must match the "
                  "one the database was indexed with");
  cmd->add_option("--threads", a->threads, "Threads for the query's features (0 = all cores)");
  cmd->add_option("--rate", a->rate,
                  "Frames per second given to the query's features (default: the rate the "
                  "database was indexed at, as `bisector index --rate` recorded it; for older "
                  "databases the config's live.feature_rate; 0 = every frame)");
  cmd->add_flag("--brute-force", a->brute_force,
                "Run every DTW instead of the pruned search (same answer; for comparison)");
  cmd->callback([a] { run_query(*a); });
}

}  // namespace bisector::apps
