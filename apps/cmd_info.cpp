// `bisector info FILE`: what a session holds (sensors, timing, data quality, segments,
// damage) or what an interaction database holds (clips per class and object, feature methods
// and their key-frames and rates, thresholds), as text or JSON. The file's first bytes say
// which it is.
#include <bisector/recognizer/database.h>
#include <bisector/replay/session.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "commands.h"

namespace bisector::apps {
namespace {

using replay::ReadSession;
using replay::SessionSummary;

using nlohmann::json;

// Keys sorted (json's std::map), as the toml++ formatter that wrote this before sorted them.
json to_json(const ReadSession& rs, const SessionSummary& sum) {
  const replay::Session& s = rs.session;
  const double t0 = replay::session_start(s);
  json extra = json::object();
  for (const auto& [k, v] : s.metadata.extra) extra[k] = v;
  json sensors = json::array();
  for (const auto& sn : sum.sensors) {
    json st = json::object();
    for (size_t i = 0; i < sn.status.size(); ++i)
      st[std::string(status_name(SensorStatus(i)))] = int64_t(sn.status[i]);
    sensors.push_back({{"id", int64_t(sn.id)},
                       {"on", sn.on},
                       {"samples", int64_t(sn.samples)},
                       {"status", std::move(st)}});
  }
  json events = json::object();
  for (const auto& [k, n] : sum.events) events[k] = int64_t(n);
  json segments = json::array();
  for (const auto& a : s.annotations)
    segments.push_back({{"id", int64_t(a.id)},
                        {"start", a.start - t0},
                        {"end", a.end - t0},
                        {"host_start", a.start},
                        {"host_end", a.end},
                        {"class", a.label},
                        {"object", a.object}});
  json t{{"path", rs.path},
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
    t["damage"] = {{"offset", int64_t(rs.damage->offset)}, {"reason", rs.damage->reason}};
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

// ---- interaction databases ------------------------------------------------------------

std::string fmt_rate(double hz) {
  char buf[48];
  if (hz <= 0)
    std::snprintf(buf, sizeof buf, "every frame");
  else
    std::snprintf(buf, sizeof buf, "%g Hz", hz);
  return buf;
}

template <typename T>
std::string joined(const std::vector<T>& v) {
  std::ostringstream s;
  for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  return s.str();
}

json to_json(const std::string& path, const recognizer::DatabaseInfo& in) {
  json clips = json::object();
  for (const auto& [label, by_obj] : in.clips_by_object) {
    json t = json::object();
    for (const auto& [obj, n] : by_obj) t[obj.empty() ? "(none)" : obj] = int64_t(n);
    clips[label] = std::move(t);
  }
  json methods = json::object();
  for (const auto& [name, m] : in.methods) {
    json versions = json::array(), params = json::array();
    for (int v : m.versions) versions.push_back(int64_t(v));
    for (const auto& p : m.params) params.push_back(p);
    json t{{"clips", int64_t(m.clips)},
           {"keyframes", int64_t(m.keyframes)},
           {"min_keyframes", int64_t(m.min_keyframes)},
           {"max_keyframes", int64_t(m.max_keyframes)},
           {"frames", int64_t(m.frames)},
           {"seconds", m.seconds},
           {"versions", std::move(versions)},
           {"params", std::move(params)}};
    if (m.feature_rate) t["feature_rate"] = *m.feature_rate;
    methods[name] = std::move(t);
  }
  auto thr = [](const std::map<std::string, double>& m) {
    json t = json::object();
    for (const auto& [l, v] : m) t[l] = v;
    return t;
  };
  json per_object = json::object();
  for (const auto& [obj, m] : in.object_thresholds) per_object[obj] = thr(m);
  json meta = json::object();
  for (const auto& [k, v] : in.meta) meta[k] = v;
  return json{{"path", path},
              {"type", "interaction database"},
              {"schema_version", int64_t(in.schema_version)},
              {"sessions_indexed", int64_t(in.sessions_indexed)},
              {"sessions_failed", int64_t(in.sessions_failed)},
              {"log_entries", int64_t(in.log_entries)},
              {"log_promoted", int64_t(in.log_promoted)},
              {"log_rejected", int64_t(in.log_rejected)},
              {"clip_count", int64_t(in.clip_count)},
              {"clips", std::move(clips)},
              {"methods", std::move(methods)},
              {"thresholds", thr(in.thresholds)},
              {"object_thresholds", std::move(per_object)},
              {"meta", std::move(meta)}};
}

// Session metadata is whatever the recorder was given: bytes that are not UTF-8 print as U+FFFD
// rather than fail the dump.
std::string dumped(const json& j) { return j.dump(4, ' ', false, json::error_handler_t::replace); }

void print_text(const std::string& path, const recognizer::DatabaseInfo& in) {
  std::printf("database   %s (SQLite, schema %d)\n", path.c_str(), in.schema_version);
  std::printf("sessions   %d indexed, %d failed\n", in.sessions_indexed, in.sessions_failed);
  std::printf("clips      %d\n", in.clip_count);
  std::printf("log        %d logged interactions: %d awaiting review, %d promoted, %d rejected\n",
              in.log_entries, in.log_entries - in.log_promoted - in.log_rejected, in.log_promoted,
              in.log_rejected);
  // Classes as columns, objects as rows (the paper's Table 1 the other way round).
  std::vector<std::string> labels;
  std::set<std::string> objects;
  for (const auto& [label, by_obj] : in.clips_by_object) {
    labels.push_back(label);
    for (const auto& [obj, n] : by_obj) objects.insert(obj);
  }
  if (!labels.empty()) {
    std::printf("clips per class and object\n  %-14s", "object");
    for (const auto& l : labels) std::printf(" %*s", int(std::max<size_t>(l.size(), 5)), l.c_str());
    std::printf(" %7s\n", "total");
    std::map<std::string, int> col;
    for (const auto& obj : objects) {
      std::printf("  %-14s", obj.empty() ? "(none)" : obj.c_str());
      int row = 0;
      for (const auto& l : labels) {
        const auto& by_obj = in.clips_by_object.at(l);
        const auto it = by_obj.find(obj);
        const int n = it == by_obj.end() ? 0 : it->second;
        row += n;
        col[l] += n;
        std::printf(" %*d", int(std::max<size_t>(l.size(), 5)), n);
      }
      std::printf(" %7d\n", row);
    }
    std::printf("  %-14s", "total");
    for (const auto& l : labels) std::printf(" %*d", int(std::max<size_t>(l.size(), 5)), col[l]);
    std::printf(" %7d\n", in.clip_count);
  }
  std::printf("methods%s\n", in.methods.empty() ? "    none" : "");
  for (const auto& [name, m] : in.methods) {
    std::printf("  %-10s  %d clips, %lld key-frames (%d..%d per clip, %.1f mean) of %lld frames\n",
                name.c_str(), m.clips, (long long)m.keyframes, m.min_keyframes, m.max_keyframes,
                m.clips ? double(m.keyframes) / m.clips : 0.0, (long long)m.frames);
    std::printf("  %-10s  feature rate %s, %.2f frames/s measured over %.1f s of clips\n", "",
                m.feature_rate ? (fmt_rate(*m.feature_rate) + " (stored)").c_str() : "not recorded",
                m.seconds > 0 ? double(m.frames) / m.seconds : 0.0, m.seconds);
    std::printf("  %-10s  version %s, params %s\n", "", joined(m.versions).c_str(),
                joined(m.params).c_str());
  }
  auto print_thresholds = [](const char* who, const std::map<std::string, double>& t) {
    std::printf("  %-14s", who);
    for (const auto& [l, v] : t) std::printf(" %s %.6g", l.c_str(), v);
    std::printf("\n");
  };
  if (in.thresholds.empty() && in.object_thresholds.empty())
    std::printf("thresholds none stored\n");
  else
    std::printf("thresholds\n");
  if (!in.thresholds.empty()) print_thresholds("all clips", in.thresholds);
  for (const auto& [obj, t] : in.object_thresholds) print_thresholds(obj.c_str(), t);
  for (const auto& [k, v] : in.meta) std::printf("  %s = %s\n", k.c_str(), v.c_str());
}

// ---- which kind of file -----------------------------------------------------------------

enum class FileKind { session, database };

// From the first bytes: the session magic ("\x89BSN\r\n\x1a\n"; a damaged one still has "BSN"
// at byte 1, and the session reader explains what happened to it) or SQLite's 16-byte header
// string. Anything else is an error naming the file.
FileKind sniff(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw BisectorError(
        Error{"cannot open: a directory, not a session or database file", path, {}, {}});
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw BisectorError(Error{std::string("cannot open: ") + std::strerror(errno), path, {}, {}});
  char head[16] = {};
  in.read(head, sizeof head);
  const std::string_view got(head, size_t(in.gcount()));
  constexpr std::string_view sqlite("SQLite format 3\0", 16);
  if (got == sqlite) return FileKind::database;
  constexpr std::string_view bsn(
      "\x89"
      "BSN\r\n\x1a\n",
      8);
  if ((got.size() >= 4 && got.substr(1, 3) == "BSN") ||
      (!got.empty() && got.size() < 8 && bsn.substr(0, got.size()) == got))
    return FileKind::session;
  if (got.empty())
    throw BisectorError(
        Error{"empty file: neither a session nor an interaction database", path, 0, {}});
  if (sqlite.substr(0, got.size()) == got)
    throw BisectorError(Error{
        "truncated SQLite header: the file ends after " + std::to_string(got.size()) + " bytes",
        path,
        got.size(),
        {}});
  std::string hex;
  for (size_t i = 0; i < std::min<size_t>(got.size(), 8); ++i) {
    char b[4];
    std::snprintf(b, sizeof b, "%02x ", unsigned(uint8_t(got[i])));
    hex += b;
  }
  hex.pop_back();
  throw BisectorError(
      Error{"neither a session (magic 89 42 53 4e 0d 0a 1a 0a) nor an interaction "
            "database (\"SQLite format 3\"): the file starts with " +
                hex,
            path,
            0,
            {}});
}

}  // namespace

void register_info(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "info",
      "Show what a session file holds (sensors with sample counts and statuses, rate, "
      "duration, frames, dropped samples and frames, source events, labelled segments, and "
      "any damage found at the end of the file) or what an interaction database holds (clips "
      "per class and object, feature methods with their key-frames and rates, thresholds)");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *file,
                  "The session (.bsn) or interaction database (from `bisector index`) to "
                  "describe; the file's first bytes say which")
      ->required();
  cmd->add_flag("--json", *json, "Print one JSON object instead of the text report");
  cmd->callback([file, json] {
    if (sniff(*file) == FileKind::database) {
      auto db = recognizer::Database::open_read_only(*file);
      if (!db.ok()) throw BisectorError(db.error());
      auto in = db->info();
      if (!in.ok()) throw BisectorError(in.error());
      if (*json)
        std::cout << dumped(to_json(*file, *in)) << "\n";
      else
        print_text(*file, *in);
      return;
    }
    auto rs = replay::read_session(*file);
    if (!rs.ok()) throw BisectorError(rs.error());
    const SessionSummary sum = replay::summarize(rs->session);
    if (*json) {
      std::cout << dumped(to_json(*rs, sum)) << "\n";
    } else {
      print_text(*rs, sum);
    }
  });
}

}  // namespace bisector::apps
