// Merging the parts of a sharded index: every check first, then the sessions in path order.
#include <bisector/recognizer/merge.h>
#include <bisector/recognizer/shard.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

namespace bisector::recognizer {
namespace {

using MethodSet = std::map<std::string, std::pair<int, std::string>>;  // method -> version, params

struct Part {
  std::string path;
  std::vector<SessionRecord> sessions;
  std::map<std::string, std::vector<ClipRecord>> clips;  // session hash -> its clips, id order
  std::map<std::string, std::string> meta;
  MethodSet methods;
};

Error at(const std::string& where, std::string message) {
  return Error{std::move(message), where, {}, {}};
}

// Made from one part's clips, so stale in the merge (load_recognizer recomputes them).
bool is_threshold_key(const std::string& k) {
  return k.rfind(meta_key::kThresholdPrefix, 0) == 0 ||
         k.rfind(meta_key::kObjectThresholdPrefix, 0) == 0 ||
         k.rfind(meta_key::kThresholdsMadeFromPrefix, 0) == 0;
}

std::string describe(const MethodSet& m) {
  std::string s;
  for (const auto& [name, vp] : m)
    s += fmt::format("{}{} v{} '{}'", s.empty() ? "" : ", ", name, vp.first, vp.second);
  return s.empty() ? "none" : s;
}

Result<Part> read_part(const std::string& path) {
  std::error_code ec;
  if (!Database::is_server_target(path) && !std::filesystem::is_regular_file(path, ec))
    return at(path, "no such database (one of the parts to merge)");
  auto db = Database::open_read_only(path);
  if (!db) return db.error();
  Part p;
  p.path = path;
  auto sessions = db->sessions();
  if (!sessions) return sessions.error();
  p.sessions = std::move(*sessions);
  auto meta = db->all_meta();
  if (!meta) return meta.error();
  p.meta = std::move(*meta);
  auto info = db->info();
  if (!info) return info.error();
  if (info->log_entries > 0)
    return at(path,
              fmt::format("{} logged interactions: a part of an index has none (merge takes what "
                          "`bisector index` makes)",
                          info->log_entries));
  std::set<std::string> indexed;
  for (const auto& s : p.sessions)
    if (s.status == "indexed") indexed.insert(s.hash);
  auto clips = db->all_clip_records();
  if (!clips) return clips.error();
  for (auto& c : *clips) {
    if (c.segment < 0 || !indexed.count(c.session_hash))
      return at(path, fmt::format(
                          "clip {} ({}) belongs to no indexed session of this part (promoted from "
                          "the log?): merge takes what `bisector index` makes",
                          c.id, c.label));
    for (const auto& k : c.keyframes) {
      const auto vp = std::make_pair(k.method_version, k.method_params);
      auto [it, fresh] = p.methods.emplace(k.method, vp);
      if (!fresh && it->second != vp)
        return at(path, fmt::format(
                            "method {} is stored as v{} '{}' and as v{} '{}' (re-indexed in part?)",
                            k.method, it->second.first, it->second.second, vp.first, vp.second));
    }
    p.clips[c.session_hash].push_back(std::move(c));
  }
  return p;
}

// Parts of a sharded index must be parts 0..N-1 of one N, each once.
Status check_shards(const std::vector<Part>& parts) {
  std::map<int, std::string> seen;
  int count = 0;
  std::string count_from;
  for (const auto& p : parts) {
    auto it = p.meta.find(kShardMetaKey);
    if (it == p.meta.end()) continue;
    auto s = parse_shard(it->second);
    if (!s) return at(p.path, "meta " + std::string(kShardMetaKey) + ": " + s.error().message);
    if (count && s->count != count)
      return at(p.path,
                fmt::format("part {} of a {}-part index, but {} is of a {}-part index (parts of "
                            "two shardings)",
                            it->second, s->count, count_from, count));
    count = s->count, count_from = p.path;
    if (auto [old, fresh] = seen.emplace(s->index, p.path); !fresh)
      return at(p.path, fmt::format("part {} again (also {})", it->second, old->second));
  }
  if (count && static_cast<int>(seen.size()) != count) {
    std::string missing;
    for (int i = 0; i < count; ++i)
      if (!seen.count(i)) missing += fmt::format("{}{}/{}", missing.empty() ? "" : ", ", i, count);
    return at(count_from,
              fmt::format("a part of a {}-part index, but part(s) {} are not given (every "
                          "part 0..{} once; an empty part is a database too)",
                          count, missing, count - 1));
  }
  return {};
}

// Meta entries (key -> value, first part with it) every part that has them agrees on; shard and
// threshold entries aside.
using AgreedMeta = std::map<std::string, std::pair<std::string, std::string>>;
Result<AgreedMeta> agreed_meta(const std::vector<Part>& parts, std::vector<std::string>& notes) {
  AgreedMeta meta;
  for (const auto& p : parts) {
    bool thresholds = false;
    for (const auto& [k, v] : p.meta) {
      if (k == kShardMetaKey) continue;
      if (is_threshold_key(k)) {
        thresholds = true;
        continue;
      }
      auto [it, fresh] = meta.emplace(k, std::make_pair(v, p.path));
      if (!fresh && it->second.first != v)
        return at(p.path,
                  fmt::format("meta {} is '{}' here but '{}' in {}: the parts of one index agree "
                              "(same --rate, --config and methods)",
                              k, v, it->second.first, it->second.second));
    }
    if (thresholds)
      notes.push_back(p.path +
                      ": class thresholds made from this part's clips only: not copied "
                      "(computed from all clips on first use)");
  }
  return meta;
}

Status same_methods(const std::vector<Part>& parts) {
  const Part* ref = nullptr;
  for (const auto& p : parts) {
    if (p.methods.empty()) continue;
    if (ref && p.methods != ref->methods)
      return at(p.path,
                fmt::format("methods {} here but {} in {}: the parts of one index agree (same "
                            "--methods, --config and bisector version)",
                            describe(p.methods), describe(ref->methods), ref->path));
    if (!ref) ref = &p;
  }
  return {};
}

// Every session of every part once, in the order `bisector index` inserts them: by path.
using SessionOrder = std::vector<std::pair<const SessionRecord*, const Part*>>;
Result<SessionOrder> path_order(const std::vector<Part>& parts) {
  SessionOrder order;
  std::map<std::string, const Part*> owner;
  for (const auto& p : parts)
    for (const auto& s : p.sessions) {
      if (auto [it, fresh] = owner.emplace(s.hash, &p); !fresh)
        return at(p.path,
                  fmt::format("session {} ({}) is in {} too: the parts overlap (parts of two "
                              "shardings, or one part given twice?)",
                              s.hash, s.path, it->second->path));
      order.emplace_back(&s, &p);
    }
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first->path, a.first->hash) < std::tie(b.first->path, b.first->hash);
  });
  return order;
}

