// The interaction database: indexed clips (key-frames per feature method), the sessions they
// came from, the live pipeline's interaction log, and per-class thresholds. Either an SQLite
// file (the embedded default: WAL mode, one writer and any number of readers in other
// processes) or a PostgreSQL server (a postgresql:// URI: any number of writers). The logic is
// database.cpp, once for both; the engines' adapters are sql_sqlite.cpp and sql_postgres.cpp.
// This header speaks std types only.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/result.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::recognizer {

inline constexpr int kSchemaVersion = 3;

/// The meta table's keys, named once (the database's own schema_version aside).
namespace meta_key {
/// Hz at which `bisector index` gave frames to the features (one rate per database).
inline constexpr const char* kIndexRate = "index.feature_rate";
/// Per-class threshold "threshold.<class>"; of one object's clips "threshold@<object>.<class>".
inline constexpr const char* kThresholdPrefix = "threshold.";
inline constexpr const char* kObjectThresholdPrefix = "threshold@";
/// How many clips the stored thresholds were made from: "thresholds.clip_count", or
/// "thresholds.<object>.clip_count" for one object's (recomputed when the count changes).
std::string thresholds_made_from(const std::string& object);
/// The prefix of those counts (all of them: "thresholds.").
inline constexpr const char* kThresholdsMadeFromPrefix = "thresholds.";
/// A LogWriter spill file: the id of the last entry written on (log_writer.h).
inline constexpr const char* kSpillDrainedThrough = "spill.drained_through";
/// A part of a sharded index: its ShardSpec, "I/N" (shard.h; `db merge` checks and drops it).
inline constexpr const char* kShardSpec = "index.shard";
}  // namespace meta_key

/// One method's key-frames of a clip.
struct ClipKeyframes {
  std::string method;
  int method_version = 0;
  std::string method_params;
  std::vector<int> indices;   ///< key-frame positions in the clip's frames (frame_begin-relative)
  std::vector<double> times;  ///< s, their times
  std::vector<std::vector<uint8_t>> blobs;  ///< FeatureMethod::encode of each key-frame
  int frames = 0;                           ///< frames the selection looked at
  int skipped_invalid = 0;                  ///< of which had no valid feature
};

/// A labelled segment of a session (or a promoted logged interaction).
struct ClipRecord {
  int64_t id = 0;  ///< assigned by the database
  std::string label;
  std::string object;
  std::string session_path;
  std::string session_hash;
  int segment = -1;         ///< annotation index in the session (-1: promoted from the log)
  int64_t frame_begin = 0;  ///< assembled-frame range [begin, end) in the session
  int64_t frame_end = 0;
  double start = 0.0, end = 0.0;         ///< s
  std::vector<ClipKeyframes> keyframes;  ///< per method (one entry when read per method)
};

/// A clip as the live recognizer needs it: the multi_pfh (or multi, pfh) key-frames decoded.
struct Clip {
  int64_t id = 0;
  std::string label;
  std::string object;
  double start = 0.0, end = 0.0;
  std::vector<double> keyframe_times;
  std::vector<pipeline::FrameFeature> keyframes;
};

/// A session as the index saw it.
struct SessionRecord {
  std::string hash;
  std::string path;
  std::string status;  ///< "indexed" or "failed"
  std::string error;   ///< why it failed, or the salvage note of a damaged file
  int clips = 0;
};

/// An interaction recognised by the live pipeline.
struct LoggedInteraction {
  int64_t id = 0;
  std::string label;
  double start = 0.0, end = 0.0;  ///< s, host time
  double score = 0.0;             ///< DTW distance to the best clip
  std::optional<int64_t> best_clip;
  std::string source;  ///< e.g. "replay:FILE", "polhemus-usb"
  int64_t frame_begin = 0, frame_end = 0;
  std::string method = "multi_pfh";
  std::vector<pipeline::FrameFeature> keyframes;
  double created_at = 0.0;  ///< unix seconds (filled by the database)
  std::optional<int64_t> promoted_clip;
  /// Unix seconds it was rejected at (Database::reject_logged); a rejected entry stays in the
  /// log, it is never promoted.
  std::optional<double> rejected_at;
  std::string reject_reason;  ///< why, as the reviewer gave it (may be empty)
  /// Unique per interaction (empty: the database makes one). A writer that sets it before the
  /// first attempt may retry freely: logging a key already stored returns the stored id.
  std::string key;
};

/// Where a logged interaction stands: neither promoted nor rejected yet, or one of the two
/// (each final: a promoted entry cannot be rejected, nor a rejected one promoted).
enum class LogState { logged, promoted, rejected };
LogState log_state(const LoggedInteraction& e);
/// "logged", "promoted", "rejected".
const char* to_string(LogState s);
/// The inverse of to_string; nullopt for any other name.
std::optional<LogState> parse_log_state(std::string_view name);

/// What Database::copy_from moved.
struct CopyReport {
  int sessions = 0, clips = 0, log_entries = 0, meta = 0;
};

/// One feature method's key-frames over the whole database.
struct MethodSummary {
  int clips = 0;
  int64_t keyframes = 0;
  int min_keyframes = 0, max_keyframes = 0;
  int64_t frames = 0;               ///< frames the key-frame selections looked at
  double seconds = 0.0;             ///< summed durations (end - start) of those clips
  std::vector<int> versions;        ///< distinct method versions stored
  std::vector<std::string> params;  ///< distinct parameter strings stored
  /// Hz at which `bisector index` gave frames to the method (meta_key::kIndexRate, one rate
  /// for every method of a database; 0 = every frame); empty if not recorded.
  std::optional<double> feature_rate;
};

