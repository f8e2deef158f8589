// Database::info: what a database holds, counted by the engine (no feature is decoded).
#include <bisector/recognizer/database.h>

#include <algorithm>
#include <cstdlib>

#include "database_impl.h"

namespace bisector::recognizer {

namespace {

// Clip, session and log counts.
Status count_rows(Database::Impl& impl, DatabaseInfo& out) {
  auto rows = [&](const char* sql, const char* what) -> Result<Rows> {
    auto r = impl.q(sql);
    if (!r.ok()) return impl.err(what, r.error());
    return r;
  };
  auto c = rows(
      "SELECT k.method, c.label, COUNT(*) FROM clips c JOIN clip_keyframes k ON "
      "k.clip_id=c.id GROUP BY k.method, c.label ORDER BY k.method, c.label",
      "cannot count clips");
  if (!c.ok()) return c.error();
  for (const Row& s : *c) out.clips[s.text(0)][s.text(1)] = s.i32(2);
  auto se = rows("SELECT status, COUNT(*) FROM sessions GROUP BY status", "cannot count sessions");
  if (!se.ok()) return se.error();
  for (const Row& s : *se)
    (s.text(0) == "indexed" ? out.sessions_indexed : out.sessions_failed) += s.i32(1);
  auto lg =
      rows("SELECT COUNT(*), COUNT(promoted_clip_id), COUNT(rejected_at) FROM interaction_log",
           "cannot count the log");
  if (!lg.ok()) return lg.error();
  if (!lg->empty()) {
    out.log_entries = (*lg)[0].i32(0);
    out.log_promoted = (*lg)[0].i32(1);
    out.log_rejected = (*lg)[0].i32(2);
  }
  auto bo = rows("SELECT label, object, COUNT(*) FROM clips GROUP BY label, object",
                 "cannot count clips per object");
  if (!bo.ok()) return bo.error();
  for (const Row& s : *bo) {
    out.clips_by_object[s.text(0)][s.text(1)] = s.i32(2);
    out.clip_count += s.i32(2);
  }
  return {};
}

// Per method: key-frame counts from the stored times (8 bytes each).
Status summarise_methods(Database::Impl& impl, DatabaseInfo& out) {
  auto km = impl.q(
      "SELECT k.method, k.method_version, k.method_params, COUNT(*), "
      "SUM(length(k.keyframe_times) / 8), MIN(length(k.keyframe_times) / 8), "
      "MAX(length(k.keyframe_times) / 8), SUM(k.frames), SUM(c.end_time - c.start_time) "
      "FROM clip_keyframes k JOIN clips c ON c.id = k.clip_id "
      "GROUP BY k.method, k.method_version, k.method_params "
      "ORDER BY k.method, k.method_version, k.method_params");
  if (!km.ok()) return impl.err("cannot summarise key-frames", km.error());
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
  return {};
}

// The meta entries sorted into thresholds, the index rate and the rest.
void sort_meta(const std::map<std::string, std::string>& meta, DatabaseInfo& out) {
  const size_t plain = std::string_view(meta_key::kThresholdPrefix).size();
  const size_t per_object = std::string_view(meta_key::kObjectThresholdPrefix).size();
  std::optional<double> index_rate;
  for (const auto& [key, value] : meta) {
    const double v = std::strtod(value.c_str(), nullptr);
    if (key.rfind(meta_key::kThresholdPrefix, 0) == 0) {
      out.thresholds[key.substr(plain)] = v;
    } else if (key.rfind(meta_key::kObjectThresholdPrefix, 0) == 0 &&
               key.find('.', per_object) != std::string::npos) {
      // "threshold@<object>.<class>": the class is after the last dot (objects have none).
      const size_t dot = key.rfind('.');
      out.object_thresholds[key.substr(per_object, dot - per_object)][key.substr(dot + 1)] = v;
    } else if (key == meta_key::kIndexRate) {
      // One rate for the whole database (the indexer refuses to mix them): every method's.
      index_rate = v;
    } else {
      out.meta[key] = value;
    }
  }
  if (index_rate)
    for (auto& [name, m] : out.methods) m.feature_rate = *index_rate;
}

}  // namespace

Result<DatabaseInfo> Database::info() {
  DatabaseInfo out;
  out.schema_version = impl_->version;
  if (auto s = count_rows(*impl_, out); !s.ok()) return s.error();
  if (auto s = summarise_methods(*impl_, out); !s.ok()) return s.error();
  auto meta = all_meta();
  if (!meta.ok()) return meta.error();
  sort_meta(*meta, out);
  // A rate recorded for a method whose clips are all gone says nothing about the database.
  for (auto it = out.methods.begin(); it != out.methods.end();)
    it = it->second.clips == 0 ? out.methods.erase(it) : std::next(it);
  return out;
}

}  // namespace bisector::recognizer
