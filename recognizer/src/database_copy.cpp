// Database::copy_from: a whole database into an empty one, between the engines either way.
#include <map>

#include "database_impl.h"

namespace bisector::recognizer {

Result<CopyReport> Database::copy_from(Database& src) {
  auto info = this->info();
  if (!info.ok()) return info.error();
  if (info->clip_count > 0 || info->log_entries > 0 ||
      info->sessions_indexed + info->sessions_failed > 0)
    return impl_->err("the destination is not empty (copy into a new database)");
  auto sessions = src.sessions();
  if (!sessions.ok()) return sessions.error();
  auto clips = src.all_clip_records();
  if (!clips.ok()) return clips.error();
  auto meta = src.all_meta();
  if (!meta.ok()) return meta.error();
  auto log_rows = src.impl_->q(std::string(kLogColumns) + "ORDER BY id");
  if (!log_rows.ok()) return src.impl_->err("cannot read the interaction log", log_rows.error());
  CopyReport rep;
  auto st = impl_->write([&]() -> Result<int> {
    // Sessions keep their indexed_at; clips and log entries keep their ids (the log refers to
    // clips by id) and their created_at, log entries their rejection.
    auto srows = src.impl_->q("SELECT hash, path, status, error, clips, indexed_at FROM sessions");
    if (!srows.ok()) return src.impl_->err("cannot read sessions", srows.error());
    for (const Row& s : *srows) {
      auto w = impl_->q("INSERT INTO sessions(hash, path, status, error, clips, indexed_at) "
                        "VALUES(?,?,?,?,?,?)",
                        {s.text(0), s.text(1), s.text(2), s.text(3), s.i64(4), s.f64(5)});
      if (!w.ok()) return impl_->err("cannot copy a session", w.error());
    }
    auto created = src.impl_->q("SELECT id, created_at FROM clips ORDER BY id");
    if (!created.ok()) return src.impl_->err("cannot read clips", created.error());
    std::map<int64_t, double> when;
    for (const Row& r : *created) when[r.i64(0)] = r.f64(1);
    for (const auto& c : *clips) {
      auto id = impl_->insert_clip(c, when[c.id], true);
      if (!id.ok()) return id.error();
    }
    for (const Row& s : *log_rows) {
      auto w = impl_->q(
          "INSERT INTO interaction_log(id, label, start_time, end_time, score, best_clip_id, "
          "source, frame_begin, frame_end, method, keyframe_features, created_at, "
          "promoted_clip_id, event_key, rejected_at, reject_reason) "
          "VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
          {s.i64(0), s.text(1), s.f64(2), s.f64(3), s.f64(4),
           s.null(5) ? sql::Value{} : sql::Value{s.i64(5)}, s.text(6), s.i64(7), s.i64(8),
           s.text(9), s.blob(10), s.f64(11), s.null(12) ? sql::Value{} : sql::Value{s.i64(12)},
           s.null(13) ? sql::Value{new_interaction_key()} : sql::Value{s.text(13)},
           s.null(14) ? sql::Value{} : sql::Value{s.f64(14)},
           s.null(15) ? sql::Value{} : sql::Value{s.text(15)}});
      if (!w.ok()) return impl_->err("cannot copy log entry " + s.text(0), w.error());
    }
    for (const auto& [k, v] : *meta) {
      auto w = impl_->q("INSERT INTO meta(key, value) VALUES(?,?) "
                        "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                        {k, v});
      if (!w.ok()) return impl_->err("cannot copy meta " + k, w.error());
    }
    for (const char* t : {"clips", "interaction_log"})
      if (auto s = impl_->conn->ids_inserted(t); !s.ok()) return s.error();
    return 0;
  });
  if (!st.ok()) return st.error();
  rep.sessions = static_cast<int>(sessions->size());
  rep.clips = static_cast<int>(clips->size());
  rep.log_entries = static_cast<int>(log_rows->size());
  rep.meta = static_cast<int>(meta->size());
  return rep;
}

}  // namespace bisector::recognizer
