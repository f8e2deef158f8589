// The one table of source kinds behind open_source(): replay's row, then the drivers' own. Register kinds here explicitly (no static
// constructors): one row per spec prefix.
#include <bisector/live/sources.h>

#include <bisector/drivers/open.h>
#include <bisector/replay/replay_source.h>

#include <filesystem>

namespace bisector::live {
namespace {

Result<std::unique_ptr<drivers::Source>> open_replay_kind(const std::string& spec) {
  auto r = replay::open_replay(spec);
  if (!r.ok()) return r.error();
  return std::unique_ptr<drivers::Source>(std::move(r.value()));
}

}  // namespace

const std::vector<SourceKind>& source_kinds() {
  // replay: first, then the hardware drivers' own table (drivers/src/open.cpp): one table of
  // driver kinds, so the two can never drift apart.
  static const std::vector<SourceKind> kinds = [] {
    std::vector<SourceKind> k = {
        {"replay:",
         "replay:FILE[?factor=F&start=S&end=E&loop=1&live=1]  a recorded session (factor 1 real "
         "time, 0 as fast as possible; start/end in s into the recording; live=1 treats it as "
         "hardware: frames the features cannot keep up with are dropped and counted)",
         &open_replay_kind},
    };
    for (const auto& d : drivers::driver_source_kinds()) k.push_back({d.prefix, d.usage, d.open});
    return k;
  }();
  return kinds;
}

Result<std::unique_ptr<drivers::Source>> open_source(const std::string& spec) {
  for (const SourceKind& k : source_kinds())
    if (spec.rfind(k.prefix, 0) == 0) return k.open(spec);
  // A bare path (no "kind:" prefix, or a path that merely contains ':') is a session file.
  std::error_code ec;
  const auto q = spec.rfind('?');
  const std::string file = q == std::string::npos ? spec : spec.substr(0, q);
  if (std::filesystem::is_regular_file(file, ec)) return open_replay_kind("replay:" + spec);
  std::string known;
  for (const SourceKind& k : source_kinds()) known += (known.empty() ? "" : ", ") + std::string(k.prefix);
  return Error{"unknown source (known kinds: " + known + "; or the path of a session file)",
               spec, {}, {}};
}

RigConfig rig_for(const std::string& rig_path, const drivers::Source& source) {
  if (!rig_path.empty()) {
    auto r = load_rig(rig_path);
    if (!r) throw BisectorError(r.error());
    return *r;
  }
  if (auto r = source.rig()) return *r;
  return default_rig();
}

std::string source_usage() {
  std::string s;
  for (const SourceKind& k : source_kinds()) s += std::string(k.usage) + "\n";
  return s;
}

}  // namespace bisector::live
