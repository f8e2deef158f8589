// The interaction log of the database (database.h): what the live pipeline logged, and the
// reviewer's verdict on each entry: promoted to a labelled clip, or rejected. Both verdicts are
// final and exclusive, and both only mark the entry: nothing is ever deleted from the log.
#include <bisector/recognizer/database.h>
#include <bisector/recognizer/methods.h>

#include "database_impl.h"

namespace bisector::recognizer {

namespace {

// Each state: its name, and the rows of the log in it.
struct StateRow {
  LogState state;
  const char* name;
  const char* where;
};
constexpr StateRow kStates[] = {
    {LogState::logged, "logged", "WHERE promoted_clip_id IS NULL AND rejected_at IS NULL "},
    {LogState::promoted, "promoted", "WHERE promoted_clip_id IS NOT NULL "},
    {LogState::rejected, "rejected", "WHERE rejected_at IS NOT NULL "},
};
const StateRow& row_of(LogState s) {
  for (const StateRow& r : kStates)
    if (r.state == s) return r;
  return kStates[0];
}

}  // namespace

LogState log_state(const LoggedInteraction& e) {
  if (e.promoted_clip) return LogState::promoted;
  if (e.rejected_at) return LogState::rejected;
  return LogState::logged;
}

const char* to_string(LogState s) { return row_of(s).name; }

std::optional<LogState> parse_log_state(std::string_view name) {
  for (const StateRow& r : kStates)
    if (name == r.name) return r.state;
  return std::nullopt;
}

namespace {

// A logged interaction's key-frames as a clip of class `label` of its method.
ClipRecord clip_of(const LoggedInteraction& e, const std::string& label) {
  const auto method = make_method(e.method, PipelineConfig{});
  ClipRecord c;
  c.label = label, c.session_path = e.source, c.segment = -1;
  c.frame_begin = e.frame_begin, c.frame_end = e.frame_end, c.start = e.start, c.end = e.end;
  ClipKeyframes k;
  k.method = e.method, k.method_version = method->version(), k.method_params = method->params();
  for (size_t i = 0; i < e.keyframes.size(); ++i) {
    k.indices.push_back(static_cast<int>(i));
    k.times.push_back(e.keyframes[i].time);
    k.blobs.push_back(encode_frame_feature(e.keyframes[i]));
  }
  k.frames = static_cast<int>(e.keyframes.size());
  c.keyframes.push_back(std::move(k));
  return c;
}

}  // namespace

// Inside a write transaction: entry `log_id`, which must still be awaiting a verdict (`verb`
// names what was refused: "promoted", "rejected").
Result<LoggedInteraction> Database::Impl::undecided_log(int64_t log_id, const char* verb) {
  const std::string which = "logged interaction " + std::to_string(log_id);
  auto r = q(std::string(kLogColumns) + "WHERE id=?", {log_id});
  if (!r.ok()) return err("cannot read the interaction log", r.error());
  if (r->empty()) return err("no logged interaction with id " + std::to_string(log_id));
  auto e = read_log((*r)[0]);
  if (!e.ok()) return e.error();
  if (e->promoted_clip)
    return err(which + " cannot be " + verb + ": it was already promoted to clip " +
               std::to_string(*e->promoted_clip));
  if (e->rejected_at)
    return err(which + " cannot be " + verb + ": it was already rejected" +
               (e->reject_reason.empty() ? std::string() : " (" + e->reject_reason + ")"));
  return e;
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
      return impl_->err("cannot log an interaction",
                        r.ok() ? Error{"key vanished", {}, {}, {}} : r.error());
    return (*r)[0].i64(0);
  });
}

Result<std::vector<LoggedInteraction>> Database::list_log(int limit,
                                                          std::optional<LogState> state) {
  const std::string sql = std::string(kLogColumns) + (state ? row_of(*state).where : "") +
                          "ORDER BY id DESC" + (limit > 0 ? " LIMIT " + std::to_string(limit) : "");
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
    auto e = impl_->undecided_log(log_id, "promoted");
    if (!e.ok()) return e.error();
    auto id = impl_->insert_clip(clip_of(*e, label), unix_now());
    if (!id.ok()) return id;
    auto u = impl_->q("UPDATE interaction_log SET promoted_clip_id=? WHERE id=?", {*id, log_id});
    if (!u.ok()) return impl_->err("cannot mark the log entry promoted", u.error());
    return id;
  });
}

Status Database::reject_logged(int64_t log_id, const std::string& reason) {
  return impl_->write([&]() -> Status {
    auto e = impl_->undecided_log(log_id, "rejected");
    if (!e.ok()) return e.error();
    auto u = impl_->q("UPDATE interaction_log SET rejected_at=?, reject_reason=? WHERE id=?",
                      {unix_now(), reason, log_id});
    if (!u.ok())
      return impl_->err("cannot mark logged interaction " + std::to_string(log_id) + " rejected",
                        u.error());
    return {};
  });
}

}  // namespace bisector::recognizer
