// Batch indexing: sessions -> frames -> per-method frame features -> key-frames -> clips in
// the database, on every core; plus the same steps for one query segment or frame.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/methods.h>
#include <bisector/recognizer/retrieval.h>
#include <bisector/replay/session.h>

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace bisector::recognizer {

/// Runs fn(i) for i in [0, n) on `threads` threads (0 = all cores); fn must be thread-safe.
void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn);

/// FeatureEngines by (body, object): subjects and objects differ between sessions, and an
/// engine's construction samples the body and the mesh. Thread-safe.
class EngineCache {
 public:
  explicit EngineCache(PipelineConfig cfg) : cfg_(std::move(cfg)) {}
  /// Throws BisectorError if the rig's object mesh cannot be loaded.
  const pipeline::FeatureEngine& get(const RigConfig& rig);
  size_t size() const;

 private:
  PipelineConfig cfg_;
  mutable std::mutex mu_;
  std::map<std::string, std::unique_ptr<pipeline::FeatureEngine>> engines_;
};

struct IndexOptions {
  std::vector<std::string> methods = method_names();
  int threads = 0;  ///< 0 = all cores
  PipelineConfig config;
  /// Hz at which frames are given to the features; < 0: config.live.feature_rate (as the
  /// live recognizer sees them); 0: every assembled frame.
  double rate = -1.0;
  bool reindex = false;  ///< recompute sessions already in the database
};

/// Positions of the frames with time in [start, end], thinned to at most `rate` per second.
std::vector<int> select_frames(const std::vector<RigFrame>& frames, double start, double end,
                               double rate);

/// Every method's frames for `frames[pick[i]]` (the IBS feature computed once per frame when
/// a method needs it; `engine` may be null if none does). Result: [method][i].
std::vector<std::vector<MethodFrame>> compute_method_frames(
    const std::vector<const FeatureMethod*>& methods, const std::vector<RigFrame>& frames,
    const std::vector<int>& pick, const RigConfig& rig, const pipeline::FeatureEngine* engine,
    int threads);

/// One method's key-frames of a clip, as stored.
ClipKeyframes clip_keyframes(const FeatureMethod& method, const std::vector<MethodFrame>& mf,
                             const std::vector<RigFrame>& frames, const std::vector<int>& pick,
                             int64_t frame_begin);

/// The key-frame sequence of one stored clip under `method` (blobs decoded).
Result<Sequence> sequence_of(const FeatureMethod& method, const ClipRecord& clip);

struct IndexProgress {
  int sessions_done = 0, sessions_total = 0;
  int clips = 0;
  std::string path;    ///< the session just finished
  std::string status;  ///< "indexed", "skipped", "failed: ..."
};

struct IndexReport {
  int sessions = 0, indexed = 0, skipped = 0, failed = 0;
  int clips = 0;
  uint64_t frames = 0;  ///< frames whose features were computed
  double seconds = 0.0;
  std::vector<std::string> problems;  ///< one line per failed or damaged session
};

/// The frame rate a database's clips were indexed at (meta key "index.feature_rate"), if the
/// database records one (those indexed before it was recorded do not). Queries should give
/// their features the same rate.
Result<std::optional<double>> indexed_rate(Database& db);

/// Indexes session files into `db`: each labelled segment becomes a clip with key-frames for
/// every method; one transaction per session (an interrupted run resumes where it stopped);
/// sessions already indexed (same content hash) are skipped; a corrupt session is reported
/// and recorded as failed, and the batch goes on. The rate is recorded in the database on first
/// use; indexing at another rate into the same database throws BisectorError (clips indexed at
/// two rates would not be comparable).
IndexReport index_sessions(Database& db, const std::vector<std::string>& files,
                           const IndexOptions& opts,
                           const std::function<void(const IndexProgress&)>& progress = {});

/// A session's frames, assembled.
struct LoadedSession {
  replay::ReadSession read;
  std::vector<RigFrame> frames;
};
Result<LoadedSession> load_session(const std::string& path, const PipelineConfig& cfg);

/// The key-frame sequence of segment `segment` of a loaded session (segment < 0: the whole
/// session) under `method`, exactly as the index computes it.
Result<Sequence> query_sequence(const LoadedSession& s, int segment, const FeatureMethod& method,
                                EngineCache& engines, const IndexOptions& opts);

}  // namespace bisector::recognizer
