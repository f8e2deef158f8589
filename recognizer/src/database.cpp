// The interaction database's logic, written once over sql.h for both engines: an SQLite file
// (the embedded default) or a PostgreSQL server (a postgresql:// URI). Same schema, same
// migrations, same answers; the SQL below is the common dialect of both (ON CONFLICT upserts,
// RETURNING ids), only the table definitions differ in their type names.
//
// Schema (version in meta.schema_version; SQLite mirrors it in PRAGMA user_version):
//   meta(key, value)                 schema version, per-class thresholds ("threshold.<class>")
//   sessions(hash, path, status, error, clips, indexed_at)
//   clips(id, label, object, session_path, session_hash, segment, frame_begin, frame_end,
//         start_time, end_time, created_at)
//   clip_keyframes(clip_id, method, method_version, method_params, frames, skipped_invalid,
//         keyframe_indices i32[], keyframe_times f64[], keyframe_features pack_blobs)
//   interaction_log(id, label, start_time, end_time, score, best_clip_id, source, frame_begin,
//         frame_end, method, keyframe_features, created_at, promoted_clip_id,
//         event_key UNIQUE)      (event_key: schema 2)
//
// Writes run in transactions that are retried (a bounded number of times, with a growing
// random pause) when the engine reports a conflict a retry cures: PostgreSQL's serialization
// failures under SERIALIZABLE, SQLite's busy lock past its timeout.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/methods.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <thread>

#include "database_impl.h"

