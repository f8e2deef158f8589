// `bisector info FILE`: what a session holds (sensors, timing, data quality, segments,
// damage), as text or JSON.
#include <bisector/replay/session.h>

#include <toml++/toml.h>

#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.h"

namespace bisector::apps {
namespace {

using replay::ReadSession;
using replay::SessionSummary;

toml::table to_table(const ReadSession& rs, const SessionSummary& sum) {
  const replay::Session& s = rs.session;
  const double t0 = replay::session_start(s);
  toml::table extra;
  for (const auto& [k, v] : s.metadata.extra) extra.insert(k, v);
  toml::array sensors;
  for (const auto& sn : sum.sensors) {
    toml::table st;
    for (size_t i = 0; i < sn.status.size(); ++i)
      st.insert(std::string(status_name(SensorStatus(i))), int64_t(sn.status[i]));
    sensors.push_back(toml::table{{"id", int64_t(sn.id)},
                                  {"on", sn.on},
                                  {"samples", int64_t(sn.samples)},
                                  {"status", std::move(st)}});
  }
  toml::table events;
  for (const auto& [k, n] : sum.events) events.insert(k, int64_t(n));
  toml::array segments;
  for (const auto& a : s.annotations)
    segments.push_back(toml::table{{"id", int64_t(a.id)},
                                   {"start", a.start - t0},
                                   {"end", a.end - t0},
                                   {"host_start", a.start},
                                   {"host_end", a.end},
                                   {"class", a.label},
                                   {"object", a.object}});
  toml::table t{{"path", rs.path},
                {"format_version", int64_t(s.format_version)},
                {"subject", s.metadata.subject},
                {"object", s.metadata.object},
                {"notes", s.metadata.notes},
                {"extra", std::move(extra)},
                {"rig", s.rig.name},
                {"nominal_rate", sum.nominal_rate},
                {"measured_rate", sum.measured_rate},
                {"first_time", sum.first_time},
                {"last_time", sum.last_time},
                {"duration", sum.duration},
                {"samples", int64_t(sum.samples)},
                {"frames", int64_t(sum.frames)},
                {"first_frame", int64_t(sum.first_frame)},
                {"last_frame", int64_t(sum.last_frame)},
                {"missing_samples", int64_t(sum.missing_samples)},
                {"frame_gaps", int64_t(sum.frame_gaps)},
                {"dropped_frames", int64_t(sum.dropped_frames)},
                {"sensors", std::move(sensors)},
                {"events", std::move(events)},
                {"segments", std::move(segments)}};
  if (rs.damage)
    t.insert("damage",
             toml::table{{"offset", int64_t(rs.damage->offset)}, {"reason", rs.damage->reason}});
  return t;
}

void print_text(const ReadSession& rs, const SessionSummary& sum) {
  const replay::Session& s = rs.session;
  const double t0 = replay::session_start(s);
  std::printf("session    %s (format %u)\n", rs.path.c_str(), unsigned(s.format_version));
  std::printf("subject    %s\nobject     %s\n", s.metadata.subject.c_str(),
              s.metadata.object.c_str());
  if (!s.metadata.notes.empty()) std::printf("notes      %s\n", s.metadata.notes.c_str());
  for (const auto& [k, v] : s.metadata.extra) std::printf("  %s = %s\n", k.c_str(), v.c_str());
  std::printf("rig        %s (%zu sensors)\n", s.rig.name.c_str(), s.rig.sensor_ids().size());
  std::printf("rate       %.3f Hz nominal, %.3f Hz measured\n", sum.nominal_rate,
              sum.measured_rate);
  std::printf("duration   %.3f s (host time %.6f .. %.6f)\n", sum.duration, sum.first_time,
              sum.last_time);
  std::printf("samples    %llu in %llu frames (frame_no %llu .. %llu)\n",
              (unsigned long long)sum.samples, (unsigned long long)sum.frames,
              (unsigned long long)sum.first_frame, (unsigned long long)sum.last_frame);
  std::printf(
      "dropped    %llu samples missing from frames, %llu frames skipped by the frame "
      "counter, %llu frames reported dropped\n",
      (unsigned long long)sum.missing_samples, (unsigned long long)sum.frame_gaps,
      (unsigned long long)sum.dropped_frames);
  std::printf("sensors\n  %4s  %-18s %9s %9s %9s %9s %9s %9s\n", "id", "on", "samples", "ok",
              "missing", "out_range", "distorted", "invalid");
  for (const auto& sn : sum.sensors)
    std::printf("  %4u  %-18s %9llu %9llu %9llu %9llu %9llu %9llu\n", unsigned(sn.id),
                sn.on.c_str(), (unsigned long long)sn.samples, (unsigned long long)sn.status[0],
                (unsigned long long)sn.status[1], (unsigned long long)sn.status[2],
                (unsigned long long)sn.status[3], (unsigned long long)sn.status[4]);
  std::printf("events     %s\n", sum.events.empty() ? "none" : "");
  for (const auto& [k, n] : sum.events)
    std::printf("  %-16s %llu\n", k.c_str(), (unsigned long long)n);
  std::printf("segments   %zu\n", s.annotations.size());
  for (const auto& a : s.annotations)
    std::printf("  #%-4u %10.3f .. %10.3f s  %s%s%s\n", a.id, a.start - t0, a.end - t0,
                a.label.c_str(), a.object.empty() ? "" : "  object ", a.object.c_str());
  if (rs.damage)
    std::printf("damage     at byte %llu: %s (everything before it was read)\n",
                (unsigned long long)rs.damage->offset, rs.damage->reason.c_str());
  else
    std::printf("damage     none\n");
}

}  // namespace

void register_info(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "info",
      "Show what a session file holds: sensors with sample counts and statuses, rate, "
      "duration, frames, dropped samples and frames, source events, labelled "
      "segments, and any damage found at the end of the file");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *file, "The session file (.bsn) to describe")->required();
  cmd->add_flag("--json", *json, "Print one JSON object instead of the text report");
  cmd->callback([file, json] {
    auto rs = replay::read_session(*file);
    if (!rs.ok()) throw BisectorError(rs.error());
    const SessionSummary sum = replay::summarize(rs->session);
    if (*json) {
      std::cout << toml::json_formatter{to_table(*rs, sum)} << "\n";
    } else {
      print_text(*rs, sum);
    }
  });
}

}  // namespace bisector::apps
