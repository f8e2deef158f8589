// `bisector query`: the k database clips nearest to a session segment by DTW over key-frames
// (§4.2), or, with --frame, single-frame retrieval (§5.3).
#include <bisector/recognizer/query.h>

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
    std::printf(
        "{\"query\": %s, \"method\": %s, \"mode\": \"%s\", \"candidates\": %zu, "
        "\"dtw_evaluations\": %zu, \"results\": [",
        json_str(q.query).c_str(), json_str(q.method).c_str(), q.mode.c_str(), q.candidates,
        q.dtw_evaluations);
    for (const auto& h : q.hits) {
      std::printf(
          "%s{\"rank\": %zu, \"clip\": %lld, \"class\": %s, \"object\": %s, "
          "\"distance\": %.9g, \"session\": %s, \"segment\": %d",
          h.rank > 1 ? ", " : "", h.rank, static_cast<long long>(h.clip), json_str(h.label).c_str(),
          json_str(h.object).c_str(), h.distance, json_str(h.session).c_str(), h.segment);
      if (h.keyframe >= 0)
        std::printf(", \"keyframe\": %d, \"keyframe_time\": %.4f", h.keyframe, h.keyframe_time);
      std::printf("}");
    }
    std::printf("]}\n");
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
