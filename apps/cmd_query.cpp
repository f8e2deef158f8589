// `bisector query`: the k database clips nearest to a session segment by DTW over key-frames
// (§4.2), or, with --frame, single-frame retrieval (§5.3).
#include <bisector/recognizer/query.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli_common.h"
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

void run_query(const QueryArgs& a) {
  recognizer::QueryOptions o;
  o.db = a.db;
  o.session = a.session;
  o.frame = a.frame;
  o.segment = a.segment;
  o.k = a.k;
  o.method = a.method;
  o.config = config_or_default(a.config);
  o.threads = a.threads;
  o.brute_force = a.brute_force;
  o.rate = a.rate;
  const recognizer::QueryResult q = recognizer::run_query(o);
  if (a.json) {
    nlohmann::ordered_json j;
    j["query"] = q.query;
    j["method"] = q.method;
    j["mode"] = q.mode;
    j["candidates"] = q.candidates;
    j["dtw_evaluations"] = q.dtw_evaluations;
    j["results"] = nlohmann::ordered_json::array();
    for (const auto& h : q.hits) {
      nlohmann::ordered_json r;
      r["rank"] = h.rank;
      r["clip"] = h.clip;
      r["class"] = h.label;
      r["object"] = h.object;
      r["distance"] = h.distance;
      r["session"] = h.session;
      r["segment"] = h.segment;
      if (h.keyframe >= 0) {
        r["keyframe"] = h.keyframe;
        r["keyframe_time"] = h.keyframe_time;
      }
      j["results"].push_back(std::move(r));
    }
    std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
    return;
  }
  const bool frame_mode = q.mode == "frame";
  std::printf("query: %s; method %s; %zu clips", q.query.c_str(), q.method.c_str(), q.candidates);
  if (!frame_mode) std::printf(", %zu DTWs evaluated", q.dtw_evaluations);
  std::printf("\n%4s  %6s  %-12s  %-12s  %12s  %s\n", "rank", "clip", "class", "object", "distance",
              frame_mode ? "key-frame  source" : "source");
  for (const auto& h : q.hits) {
    const std::string src = std::filesystem::path(h.session).filename().string() +
                            (h.segment >= 0 ? "#" + std::to_string(h.segment) : "");
    std::printf("%4zu  %6lld  %-12s  %-12s  %12.6g  ", h.rank, static_cast<long long>(h.clip),
                h.label.c_str(), h.object.c_str(), h.distance);
    if (h.keyframe >= 0) std::printf("%9d  ", h.keyframe);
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
