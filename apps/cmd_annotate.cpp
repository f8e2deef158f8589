// `bisector annotate SESSION ...`: add, list and remove labelled segments of a session by
// appending records (samples are never rewritten).
#include <bisector/replay/session.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.h"

namespace bisector::apps {
namespace {

struct AnnotateArgs {
  std::string session;
  std::vector<std::string> segment;
  std::string object;
  bool list = false;
  int64_t remove = -1;
};

// "12.5" = seconds into the recording; "f:120" = the host time of device frame 120.
double parse_time(const std::string& text, const replay::Session& s, const std::string& path) {
  auto fail = [&](const std::string& why) {
    throw BisectorError(Error{"bad segment time '" + text + "': " + why, path, {}, {}});
  };
  if (text.rfind("f:", 0) == 0) {
    uint64_t frame = 0;
    const char* b = text.data() + 2;
    const char* e = text.data() + text.size();
    const auto [p, ec] = std::from_chars(b, e, frame);
    if (ec != std::errc() || p != e || b == e) fail("f: needs a whole frame number");
    for (const SensorSample& x : s.samples)
      if (x.frame_no == frame) return x.host_time;
    if (s.samples.empty()) fail("the session has no samples");
    fail("no frame " + std::to_string(frame) + " in the session (frames " +
         std::to_string(s.samples.front().frame_no) + " .. " +
         std::to_string(s.samples.back().frame_no) + ")");
  }
  double sec = 0.0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), sec);
  if (ec != std::errc() || p != text.data() + text.size() || text.empty() || !std::isfinite(sec))
    fail("expected seconds (e.g. 12.5) or f:FRAME");
  return replay::session_start(s) + sec;
}

void list(const replay::ReadSession& rs) {
  const replay::Session& s = rs.session;
  const double t0 = replay::session_start(s);
  if (s.annotations.empty()) {
    std::printf("no segments in %s\n", rs.path.c_str());
    return;
  }
  std::printf("%5s %10s %10s  %-16s %s\n", "id", "start_s", "end_s", "class", "object");
  for (const auto& a : s.annotations)
    std::printf("%5u %10.3f %10.3f  %-16s %s\n", a.id, a.start - t0, a.end - t0, a.label.c_str(),
                a.object.c_str());
}

void run_annotate(const AnnotateArgs& a) {
  const int actions = int(!a.segment.empty()) + int(a.list) + int(a.remove >= 0);
  if (actions != 1)
    throw BisectorError("annotate: give exactly one of --segment, --list, --remove");
  auto rs = replay::read_session(a.session);
  if (!rs.ok()) throw BisectorError(rs.error());
  if (a.list) {
    list(*rs);
    if (rs->damage)
      std::printf("warning: damaged at byte %llu: %s\n", (unsigned long long)rs->damage->offset,
                  rs->damage->reason.c_str());
    return;
  }
  if (a.remove >= 0) {
    if (a.remove > int64_t(UINT32_MAX)) throw BisectorError("annotate: no such annotation id");
    const Status st = replay::remove_annotation(a.session, uint32_t(a.remove));
    if (!st.ok()) throw BisectorError(st.error());
    std::printf("removed segment #%lld from %s\n", (long long)a.remove, a.session.c_str());
    return;
  }
  replay::Annotation an;
  an.start = parse_time(a.segment[0], rs->session, a.session);
  an.end = parse_time(a.segment[1], rs->session, a.session);
  an.label = a.segment[2];
  an.object = a.object;
  if (an.end < an.start)
    throw BisectorError(
        Error{"segment ends (" + a.segment[1] + ") before it starts (" + a.segment[0] + ")",
              a.session,
              {},
              {}});
  auto id = replay::append_annotation(a.session, an);
  if (!id.ok()) throw BisectorError(id.error());
  const double t0 = replay::session_start(rs->session);
  std::printf("added segment #%u: %.3f .. %.3f s  %s%s%s\n", *id, an.start - t0, an.end - t0,
              an.label.c_str(), an.object.empty() ? "" : "  object ", an.object.c_str());
}

}  // namespace

void register_annotate(CLI::App& app) {
  auto a = std::make_shared<AnnotateArgs>();
  auto* cmd = app.add_subcommand(
      "annotate",
      "Label what a session holds: add a segment (START END CLASS), list the segments, or "
      "remove one. Changes are appended to the file; samples are never rewritten");
  cmd->add_option("SESSION", a->session, "The session file (.bsn) to label")->required();
  cmd->add_option("--segment", a->segment,
                  "START END CLASS: add a labelled segment. Times are seconds into the "
                  "recording (from its first sample, e.g. 12.5) or f:N for the time of device "
                  "frame N. CLASS is the interaction: pick_up, put_down, hold, step_over, or "
                  "other:NAME")
      ->expected(3);
  cmd->add_option("--object", a->object, "With --segment: the object involved (e.g. box)");
  cmd->add_flag("--list", a->list, "List the segments (id, start and end s, class, object)");
  cmd->add_option("--remove", a->remove, "Remove segment N (the id --list shows)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([a] { run_annotate(*a); });
}

}  // namespace bisector::apps