// An empty output, whose meta (if any) agrees with the parts'; returns its meta.
Result<std::map<std::string, std::string>> check_output(Database& out, const AgreedMeta& meta) {
  auto have = out.sessions();
  if (!have) return have.error();
  auto info = out.info();
  if (!info) return info.error();
  if (!have->empty() || info->clip_count > 0)
    return at(out.path(),
              fmt::format("the output holds {} sessions and {} clips already: merge writes into "
                          "a new or empty database",
                          have->size(), info->clip_count));
  auto out_meta = out.all_meta();
  if (!out_meta) return out_meta.error();
  for (const auto& [k, vp] : meta) {
    auto it = out_meta->find(k);
    if (it != out_meta->end() && it->second != vp.first)
      return at(out.path(), fmt::format("the output's meta {} is '{}', the parts' '{}' (from {})",
                                        k, it->second, vp.first, vp.second));
  }
  return out_meta;
}

}  // namespace

Result<MergeReport> merge_databases(const std::vector<std::string>& paths,
                                    const std::string& output) {
  if (paths.empty()) return at(output, "no parts to merge into");
  std::vector<Part> parts;
  for (const auto& path : paths) {
    auto p = read_part(path);
    if (!p) return p.error();
    parts.push_back(std::move(*p));
  }
  MergeReport rep;
  rep.parts = static_cast<int>(parts.size());
  auto meta = agreed_meta(parts, rep.notes);
  if (!meta) return meta.error();
  if (auto st = same_methods(parts); !st) return st.error();
  if (auto st = check_shards(parts); !st) return st.error();
  auto order = path_order(parts);
  if (!order) return order.error();

  auto opened = Database::open(output);  // only now: a refused part leaves no empty output behind
  if (!opened) return opened.error();
  Database& out = *opened;
  auto out_meta = check_output(out, *meta);
  if (!out_meta) return out_meta.error();

  for (const auto& [k, vp] : *meta)
    if (!out_meta->count(k))
      if (auto st = out.set_meta(k, vp.first); !st) return st.error();
  static const std::vector<ClipRecord> kNone;
  // As `bisector index`: one transaction per session, in path order, so clip ids are the same.
  for (const auto& [s, p] : *order) {
    auto it = p->clips.find(s->hash);
    const auto& clips = it == p->clips.end() ? kNone : it->second;
    auto ids = out.add_session(*s, clips);
    if (!ids) return ids.error();
    ++rep.sessions;
    rep.failed += s->status == "failed";
    rep.clips += static_cast<int>(clips.size());
  }
  return rep;
}

}  // namespace bisector::recognizer