namespace bisector::recognizer {

std::string new_interaction_key() {
  static thread_local std::mt19937_64 rng{std::random_device{}() ^
                                          static_cast<uint64_t>(std::chrono::steady_clock::now()
                                                                    .time_since_epoch()
                                                                    .count())};
  char buf[40];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

Database::Database(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Database::Database(Database&&) noexcept = default;
Database& Database::operator=(Database&&) noexcept = default;
Database::~Database() = default;
const std::string& Database::path() const { return impl_->name; }
int Database::schema_version() const { return impl_->version; }
bool Database::is_server() const { return impl_->conn->dialect() == Dialect::postgres; }
std::string Database::engine() const { return is_server() ? "PostgreSQL" : "SQLite"; }

std::string meta_key::thresholds_made_from(const std::string& object) {
  return object.empty() ? "thresholds.clip_count" : "thresholds." + object + ".clip_count";
}

bool Database::is_server_target(const std::string& target) { return sql::is_postgres_uri(target); }

// A connection to `target` and the schema version it records.
struct Opened {
  std::unique_ptr<Database::Impl> impl;
  int version = 0;
};
Result<Opened> connect(const std::string& target, bool read_only) {
  auto c = sql::is_postgres_uri(target) ? sql::open_postgres(target, read_only)
                                        : sql::open_sqlite(target, read_only);
  if (!c.ok()) return c.error();
  Opened o{std::make_unique<Database::Impl>(), 0};
  o.impl->conn = std::move(c.value());
  o.impl->name = o.impl->conn->name();
  auto v = o.impl->conn->schema_version();
  if (!v.ok()) return o.impl->err("cannot read the schema version", v.error());
  o.version = *v;
  return o;
}

Result<Database> Database::open(const std::string& target) {
  auto o = connect(target, false);
  if (!o.ok()) return o.error();
  auto& impl = o->impl;
  const int v = o->version;
  if (v > kSchemaVersion) return impl->newer(v);
  impl->version = v;
  if (v < kSchemaVersion)
    if (auto s = impl->migrate(); !s.ok()) return s.error();
  return Database(std::move(impl));
}

Result<Database> Database::open_read_only(const std::string& target) {
  auto o = connect(target, true);
  if (!o.ok()) return o.error();
  auto& impl = o->impl;
  const int* v = &o->version;
  if (*v == 0) return impl->err("no bisector schema (`bisector index SESSIONS -o DB` makes one)");
  if (*v != kSchemaVersion)
    return impl->err("database schema version " + std::to_string(*v) + " is " +
                     (*v > kSchemaVersion ? "newer" : "older") + " than this program's (" +
                     std::to_string(kSchemaVersion) + ")" +
                     (*v < kSchemaVersion ? "; `bisector db info --db DB` migrates it" : ""));
  impl->version = *v;
  return Database(std::move(impl));
}

Result<std::string> Database::integrity_check() { return impl_->conn->integrity_check(); }

Result<std::optional<SessionRecord>> Database::session(const std::string& hash) {
  auto r = impl_->q("SELECT hash, path, status, error, clips FROM sessions WHERE hash=?", {hash});
  if (!r.ok()) return impl_->err("cannot read sessions", r.error());
  if (r->empty()) return std::optional<SessionRecord>{};
  const Row& s = (*r)[0];
  return std::optional<SessionRecord>(
      SessionRecord{s.text(0), s.text(1), s.text(2), s.text(3), s.i32(4)});
}

Result<std::vector<SessionRecord>> Database::sessions() {
  auto r = impl_->q("SELECT hash, path, status, error, clips FROM sessions ORDER BY path, hash");
  if (!r.ok()) return impl_->err("cannot read sessions", r.error());
  std::vector<SessionRecord> out;
  for (const Row& s : *r) out.push_back({s.text(0), s.text(1), s.text(2), s.text(3), s.i32(4)});
  return out;
}

Result<std::vector<int64_t>> Database::add_session(const SessionRecord& session,
                                                   const std::vector<ClipRecord>& clips) {
  return impl_->write([&]() -> Result<std::vector<int64_t>> {
    if (auto d = impl_->q("DELETE FROM clips WHERE session_hash=?", {session.hash}); !d.ok())
      return impl_->err("cannot replace the session's clips", d.error());
    const double now = unix_now();
    std::vector<int64_t> ids;
    for (const auto& c : clips) {
      auto id = impl_->insert_clip(c, now);
      if (!id.ok()) return id.error();
      ids.push_back(*id);
    }
    auto s = impl_->q(
        "INSERT INTO sessions(hash, path, status, error, clips, indexed_at) VALUES(?,?,?,?,?,?) "
        "ON CONFLICT(hash) DO UPDATE SET path = excluded.path, status = excluded.status, "
        "error = excluded.error, clips = excluded.clips, indexed_at = excluded.indexed_at",
        {session.hash, session.path, session.status, session.error,
         static_cast<int64_t>(clips.size()), now});
    if (!s.ok()) return impl_->err("cannot record the session", s.error());
    return ids;
  });
}

Status Database::record_failed_session(const std::string& hash, const std::string& path,
                                       const std::string& error) {
  auto r = add_session(SessionRecord{hash, path, "failed", error, 0}, {});
  if (!r.ok()) return r.error();
  return {};
}

Result<int64_t> Database::add_clip(const ClipRecord& clip) {
  return impl_->write([&] { return impl_->insert_clip(clip, unix_now()); });
}

Result<std::vector<ClipRecord>> Database::clip_records(const std::string& method) {
  auto r = impl_->q(std::string(kClipColumns) + "WHERE k.method = ? ORDER BY c.id", {method});
  if (!r.ok()) return impl_->err("cannot read clips", r.error());
  return impl_->read_clips(*r);
}

Result<std::vector<ClipRecord>> Database::all_clip_records() {
  auto r = impl_->q(std::string(kClipColumns) + "ORDER BY c.id, k.method");
  if (!r.ok()) return impl_->err("cannot read clips", r.error());
  return impl_->read_clips(*r);
}

Result<std::vector<Clip>> Database::clips_for_method(const std::string& method) {
  auto m = make_method(method, PipelineConfig{});  // names are checked by the caller's config
  if (!m->uses_ibs())
    return impl_->err("clips_for_method decodes IBS features; method " + method + " has none");
  auto recs = clip_records(method);
  if (!recs.ok()) return recs.error();
  std::vector<Clip> out;
  for (auto& r : *recs) {
    Clip c{r.id, r.label, r.object, r.start, r.end, r.keyframes[0].times, {}};
    for (const auto& b : r.keyframes[0].blobs) {
      auto f = decode_frame_feature(b.data(), b.size());
      if (!f.ok()) return impl_->err("clip " + std::to_string(r.id), f.error());
      c.keyframes.push_back(std::move(f.value()));
    }
    out.push_back(std::move(c));
  }
  return out;
}

Status Database::set_meta(const std::string& key, const std::string& value) {
  auto r = impl_->write([&]() -> Status {
    auto w = impl_->q("INSERT INTO meta(key, value) VALUES(?,?) "
                      "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                      {key, value});
    if (!w.ok()) return impl_->err("cannot write meta " + key, w.error());
    return {};
  });
  return r;
}

Result<std::optional<std::string>> Database::meta(const std::string& key) {
  auto r = impl_->q("SELECT value FROM meta WHERE key=?", {key});
  if (!r.ok()) return impl_->err("cannot read meta " + key, r.error());
  if (r->empty()) return std::optional<std::string>{};
  return std::optional<std::string>((*r)[0].text(0));
}

Result<std::map<std::string, std::string>> Database::all_meta() {
  auto r = impl_->q("SELECT key, value FROM meta WHERE key <> 'schema_version' ORDER BY key");
  if (!r.ok()) return impl_->err("cannot read meta", r.error());
  std::map<std::string, std::string> out;
  for (const Row& s : *r) out[s.text(0)] = s.text(1);
  return out;
}

Status Database::set_class_threshold(const std::string& label, double value,
                                     const std::string& object) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", value);
  return set_meta(threshold_prefix(object) + label, buf);
}

Result<std::optional<double>> Database::class_threshold(const std::string& label,
                                                        const std::string& object) {
  auto v = meta(threshold_prefix(object) + label);
  if (!v.ok()) return v.error();
  if (!*v) return std::optional<double>{};
  return std::optional<double>(std::strtod((*v)->c_str(), nullptr));
}

Result<std::map<std::string, double>> Database::class_thresholds(const std::string& object) {
  const std::string prefix = threshold_prefix(object);
  auto r = impl_->q("SELECT key, value FROM meta WHERE substr(key, 1, ?) = ? ORDER BY key",
                    {static_cast<int64_t>(prefix.size()), prefix});
  if (!r.ok()) return impl_->err("cannot read thresholds", r.error());
  std::map<std::string, double> out;
  for (const Row& s : *r) out[s.text(0).substr(prefix.size())] = std::strtod(s.text(1).c_str(), nullptr);
  return out;
}

Result<int64_t> Database::log_interaction(const LoggedInteraction& e) {
  std::vector<std::vector<uint8_t>> blobs;
  for (const auto& f : e.keyframes) blobs.push_back(encode_frame_feature(f));
  const std::string key = e.key.empty() ? new_interaction_key() : e.key;
  const Blob packed = pack_blobs(blobs);
  return impl_->write([&]() -> Result<int64_t> {
    // Logging the same key again (a retry whose first commit did land) returns the first id.
    auto w = impl_->q(
        "INSERT INTO interaction_log(label, start_time, end_time, score, best_clip_id, source, "
        "frame_begin, frame_end, method, keyframe_features, created_at, promoted_clip_id, "
        "event_key) VALUES(?,?,?,?,?,?,?,?,?,?,?,NULL,?) ON CONFLICT(event_key) DO NOTHING "
        "RETURNING id",
        {e.label, e.start, e.end, e.score, opt(e.best_clip), e.source, e.frame_begin, e.frame_end,
         e.method, packed, unix_now(), key});
    if (!w.ok()) return impl_->err("cannot log an interaction", w.error());
    if (!w->empty()) return (*w)[0].i64(0);
    auto r = impl_->q("SELECT id FROM interaction_log WHERE event_key=?", {key});
    if (!r.ok() || r->empty())
      return impl_->err("cannot log an interaction", r.ok() ? Error{"key vanished", {}, {}, {}} : r.error());
    return (*r)[0].i64(0);
  });
}

Result<std::vector<LoggedInteraction>> Database::list_log(int limit) {
  const std::string sql = std::string(kLogColumns) + "ORDER BY id DESC" +
                          (limit > 0 ? " LIMIT " + std::to_string(limit) : "");
  auto r = impl_->q(sql);
  if (!r.ok()) return impl_->err("cannot read the interaction log", r.error());
  std::vector<LoggedInteraction> out;
  for (const Row& row : *r) {
    auto e = impl_->read_log(row);
    if (!e.ok()) return e.error();
    out.push_back(std::move(e.value()));
  }
  return out;
}

Result<int64_t> Database::promote(int64_t log_id, const std::string& label) {
  if (label.empty()) return impl_->err("promote needs a class label");
  return impl_->write([&]() -> Result<int64_t> {
    auto r = impl_->q(std::string(kLogColumns) + "WHERE id=?", {log_id});
    if (!r.ok()) return impl_->err("cannot read the interaction log", r.error());
    if (r->empty()) return impl_->err("no logged interaction with id " + std::to_string(log_id));
    auto e = impl_->read_log((*r)[0]);
    if (!e.ok()) return e.error();
    if (e->promoted_clip)
      return impl_->err("logged interaction " + std::to_string(log_id) +
                        " was already promoted to clip " + std::to_string(*e->promoted_clip));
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
    auto u = impl_->q("UPDATE interaction_log SET promoted_clip_id=? WHERE id=?", {*id, log_id});
    if (!u.ok()) return impl_->err("cannot mark the log entry promoted", u.error());
    return id;
  });
}

Result<DatabaseInfo> Database::info() {
  DatabaseInfo out;
  out.schema_version = impl_->version;
  auto rows = [&](const char* sql, const char* what) -> Result<Rows> {
    auto r = impl_->q(sql);
    if (!r.ok()) return impl_->err(what, r.error());
    return r;
  };
  auto c = rows("SELECT k.method, c.label, COUNT(*) FROM clips c JOIN clip_keyframes k ON "
                "k.clip_id=c.id GROUP BY k.method, c.label ORDER BY k.method, c.label",
                "cannot count clips");
  if (!c.ok()) return c.error();
  for (const Row& s : *c) out.clips[s.text(0)][s.text(1)] = s.i32(2);
  auto se = rows("SELECT status, COUNT(*) FROM sessions GROUP BY status", "cannot count sessions");
  if (!se.ok()) return se.error();
  for (const Row& s : *se)
    (s.text(0) == "indexed" ? out.sessions_indexed : out.sessions_failed) += s.i32(1);
  auto lg = rows("SELECT COUNT(*) FROM interaction_log", "cannot count the log");
  if (!lg.ok()) return lg.error();
  if (!lg->empty()) out.log_entries = (*lg)[0].i32(0);
  auto bo = rows("SELECT label, object, COUNT(*) FROM clips GROUP BY label, object",
                 "cannot count clips per object");
  if (!bo.ok()) return bo.error();
  for (const Row& s : *bo) {
    out.clips_by_object[s.text(0)][s.text(1)] = s.i32(2);
    out.clip_count += s.i32(2);
  }
  // Key-frame counts from the stored times (8 bytes each), without decoding any feature.
  auto km = rows("SELECT k.method, k.method_version, k.method_params, COUNT(*), "
                 "SUM(length(k.keyframe_times) / 8), MIN(length(k.keyframe_times) / 8), "
                 "MAX(length(k.keyframe_times) / 8), SUM(k.frames), SUM(c.end_time - c.start_time) "
                 "FROM clip_keyframes k JOIN clips c ON c.id = k.clip_id "
                 "GROUP BY k.method, k.method_version, k.method_params "
                 "ORDER BY k.method, k.method_version, k.method_params",
                 "cannot summarise key-frames");
  if (!km.ok()) return km.error();
  for (const Row& s : *km) {
    MethodSummary& m = out.methods[s.text(0)];
    const int kmin = s.i32(5), kmax = s.i32(6);
    m.min_keyframes = m.clips == 0 ? kmin : std::min(m.min_keyframes, kmin);
    m.max_keyframes = std::max(m.max_keyframes, kmax);
    m.clips += s.i32(3);
    m.keyframes += s.i64(4);
    m.frames += s.i64(7);
    m.seconds += s.f64(8);
    m.versions.push_back(s.i32(1));
    m.params.push_back(s.text(2));
  }
  auto meta = all_meta();
  if (!meta.ok()) return meta.error();
  std::optional<double> index_rate;
  for (const auto& [key, value] : *meta) {
    const double v = std::strtod(value.c_str(), nullptr);
    if (key.rfind(meta_key::kThresholdPrefix, 0) == 0) {
      out.thresholds[key.substr(10)] = v;
    } else if (key.rfind(meta_key::kObjectThresholdPrefix, 0) == 0 &&
               key.find('.', 10) != std::string::npos) {
      // "threshold@<object>.<class>": the class is after the last dot (objects have none).
      const size_t dot = key.rfind('.');
      out.object_thresholds[key.substr(10, dot - 10)][key.substr(dot + 1)] = v;
    } else if (key == meta_key::kIndexRate) {
      // One rate for the whole database (the indexer refuses to mix them): every method's.
      index_rate = v;
    } else {
      out.meta[key] = value;
    }
  }
  if (index_rate)
    for (auto& [name, m] : out.methods) m.feature_rate = *index_rate;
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