struct DatabaseInfo {
  int schema_version = 0;
  std::map<std::string, std::map<std::string, int>> clips;  ///< method -> label -> count
  int sessions_indexed = 0, sessions_failed = 0;
  int log_entries = 0;
  int log_promoted = 0, log_rejected = 0;  ///< of the log entries (the rest: logged)
  std::map<std::string, double> thresholds;  ///< label -> value, for all clips
  int clip_count = 0;                        ///< clips, each once whatever its methods
  std::map<std::string, std::map<std::string, int>> clips_by_object;  ///< label -> object -> count
  std::map<std::string, MethodSummary> methods;
  /// object -> label -> value, for the thresholds of one object's clips
  std::map<std::string, std::map<std::string, double>> object_thresholds;
  /// The other meta entries (what the thresholds were made from, ...), schema_version aside.
  std::map<std::string, std::string> meta;
};

/// Opens or creates a database, migrating older schemas. All member functions report
/// failures as Errors naming the file (or the URI, its password left out); none throws. One
/// Database per thread (connections are not shared); several processes may open the same one.
/// Write transactions that conflict with another writer's are retried a bounded number of
/// times; a PostgreSQL connection found broken is re-established on the next call.
class Database {
 public:
  /// `target`: a file path (SQLite, created if missing), or a "postgresql://..." /
  /// "postgres://..." URI (libpq's syntax: user, host, port, dbname, sslmode=...; what it
  /// leaves out comes from the PG* environment variables, the password from ~/.pgpass or
  /// PGPASSFILE). The server's database must exist; the schema is created in it.
  static Result<Database> open(const std::string& target);
  /// Whether `target` names a server (a postgresql:// or postgres:// URI) rather than a file.
  static bool is_server_target(const std::string& target);
  /// Opens an existing database without writing to it (no migration, journal mode left
  /// alone): for describing a file. A database without bisector's schema, or with an
  /// older or newer one, is an Error naming it.
  static Result<Database> open_read_only(const std::string& target);
  Database(Database&&) noexcept;
  Database& operator=(Database&&) noexcept;
  ~Database();

  /// The file path, or the URI without its password.
  const std::string& path() const;
  int schema_version() const;
  /// True for a PostgreSQL server, false for an SQLite file.
  bool is_server() const;
  /// "SQLite" or "PostgreSQL".
  std::string engine() const;
  /// "ok", or SQLite's integrity_check report.
  Result<std::string> integrity_check();

  // --- sessions and clips (the index) ---
  Result<std::optional<SessionRecord>> session(const std::string& hash);
  /// Stores a session and all its clips in one transaction (all or nothing); replaces an
  /// earlier record of the same hash (a failed one, or a session re-indexed with new methods).
  Result<std::vector<int64_t>> add_session(const SessionRecord& session,
                                           const std::vector<ClipRecord>& clips);
  /// Records a session that could not be indexed (no clips).
  Status record_failed_session(const std::string& hash, const std::string& path,
                               const std::string& error);
  /// Every session record (indexed and failed), ordered by path, then hash.
  Result<std::vector<SessionRecord>> sessions();
  /// Every clip with key-frames of `method`, ordered by id; `keyframes` holds that method only.
  Result<std::vector<ClipRecord>> clip_records(const std::string& method);
  /// Every clip with the key-frames of all its methods (ordered by method name), ordered by id.
  Result<std::vector<ClipRecord>> all_clip_records();
  /// Every clip of an IBS method ("multi_pfh" default), key-frames decoded.
  Result<std::vector<Clip>> clips_for_method(const std::string& method = "multi_pfh");
  /// Adds one clip (with its key-frames) outside any session; returns its id.
  Result<int64_t> add_clip(const ClipRecord& clip);

  // --- thresholds (meta table, key "threshold.<class>"; for one object's clips
  // "threshold@<object>.<class>") ---
  Status set_class_threshold(const std::string& label, double value, const std::string& object = {});
  Result<std::optional<double>> class_threshold(const std::string& label, const std::string& object = {});
  Result<std::map<std::string, double>> class_thresholds(const std::string& object = {});

  // --- interaction log ---
  Result<int64_t> log_interaction(const LoggedInteraction& e);
  /// Newest first; at most `limit` entries (0 = all); only those in `state` if given.
  Result<std::vector<LoggedInteraction>> list_log(int limit = 0,
                                                  std::optional<LogState> state = {});
  /// Turns logged interaction `log_id` into a clip of class `label` (its key-frames as that
  /// method's clip); returns the new clip id. Promoting twice, or a rejected entry, is an error.
  Result<int64_t> promote(int64_t log_id, const std::string& label);
  /// Records that logged interaction `log_id` is not what it was recognised as: the entry
  /// stays (with the time and `reason`), it is only marked. An unknown id, or an entry already
  /// promoted or rejected, is an error naming the id.
  Status reject_logged(int64_t log_id, const std::string& reason = {});

  Result<DatabaseInfo> info();

  /// Copies everything of `src` (sessions, clips with their ids and every method's
  /// key-frames, the interaction log with its promotions and rejections, thresholds and meta) into this
  /// database, which must be empty; one transaction. Between the engines in either direction.
  Result<CopyReport> copy_from(Database& src);

  // --- meta (key/value) ---
  Status set_meta(const std::string& key, const std::string& value);
  Result<std::optional<std::string>> meta(const std::string& key);
  /// Every meta entry (thresholds, index rate, ...) except schema_version, ordered by key.
  Result<std::map<std::string, std::string>> all_meta();

  struct Impl;  ///< opaque: the connection and the logic's helpers (database.cpp)

 private:
  explicit Database(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// A fresh unique key for a logged interaction (128 random bits, hex).
std::string new_interaction_key();

/// Content hash of a file (64-bit FNV-1a over its bytes, hex), to recognise indexed sessions.
Result<std::string> file_content_hash(const std::string& path);

}  // namespace bisector::recognizer
