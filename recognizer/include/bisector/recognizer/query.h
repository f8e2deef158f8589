// One retrieval query as `bisector query` runs it: open the database, compute the query's
// key-frames (a session segment) or its feature (one frame), and rank the clips. Shared by
// the command line and the Python module, so both give the same answer.
#pragma once

#include <bisector/pipeline_config.h>
#include <bisector/recognizer/methods.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bisector::recognizer {

struct QueryOptions {
  std::string db = "interactions.db";
  std::string session;  ///< query by motion: a session file; exactly one of session / frame
  std::string frame;    ///< query by one frame: "FILE:N" (assembled frame N)
  int segment = -2;  ///< -2: the first labelled segment if any, else the whole session; -1: whole
  int k = 10;        ///< clips to return (0 = all, for frame queries)
  std::string method = std::string(kDefaultMethod);
  PipelineConfig config;  ///< must match the one the database was indexed with
  int threads = 0;        ///< for the query's features (0 = all cores)
  bool brute_force = false;
  double rate = -1.0;  ///< < 0: the rate the database was indexed at (else the config's)
};

struct QueryHit {
  size_t rank = 0;  ///< 1-based
  int64_t clip = 0;
  std::string label, object, session;
  int segment = -1;
  double distance = 0.0;
  int keyframe = -1;           ///< frame queries: the clip's most similar key-frame
  double keyframe_time = 0.0;  ///< s, its time
};

struct QueryResult {
  std::string query;  ///< "FILE segment 0 (pick_up), 7 key-frames" / "FILE frame 12"
  std::string method;
  std::string mode;  ///< "motion" or "frame"
  size_t candidates = 0;
  size_t dtw_evaluations = 0;
  std::vector<QueryHit> hits;
};

/// Runs the query. Throws BisectorError with the message the command line prints (no such
/// database, no clips of the method, bad FILE:N, frame out of range, no valid feature...).
QueryResult run_query(const QueryOptions& opts);

}  // namespace bisector::recognizer
