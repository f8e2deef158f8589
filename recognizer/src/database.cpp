// The interaction database's logic, written once over sql.h for both engines: an SQLite file
// (the embedded default) or a PostgreSQL server (a postgresql:// URI). Same schema, same
// migrations, same answers; the SQL below is the common dialect of both (ON CONFLICT upserts,
// RETURNING ids), only the table definitions differ in their type names.
//
// Schema (version in meta.schema_version; SQLite mirrors it in PRAGMA user_version):
//   meta(key, value)                 schema_version, and the keys of meta_key:: (database.h)
//   sessions(hash, path, status, error, clips, indexed_at)
//   clips(id, label, object, session_path, session_hash, segment, frame_begin, frame_end,
//         start_time, end_time, created_at)
//   clip_keyframes(clip_id, method, method_version, method_params, frames, skipped_invalid,
//         keyframe_indices i32[], keyframe_times f64[], keyframe_features pack_blobs)
//   interaction_log(id, label, start_time, end_time, score, best_clip_id, source, frame_begin,
//         frame_end, method, keyframe_features, created_at, promoted_clip_id,
//         event_key UNIQUE,      (schema 2)
//         rejected_at, reject_reason)  (schema 3)
//
// This file: opening and migrating, sessions and clips, meta and thresholds. The log is
// database_log.cpp, info() database_info.cpp.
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
  return std::string(kThresholdsMadeFromPrefix) + (object.empty() ? "" : object + ".") + "clip_count";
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
