// Comparing two databases record by record (what `bisector db diff` prints).
#include <bisector/recognizer/merge.h>

#include <fmt/format.h>

#include <map>

namespace bisector::recognizer {
namespace {

class Diff {
 public:
  explicit Diff(size_t limit) : limit_(limit) {}
  void add(std::string line) {
    if (limit_ == 0 || lines_.size() < limit_)
      lines_.push_back(std::move(line));
    else
      more_ = true;
  }
  template <typename T>
  void field(const std::string& what, const char* name, const T& a, const T& b) {
    if (!(a == b)) add(fmt::format("{}: {} differs: {} vs {}", what, name, show(a), show(b)));
  }
  std::vector<std::string> lines() && {
    if (more_) lines_.push_back("(more differences not shown)");
    return std::move(lines_);
  }

 private:
  static std::string show(const std::string& s) { return "'" + s + "'"; }
  template <typename T>
  static std::string show(const T& v) {
    if constexpr (requires { v.size(); }) {
      return fmt::format("{} values", v.size());
    } else {
      return fmt::format("{}", v);
    }
  }
  size_t limit_;
  bool more_ = false;
  std::vector<std::string> lines_;
};

void compare_clip(Diff& d, const ClipRecord& a, const ClipRecord& b) {
  const std::string what =
      fmt::format("clip {} ({}, {} segment {})", a.id, a.label, a.session_path, a.segment);
  d.field(what, "id", a.id, b.id);
  d.field(what, "label", a.label, b.label);
  d.field(what, "object", a.object, b.object);
  d.field(what, "session_path", a.session_path, b.session_path);
  d.field(what, "session_hash", a.session_hash, b.session_hash);
  d.field(what, "segment", a.segment, b.segment);
  d.field(what, "frame_begin", a.frame_begin, b.frame_begin);
  d.field(what, "frame_end", a.frame_end, b.frame_end);
  d.field(what, "start", a.start, b.start);
  d.field(what, "end", a.end, b.end);
  d.field(what, "methods", a.keyframes.size(), b.keyframes.size());
  for (size_t m = 0; m < std::min(a.keyframes.size(), b.keyframes.size()); ++m) {
    const auto &x = a.keyframes[m], &y = b.keyframes[m];
    const std::string km = what + " method " + x.method;
    d.field(km, "method", x.method, y.method);
    d.field(km, "method_version", x.method_version, y.method_version);
    d.field(km, "method_params", x.method_params, y.method_params);
    d.field(km, "key-frame indices", x.indices, y.indices);
    d.field(km, "key-frame times", x.times, y.times);
    d.field(km, "key-frame features", x.blobs, y.blobs);
    d.field(km, "frames", x.frames, y.frames);
    d.field(km, "skipped_invalid", x.skipped_invalid, y.skipped_invalid);
  }
}

void compare_log(Diff& d, const LoggedInteraction& a, const LoggedInteraction& b) {
  const std::string what = fmt::format("logged interaction {}", a.id);
  d.field(what, "id", a.id, b.id);
  d.field(what, "label", a.label, b.label);
  d.field(what, "start", a.start, b.start);
  d.field(what, "end", a.end, b.end);
  d.field(what, "score", a.score, b.score);
  d.field(what, "best_clip", a.best_clip.value_or(-1), b.best_clip.value_or(-1));
  d.field(what, "source", a.source, b.source);
  d.field(what, "frame_begin", a.frame_begin, b.frame_begin);
  d.field(what, "frame_end", a.frame_end, b.frame_end);
  d.field(what, "method", a.method, b.method);
  d.field(what, "key-frames", a.keyframes.size(), b.keyframes.size());
  d.field(what, "promoted_clip", a.promoted_clip.value_or(-1), b.promoted_clip.value_or(-1));
  d.field(what, "state", std::string(to_string(log_state(a))), std::string(to_string(log_state(b))));
  d.field(what, "reject_reason", a.reject_reason, b.reject_reason);
}

template <typename K, typename V, typename F>
void compare_maps(Diff& d, const std::string& kind, const std::map<K, V>& a,
                  const std::map<K, V>& b, const std::string& an, const std::string& bn, F&& both) {
  for (const auto& [k, v] : a) {
    auto it = b.find(k);
    if (it == b.end())
      d.add(fmt::format("{}{} only in {}", kind, k, an));
    else
      both(k, v, it->second);
  }
  for (const auto& [k, v] : b)
    if (!a.count(k)) d.add(fmt::format("{}{} only in {}", kind, k, bn));
}

}  // namespace

Result<std::vector<std::string>> database_differences(Database& a, Database& b, size_t limit) {
  Diff d(limit);
  auto sa = a.sessions();
  if (!sa) return sa.error();
  auto sb = b.sessions();
  if (!sb) return sb.error();
  std::map<std::string, SessionRecord> ma, mb;
  for (auto& s : *sa) ma["session " + s.hash + " (" + s.path + ")"] = s;
  for (auto& s : *sb) mb["session " + s.hash + " (" + s.path + ")"] = s;
  compare_maps(d, "", ma, mb, a.path(), b.path(),
               [&](const std::string& k, const auto& x, const auto& y) {
                 d.field(k, "status", x.status, y.status);
                 d.field(k, "error", x.error, y.error);
                 d.field(k, "clips", x.clips, y.clips);
               });

  auto ca = a.all_clip_records();
  if (!ca) return ca.error();
  auto cb = b.all_clip_records();
  if (!cb) return cb.error();
  if (ca->size() != cb->size())
    d.add(fmt::format("{} clips in {}, {} in {}", ca->size(), a.path(), cb->size(), b.path()));
  for (size_t i = 0; i < std::min(ca->size(), cb->size()); ++i) compare_clip(d, (*ca)[i], (*cb)[i]);

  auto xa = a.all_meta();
  if (!xa) return xa.error();
  auto xb = b.all_meta();
  if (!xb) return xb.error();
  compare_maps(d, "meta ", *xa, *xb, a.path(), b.path(),
               [&](const std::string& k, const auto& x, const auto& y) {
                 d.field("meta " + k, "value", x, y);
               });

  auto la = a.list_log();
  if (!la) return la.error();
  auto lb = b.list_log();
  if (!lb) return lb.error();
  if (la->size() != lb->size())
    d.add(fmt::format("{} logged interactions in {}, {} in {}", la->size(), a.path(), lb->size(),
                      b.path()));
  for (size_t i = 0; i < std::min(la->size(), lb->size()); ++i) compare_log(d, (*la)[i], (*lb)[i]);
  return std::move(d).lines();
}

}  // namespace bisector::recognizer
