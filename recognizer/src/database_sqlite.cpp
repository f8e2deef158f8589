// The SQLite adapter behind database.h: the only file that includes sqlite3.h.
// Schema (version in PRAGMA user_version, mirrored in meta.schema_version):
//   meta(key, value)                 schema version, per-class thresholds ("threshold.<class>")
//   sessions(hash, path, status, error, clips, indexed_at)
//   clips(id, label, object, session_path, session_hash, segment, frame_begin, frame_end,
//         start_time, end_time, created_at)
//   clip_keyframes(clip_id, method, method_version, method_params, frames, skipped_invalid,
//         keyframe_indices i32[], keyframe_times f64[], keyframe_features pack_blobs)
//   interaction_log(id, label, start_time, end_time, score, best_clip_id, source, frame_begin,
//         frame_end, method, keyframe_features, created_at, promoted_clip_id)
// WAL journal, busy timeout: a reader in another process sees the last committed state.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/methods.h>

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace bisector::recognizer {

namespace {

// Each entry moves the schema from version i to i + 1.
const char* const kMigrations[] = {
    R"sql(
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE sessions (hash TEXT PRIMARY KEY, path TEXT NOT NULL, status TEXT NOT NULL,
  error TEXT NOT NULL DEFAULT '', clips INTEGER NOT NULL DEFAULT 0, indexed_at REAL NOT NULL);
CREATE TABLE clips (id INTEGER PRIMARY KEY, label TEXT NOT NULL, object TEXT NOT NULL,
  session_path TEXT NOT NULL, session_hash TEXT NOT NULL, segment INTEGER NOT NULL,
  frame_begin INTEGER NOT NULL, frame_end INTEGER NOT NULL, start_time REAL NOT NULL,
  end_time REAL NOT NULL, created_at REAL NOT NULL);
CREATE INDEX clips_by_session ON clips(session_hash);
CREATE TABLE clip_keyframes (clip_id INTEGER NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  method TEXT NOT NULL, method_version INTEGER NOT NULL, method_params TEXT NOT NULL,
  frames INTEGER NOT NULL, skipped_invalid INTEGER NOT NULL, keyframe_indices BLOB NOT NULL,
  keyframe_times BLOB NOT NULL, keyframe_features BLOB NOT NULL, PRIMARY KEY (clip_id, method));
CREATE INDEX clip_keyframes_by_method ON clip_keyframes(method, clip_id);
CREATE TABLE interaction_log (id INTEGER PRIMARY KEY, label TEXT NOT NULL,
  start_time REAL NOT NULL, end_time REAL NOT NULL, score REAL NOT NULL, best_clip_id INTEGER,
  source TEXT NOT NULL, frame_begin INTEGER NOT NULL, frame_end INTEGER NOT NULL,
  method TEXT NOT NULL, keyframe_features BLOB NOT NULL, created_at REAL NOT NULL,
  promoted_clip_id INTEGER);
)sql",
};
constexpr int kMigrationCount = sizeof(kMigrations) / sizeof(kMigrations[0]);
static_assert(kMigrationCount == kSchemaVersion);

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

template <typename T>
std::vector<uint8_t> to_bytes(const std::vector<T>& v) {
  std::vector<uint8_t> out(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}
template <typename T>
std::vector<T> from_bytes(const void* p, int n) {
  std::vector<T> out(n > 0 ? static_cast<size_t>(n) / sizeof(T) : 0);
  if (!out.empty()) std::memcpy(out.data(), p, out.size() * sizeof(T));
  return out;
}

// A prepared statement, finalised on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr); }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return rc_ == SQLITE_OK; }
  Stmt& bind(int i, int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, const std::vector<uint8_t>& v) {
    sqlite3_bind_blob(s_, i, v.empty() ? "" : static_cast<const void*>(v.data()),
                      static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, const std::optional<int64_t>& v) {
    if (v)
      sqlite3_bind_int64(s_, i, *v);
    else
      sqlite3_bind_null(s_, i);
    return *this;
  }
  /// SQLITE_ROW, SQLITE_DONE or an error code.
  int step() { return rc_ = sqlite3_step(s_); }
  int64_t i64(int c) const { return sqlite3_column_int64(s_, c); }
  double f64(int c) const { return sqlite3_column_double(s_, c); }
  bool null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(s_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(s_, c)) : "";
  }
  std::vector<uint8_t> blob(int c) const {
    const auto* p = static_cast<const uint8_t*>(sqlite3_column_blob(s_, c));
    return p ? std::vector<uint8_t>(p, p + sqlite3_column_bytes(s_, c)) : std::vector<uint8_t>{};
  }
  int rc() const { return rc_; }

 private:
  sqlite3_stmt* s_ = nullptr;
  int rc_;
};

}  // namespace

struct Database::Impl {
  sqlite3* db = nullptr;
  std::string path;
  int version = 0;
  ~Impl() { sqlite3_close_v2(db); }

  Error err(const std::string& what) const {
    return Error{what + ": " + (db ? sqlite3_errmsg(db) : "cannot open"), path, {}, {}};
  }
  Status exec(const char* sql) {
    char* msg = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &msg) != SQLITE_OK) {
      Error e{std::string(msg ? msg : "sqlite error"), path, {}, {}};
      sqlite3_free(msg);
      return e;
    }
    return {};
  }
  // A transaction that rolls back unless committed.
  struct Tx {
    Impl* impl;
    bool done = false;
    ~Tx() {
      if (!done) impl->exec("ROLLBACK");
    }
    Status commit() {
      auto s = impl->exec("COMMIT");
      done = s.ok();  // a failed COMMIT leaves the transaction open: roll it back
      return s;
    }
  };
  Result<int64_t> insert_clip(const ClipRecord& c, double now);
  Result<ClipRecord> read_clip_row(Stmt& s);
};

Database::Database(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Database::Database(Database&&) noexcept = default;
Database& Database::operator=(Database&&) noexcept = default;
Database::~Database() = default;
const std::string& Database::path() const { return impl_->path; }
int Database::schema_version() const { return impl_->version; }

Result<Database> Database::open(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  if (sqlite3_open_v2(path.c_str(), &impl->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                      nullptr) != SQLITE_OK)
    return impl->err("cannot open the database");
  sqlite3_busy_timeout(impl->db, 10000);
  // Wrong file type shows up on the first read: say so plainly.
  if (auto s = impl->exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; "
                          "PRAGMA foreign_keys=ON;");
      !s.ok())
    return Error{"not a usable SQLite database: " + s.error().message, path, {}, {}};
  int version = 0;
  {
    Stmt s(impl->db, "PRAGMA user_version");
    if (!s.ok() || s.step() != SQLITE_ROW) return impl->err("cannot read the schema version");
    version = static_cast<int>(s.i64(0));
  }
  if (version > kSchemaVersion)
    return Error{"database schema version " + std::to_string(version) +
                     " is newer than this program's (" + std::to_string(kSchemaVersion) + ")",
                 path,
                 {},
                 {}};
  if (version < kSchemaVersion) {
    if (auto s = impl->exec("BEGIN IMMEDIATE"); !s.ok()) return s.error();
    Impl::Tx tx{impl.get()};
    // Re-read under the write lock: another process may have migrated meanwhile.
    Stmt s(impl->db, "PRAGMA user_version");
    s.step();
    version = static_cast<int>(s.i64(0));
    for (int v = version; v < kSchemaVersion; ++v)
      if (auto st = impl->exec(kMigrations[v]); !st.ok())
        return Error{
            "migration to schema " + std::to_string(v + 1) + " failed: " + st.error().message,
            path,
            {},
            {}};
    const std::string set = "PRAGMA user_version=" + std::to_string(kSchemaVersion) +
                            "; INSERT OR REPLACE INTO meta VALUES('schema_version','" +
                            std::to_string(kSchemaVersion) + "');";
    if (auto st = impl->exec(set.c_str()); !st.ok()) return st.error();
    if (auto st = tx.commit(); !st.ok()) return st.error();
    version = kSchemaVersion;
  }
  impl->version = version;
  return Database(std::move(impl));
}

Result<Database> Database::open_read_only(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  if (sqlite3_open_v2(path.c_str(), &impl->db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    return impl->err("cannot open the database");
  sqlite3_busy_timeout(impl->db, 10000);
  int version = 0;
  {
    // The first read is where a file that only looks like SQLite fails ("file is not a
    // database", "database disk image is malformed").
    Stmt s(impl->db, "PRAGMA user_version");
    if (!s.ok() || s.step() != SQLITE_ROW)
      return Error{
          std::string("not a usable SQLite database: ") + sqlite3_errmsg(impl->db), path, {}, {}};
    version = static_cast<int>(s.i64(0));
  }
  if (version == 0) {
    Stmt s(impl->db, "SELECT COUNT(*) FROM sqlite_master WHERE type='table' AND name='clips'");
    const bool ours = s.ok() && s.step() == SQLITE_ROW && s.i64(0) > 0;
    return Error{ours ? "database without a schema version (damaged?)"
                      : "an SQLite database, but not an interaction database (no bisector "
                        "schema; `bisector index SESSIONS -o FILE` makes one)",
                 path,
                 {},
                 {}};
  }
  if (version != kSchemaVersion)
    return Error{"database schema version " + std::to_string(version) + " is " +
                     (version > kSchemaVersion ? "newer" : "older") + " than this program's (" +
                     std::to_string(kSchemaVersion) + ")" +
                     (version < kSchemaVersion ? "; `bisector db info --db FILE` migrates it" : ""),
                 path,
                 {},
                 {}};
  impl->version = version;
  return Database(std::move(impl));
}

Result<std::string> Database::integrity_check() {
  Stmt s(impl_->db, "PRAGMA integrity_check");
  std::string out;
  while (s.step() == SQLITE_ROW) out += (out.empty() ? "" : "\n") + s.text(0);
  if (s.rc() != SQLITE_DONE) return impl_->err("integrity_check failed");
  return out;
}

Result<std::optional<SessionRecord>> Database::session(const std::string& hash) {
  Stmt s(impl_->db, "SELECT hash, path, status, error, clips FROM sessions WHERE hash=?");
  s.bind(1, hash);
  const int rc = s.step();
  if (rc == SQLITE_DONE) return std::optional<SessionRecord>{};
  if (rc != SQLITE_ROW) return impl_->err("cannot read sessions");
  return std::optional<SessionRecord>(
      SessionRecord{s.text(0), s.text(1), s.text(2), s.text(3), static_cast<int>(s.i64(4))});
}

Result<int64_t> Database::Impl::insert_clip(const ClipRecord& c, double now) {
  Stmt s(db,
         "INSERT INTO clips(label, object, session_path, session_hash, segment, frame_begin, "
         "frame_end, start_time, end_time, created_at) VALUES(?,?,?,?,?,?,?,?,?,?)");
  s.bind(1, c.label).bind(2, c.object).bind(3, c.session_path).bind(4, c.session_hash);
  s.bind(5, c.segment).bind(6, c.frame_begin).bind(7, c.frame_end).bind(8, c.start);
  s.bind(9, c.end).bind(10, now);
  if (s.step() != SQLITE_DONE) return err("cannot insert a clip");
  const int64_t id = sqlite3_last_insert_rowid(db);
  for (const auto& k : c.keyframes) {
    Stmt q(db,
           "INSERT INTO clip_keyframes(clip_id, method, method_version, method_params, frames, "
           "skipped_invalid, keyframe_indices, keyframe_times, keyframe_features) "
           "VALUES(?,?,?,?,?,?,?,?,?)");
    std::vector<int32_t> idx(k.indices.begin(), k.indices.end());
    q.bind(1, id).bind(2, k.method).bind(3, k.method_version).bind(4, k.method_params);
    q.bind(5, k.frames).bind(6, k.skipped_invalid).bind(7, to_bytes(idx));
    q.bind(8, to_bytes(k.times)).bind(9, pack_blobs(k.blobs));
    if (q.step() != SQLITE_DONE) return err("cannot insert key-frames of method " + k.method);
  }
  return id;
}

Result<std::vector<int64_t>> Database::add_session(const SessionRecord& session,
                                                   const std::vector<ClipRecord>& clips) {
  if (auto s = impl_->exec("BEGIN IMMEDIATE"); !s.ok()) return s.error();
  Impl::Tx tx{impl_.get()};
  {
    Stmt d(impl_->db, "DELETE FROM clips WHERE session_hash=?");
    d.bind(1, session.hash);
    if (d.step() != SQLITE_DONE) return impl_->err("cannot replace the session's clips");
  }
  const double now = unix_now();
  std::vector<int64_t> ids;
  for (const auto& c : clips) {
    auto id = impl_->insert_clip(c, now);
    if (!id.ok()) return id.error();
    ids.push_back(*id);
  }
  Stmt s(impl_->db, "INSERT OR REPLACE INTO sessions VALUES(?,?,?,?,?,?)");
  s.bind(1, session.hash).bind(2, session.path).bind(3, session.status).bind(4, session.error);
  s.bind(5, static_cast<int>(clips.size())).bind(6, now);
  if (s.step() != SQLITE_DONE) return impl_->err("cannot record the session");
  if (auto st = tx.commit(); !st.ok()) return st.error();
  return ids;
}

Status Database::record_failed_session(const std::string& hash, const std::string& path,
                                       const std::string& error) {
  auto r = add_session(SessionRecord{hash, path, "failed", error, 0}, {});
  if (!r.ok()) return r.error();
  return {};
}

Result<int64_t> Database::add_clip(const ClipRecord& clip) {
  if (auto s = impl_->exec("BEGIN IMMEDIATE"); !s.ok()) return s.error();
  Impl::Tx tx{impl_.get()};
  auto id = impl_->insert_clip(clip, unix_now());
  if (!id.ok()) return id;
  if (auto st = tx.commit(); !st.ok()) return st.error();
  return id;
}

namespace {
const char* kClipColumns =
    "SELECT c.id, c.label, c.object, c.session_path, c.session_hash, c.segment, "
    "c.frame_begin, c.frame_end, c.start_time, c.end_time, k.method, k.method_version, "
    "k.method_params, k.frames, k.skipped_invalid, k.keyframe_indices, k.keyframe_times, "
    "k.keyframe_features FROM clips c JOIN clip_keyframes k ON k.clip_id = c.id ";

// Rows of kClipColumns, one per (clip, method), grouped into clips (rows of one clip adjacent).
Result<std::vector<ClipRecord>> read_clip_rows(Stmt& s, const std::string& path) {
  std::vector<ClipRecord> out;
  int rc;
  while ((rc = s.step()) == SQLITE_ROW) {
    if (out.empty() || out.back().id != s.i64(0)) {
      ClipRecord c;
      c.id = s.i64(0), c.label = s.text(1), c.object = s.text(2), c.session_path = s.text(3);
      c.session_hash = s.text(4), c.segment = static_cast<int>(s.i64(5));
      c.frame_begin = s.i64(6), c.frame_end = s.i64(7), c.start = s.f64(8), c.end = s.f64(9);
      out.push_back(std::move(c));
    }
    ClipRecord& c = out.back();
    ClipKeyframes k;
    k.method = s.text(10), k.method_version = static_cast<int>(s.i64(11));
    k.method_params = s.text(12), k.frames = static_cast<int>(s.i64(13));
    k.skipped_invalid = static_cast<int>(s.i64(14));
    const auto idx = s.blob(15), times = s.blob(16), feats = s.blob(17);
    const auto i32 = from_bytes<int32_t>(idx.data(), static_cast<int>(idx.size()));
    k.indices.assign(i32.begin(), i32.end());
    k.times = from_bytes<double>(times.data(), static_cast<int>(times.size()));
    auto blobs = unpack_blobs(feats.data(), feats.size());
    if (!blobs.ok())
      return Error{
          "clip " + std::to_string(c.id) + " (" + k.method + "): " + blobs.error().to_string(),
          path,
          {},
          {}};
    k.blobs = std::move(blobs.value());
    c.keyframes.push_back(std::move(k));
  }
  if (rc != SQLITE_DONE) return Error{"cannot read clips", path, {}, {}};
  return out;
}
}  // namespace

Result<std::vector<ClipRecord>> Database::clip_records(const std::string& method) {
  Stmt s(impl_->db, (std::string(kClipColumns) + "WHERE k.method = ? ORDER BY c.id").c_str());
  s.bind(1, method);
  return read_clip_rows(s, impl_->path);
}

Result<std::vector<ClipRecord>> Database::all_clip_records() {
  Stmt s(impl_->db, (std::string(kClipColumns) + "ORDER BY c.id, k.method").c_str());
  return read_clip_rows(s, impl_->path);
}

Result<std::vector<SessionRecord>> Database::sessions() {
  Stmt s(impl_->db, "SELECT hash, path, status, error, clips FROM sessions ORDER BY path, hash");
  std::vector<SessionRecord> out;
  while (s.step() == SQLITE_ROW)
    out.push_back({s.text(0), s.text(1), s.text(2), s.text(3), static_cast<int>(s.i64(4))});
  if (s.rc() != SQLITE_DONE) return impl_->err("cannot read sessions");
  return out;
}

Result<std::vector<Clip>> Database::clips_for_method(const std::string& method) {
  auto m = make_method(method, PipelineConfig{});  // names are checked by the caller's config
  if (!m->uses_ibs())
    return Error{"clips_for_method decodes IBS features; method " + method + " has none",
                 impl_->path,
                 {},
                 {}};
  auto recs = clip_records(method);
  if (!recs.ok()) return recs.error();
  std::vector<Clip> out;
  for (auto& r : *recs) {
    Clip c{r.id, r.label, r.object, r.start, r.end, r.keyframes[0].times, {}};
    for (const auto& b : r.keyframes[0].blobs) {
      auto f = decode_frame_feature(b.data(), b.size());
      if (!f.ok())
        return Error{
            "clip " + std::to_string(r.id) + ": " + f.error().to_string(), impl_->path, {}, {}};
      c.keyframes.push_back(std::move(f.value()));
    }
    out.push_back(std::move(c));
  }
  return out;
}

Status Database::set_meta(const std::string& key, const std::string& value) {
  Stmt s(impl_->db, "INSERT OR REPLACE INTO meta VALUES(?,?)");
  s.bind(1, key).bind(2, value);
  if (s.step() != SQLITE_DONE) return impl_->err("cannot write meta " + key);
  return {};
}

Result<std::map<std::string, std::string>> Database::all_meta() {
  Stmt s(impl_->db, "SELECT key, value FROM meta WHERE key <> 'schema_version' ORDER BY key");
  std::map<std::string, std::string> out;
  while (s.step() == SQLITE_ROW) out[s.text(0)] = s.text(1);
  if (s.rc() != SQLITE_DONE) return impl_->err("cannot read meta");
  return out;
}

Result<std::optional<std::string>> Database::meta(const std::string& key) {
  Stmt s(impl_->db, "SELECT value FROM meta WHERE key=?");
  s.bind(1, key);
  const int rc = s.step();
  if (rc == SQLITE_DONE) return std::optional<std::string>{};
  if (rc != SQLITE_ROW) return impl_->err("cannot read meta " + key);
  return std::optional<std::string>(s.text(0));
}

namespace {
std::string threshold_prefix(const std::string& object) {
  return object.empty() ? "threshold." : "threshold@" + object + ".";
}
}  // namespace

Status Database::set_class_threshold(const std::string& label, double value, const std::string& object) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", value);
  return set_meta(threshold_prefix(object) + label, buf);
}

Result<std::optional<double>> Database::class_threshold(const std::string& label, const std::string& object) {
  auto v = meta(threshold_prefix(object) + label);
  if (!v.ok()) return v.error();
  if (!*v) return std::optional<double>{};
  return std::optional<double>(std::strtod((*v)->c_str(), nullptr));
}

Result<std::map<std::string, double>> Database::class_thresholds(const std::string& object) {
  const std::string prefix = threshold_prefix(object);
  Stmt s(impl_->db, "SELECT key, value FROM meta WHERE substr(key, 1, ?) = ? ORDER BY key");
  s.bind(1, static_cast<int64_t>(prefix.size())).bind(2, prefix);
  std::map<std::string, double> out;
  int rc;
  while ((rc = s.step()) == SQLITE_ROW)
    out[s.text(0).substr(prefix.size())] = std::strtod(s.text(1).c_str(), nullptr);
  if (rc != SQLITE_DONE) return impl_->err("cannot read thresholds");
  return out;
}

Result<int64_t> Database::log_interaction(const LoggedInteraction& e) {
  std::vector<std::vector<uint8_t>> blobs;
  for (const auto& f : e.keyframes) blobs.push_back(encode_frame_feature(f));
  Stmt s(impl_->db,
         "INSERT INTO interaction_log(label, start_time, end_time, score, best_clip_id, source, "
         "frame_begin, frame_end, method, keyframe_features, created_at, promoted_clip_id) "
         "VALUES(?,?,?,?,?,?,?,?,?,?,?,NULL)");
  s.bind(1, e.label).bind(2, e.start).bind(3, e.end).bind(4, e.score).bind(5, e.best_clip);
  s.bind(6, e.source).bind(7, e.frame_begin).bind(8, e.frame_end).bind(9, e.method);
  s.bind(10, pack_blobs(blobs)).bind(11, unix_now());
  if (s.step() != SQLITE_DONE) return impl_->err("cannot log an interaction");
  return static_cast<int64_t>(sqlite3_last_insert_rowid(impl_->db));
}

namespace {
const char* kLogColumns =
    "SELECT id, label, start_time, end_time, score, best_clip_id, source, frame_begin, "
    "frame_end, method, keyframe_features, created_at, promoted_clip_id FROM interaction_log ";

Result<LoggedInteraction> read_log_row(Stmt& s, const std::string& path) {
  LoggedInteraction e;
  e.id = s.i64(0), e.label = s.text(1), e.start = s.f64(2), e.end = s.f64(3), e.score = s.f64(4);
  if (!s.null(5)) e.best_clip = s.i64(5);
  e.source = s.text(6), e.frame_begin = s.i64(7), e.frame_end = s.i64(8), e.method = s.text(9);
  const auto b = s.blob(10);
  auto blobs = unpack_blobs(b.data(), b.size());
  if (!blobs.ok())
    return Error{
        "log entry " + std::to_string(e.id) + ": " + blobs.error().to_string(), path, {}, {}};
  for (const auto& x : *blobs) {
    auto f = decode_frame_feature(x.data(), x.size());
    if (!f.ok())
      return Error{
          "log entry " + std::to_string(e.id) + ": " + f.error().to_string(), path, {}, {}};
    e.keyframes.push_back(std::move(f.value()));
  }
  e.created_at = s.f64(11);
  if (!s.null(12)) e.promoted_clip = s.i64(12);
  return e;
}
}  // namespace

Result<std::vector<LoggedInteraction>> Database::list_log(int limit) {
  const std::string sql = std::string(kLogColumns) + "ORDER BY id DESC" +
                          (limit > 0 ? " LIMIT " + std::to_string(limit) : "");
  Stmt s(impl_->db, sql.c_str());
  std::vector<LoggedInteraction> out;
  int rc;
  while ((rc = s.step()) == SQLITE_ROW) {
    auto e = read_log_row(s, impl_->path);
    if (!e.ok()) return e.error();
    out.push_back(std::move(e.value()));
  }
  if (rc != SQLITE_DONE) return impl_->err("cannot read the interaction log");
  return out;
}

Result<int64_t> Database::promote(int64_t log_id, const std::string& label) {
  if (label.empty()) return Error{"promote needs a class label", impl_->path, {}, {}};
  if (auto s = impl_->exec("BEGIN IMMEDIATE"); !s.ok()) return s.error();
  Impl::Tx tx{impl_.get()};
  std::optional<LoggedInteraction> e;
  {
    Stmt s(impl_->db, (std::string(kLogColumns) + "WHERE id=?").c_str());
    s.bind(1, log_id);
    const int rc = s.step();
    if (rc == SQLITE_DONE)
      return Error{"no logged interaction with id " + std::to_string(log_id), impl_->path, {}, {}};
    if (rc != SQLITE_ROW) return impl_->err("cannot read the interaction log");
    auto r = read_log_row(s, impl_->path);
    if (!r.ok()) return r.error();
    e = std::move(r.value());
  }
  if (e->promoted_clip)
    return Error{"logged interaction " + std::to_string(log_id) + " was already promoted to clip " +
                     std::to_string(*e->promoted_clip),
                 impl_->path,
                 {},
                 {}};
  const auto method = make_method(e->method, PipelineConfig{});
  ClipRecord c;
  c.label = label, c.session_path = e->source, c.segment = -1;
  c.frame_begin = e->frame_begin, c.frame_end = e->frame_end, c.start = e->start, c.end = e->end;
  ClipKeyframes k;
  k.method = e->method, k.method_version = method->version(), k.method_params = method->params();
  for (size_t i = 0; i < e->keyframes.size(); ++i) {
    k.indices.push_back(static_cast<int>(i));
    k.times.push_back(e->keyframes[i].time);
    k.blobs.push_back(encode_frame_feature(e->keyframes[i]));
  }
  k.frames = static_cast<int>(e->keyframes.size());
  c.keyframes.push_back(std::move(k));
  auto id = impl_->insert_clip(c, unix_now());
  if (!id.ok()) return id;
  Stmt u(impl_->db, "UPDATE interaction_log SET promoted_clip_id=? WHERE id=?");
  u.bind(1, *id).bind(2, log_id);
  if (u.step() != SQLITE_DONE) return impl_->err("cannot mark the log entry promoted");
  if (auto st = tx.commit(); !st.ok()) return st.error();
  return id;
}

Result<DatabaseInfo> Database::info() {
  DatabaseInfo out;
  out.schema_version = impl_->version;
  {
    Stmt s(impl_->db,
           "SELECT k.method, c.label, COUNT(*) FROM clips c JOIN clip_keyframes k ON "
           "k.clip_id=c.id GROUP BY k.method, c.label ORDER BY k.method, c.label");
    while (s.step() == SQLITE_ROW) out.clips[s.text(0)][s.text(1)] = static_cast<int>(s.i64(2));
    if (s.rc() != SQLITE_DONE) return impl_->err("cannot count clips");
  }
  {
    Stmt s(impl_->db, "SELECT status, COUNT(*) FROM sessions GROUP BY status");
    while (s.step() == SQLITE_ROW)
      (s.text(0) == "indexed" ? out.sessions_indexed : out.sessions_failed) +=
          static_cast<int>(s.i64(1));
  }
  {
    Stmt s(impl_->db, "SELECT COUNT(*) FROM interaction_log");
    if (s.step() == SQLITE_ROW) out.log_entries = static_cast<int>(s.i64(0));
  }
  {
    Stmt s(impl_->db, "SELECT label, object, COUNT(*) FROM clips GROUP BY label, object");
    while (s.step() == SQLITE_ROW) {
      out.clips_by_object[s.text(0)][s.text(1)] = static_cast<int>(s.i64(2));
      out.clip_count += static_cast<int>(s.i64(2));
    }
    if (s.rc() != SQLITE_DONE) return impl_->err("cannot count clips per object");
  }
  {
    // Key-frame counts from the stored times (8 bytes each), without decoding any feature.
    Stmt s(impl_->db,
           "SELECT k.method, k.method_version, k.method_params, COUNT(*), "
           "SUM(length(k.keyframe_times) / 8), MIN(length(k.keyframe_times) / 8), "
           "MAX(length(k.keyframe_times) / 8), SUM(k.frames), SUM(c.end_time - c.start_time) "
           "FROM clip_keyframes k JOIN clips c ON c.id = k.clip_id "
           "GROUP BY k.method, k.method_version, k.method_params");
    while (s.step() == SQLITE_ROW) {
      MethodSummary& m = out.methods[s.text(0)];
      const int kmin = static_cast<int>(s.i64(5)), kmax = static_cast<int>(s.i64(6));
      m.min_keyframes = m.clips == 0 ? kmin : std::min(m.min_keyframes, kmin);
      m.max_keyframes = std::max(m.max_keyframes, kmax);
      m.clips += static_cast<int>(s.i64(3));
      m.keyframes += s.i64(4);
      m.frames += s.i64(7);
      m.seconds += s.f64(8);
      m.versions.push_back(static_cast<int>(s.i64(1)));
      m.params.push_back(s.text(2));
    }
    if (s.rc() != SQLITE_DONE) return impl_->err("cannot summarise key-frames");
  }
  {
    std::optional<double> index_rate;
    Stmt s(impl_->db, "SELECT key, value FROM meta ORDER BY key");
    while (s.step() == SQLITE_ROW) {
      const std::string key = s.text(0), value = s.text(1);
      const double v = std::strtod(value.c_str(), nullptr);
      if (key.rfind("threshold.", 0) == 0) {
        out.thresholds[key.substr(10)] = v;
      } else if (key.rfind("threshold@", 0) == 0 && key.find('.', 10) != std::string::npos) {
        // "threshold@<object>.<class>": the class is after the last dot (objects have none).
        const size_t dot = key.rfind('.');
        out.object_thresholds[key.substr(10, dot - 10)][key.substr(dot + 1)] = v;
      } else if (key == "index.feature_rate") {
        // One rate for the whole database (the indexer refuses to mix them): every method's.
        index_rate = v;
      } else if (key != "schema_version") {
        out.meta[key] = value;
      }
    }
    if (s.rc() != SQLITE_DONE) return impl_->err("cannot read meta");
    if (index_rate)
      for (auto& [name, m] : out.methods) m.feature_rate = *index_rate;
  }
  // A rate recorded for a method whose clips are all gone says nothing about the database.
  for (auto it = out.methods.begin(); it != out.methods.end();)
    it = it->second.clips == 0 ? out.methods.erase(it) : std::next(it);
  return out;
}

Result<std::string> file_content_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open the file", path, {}, {}};
  uint64_t h = 1469598103934665603ull;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    const auto n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i) {
      h ^= static_cast<uint8_t>(buf[i]);
      h *= 1099511628211ull;
    }
  }
  if (in.bad()) return Error{"read error", path, {}, {}};
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string(hex);
}

}  // namespace bisector::recognizer
