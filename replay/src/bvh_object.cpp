// The object track CSV of `bisector import bvh --object-track`, and --label parsing.
#include <bisector/replay/bvh_import.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace bisector::replay {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool to_double(std::string_view s, double& v) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
}

bool to_int(std::string_view s, long long& v) {
  s = trim(s);
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      out.push_back(trim(line.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
}

}  // namespace

Result<BvhObjectTrack> parse_object_track(const std::string& text, const std::string& source,
                                          int frame_count) {
  static const char* kHeader[] = {"frame", "x", "y", "z", "qw", "qx", "qy", "qz"};
  static const char* kNames[] = {"frame", "x", "y", "z", "qw", "qx", "qy", "qz"};
  BvhObjectTrack track;
  std::string_view rest = text;
  uint64_t line_no = 0;
  bool header = false;
  while (!rest.empty()) {
    const size_t eol = rest.find('\n');
    const std::string_view line = rest.substr(0, eol);
    rest = eol == std::string_view::npos ? std::string_view{} : rest.substr(eol + 1);
    ++line_no;
    if (trim(line).empty()) continue;
    const auto f = split(line);
    auto err = [&](const std::string& m) { return Error{m, source, {}, line_no}; };
    if (!header) {
      bool ok = f.size() == 8;
      for (size_t i = 0; ok && i < 8; ++i) ok = f[i] == kHeader[i];
      if (!ok) return err("expected the header row 'frame,x,y,z,qw,qx,qy,qz'");
      header = true;
      continue;
    }
    if (f.size() != 8)
      return err("expected 8 comma-separated fields, found " + std::to_string(f.size()));
    long long frame;
    if (!to_int(f[0], frame)) return err("'frame' is not an integer: '" + std::string(f[0]) + "'");
    if (frame < 0 || frame >= frame_count)
      return err("frame " + std::to_string(frame) + " is outside the BVH's frames 0.." +
                 std::to_string(frame_count - 1));
    double v[7];
    for (int i = 0; i < 7; ++i)
      if (!to_double(f[i + 1], v[i]))
        return err("'" + std::string(kNames[i + 1]) + "' is not a number: '" +
                   std::string(f[i + 1]) + "'");
    Pose p;
    p.position = {v[0], v[1], v[2]};
    Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      return err("quaternion (qw,qx,qy,qz) is not unit length (norm " + std::to_string(q.norm()) +
                 ")");
    p.orientation = q.normalized();
    if (!track.poses.emplace(static_cast<int>(frame), p).second)
      return err("frame " + std::to_string(frame) + " appears twice");
  }
  if (!header) return Error{"empty object track (no header row)", source, {}, {}};
  if (track.poses.empty()) return Error{"the object track has no rows", source, {}, line_no};
  return track;
}

Result<BvhObjectTrack> load_object_track(const std::string& path, int frame_count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open object track", path, {}, {}};
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_object_track(ss.str(), path, frame_count);
}

Result<BvhLabel> parse_bvh_label(const std::string& spec, int frame_count) {
  BvhLabel l;
  const size_t colon = spec.rfind(':');
  const auto bad = [&](const std::string& m) {
    return Error{"--label '" + spec + "': " + m, {}, {}, {}};
  };
  std::string_view range;
  if (colon != std::string::npos && spec.find('-', colon) != std::string::npos) {
    l.label = spec.substr(0, colon);
    range = std::string_view(spec).substr(colon + 1);
    const size_t dash = range.find('-');
    long long a, b;
    if (!to_int(range.substr(0, dash), a) || !to_int(range.substr(dash + 1), b))
      return bad("expected CLASS:FIRST-LAST with frame numbers");
    if (a < 0 || b < a || b >= frame_count)
      return bad("frames must satisfy 0 <= FIRST <= LAST <= " + std::to_string(frame_count - 1));
    l.first = static_cast<int>(a);
    l.last = static_cast<int>(b);
  } else {
    l.label = spec;
    l.first = 0;
    l.last = frame_count - 1;
  }
  if (l.label.empty()) return bad("the class is empty");
  return l;
}

}  // namespace bisector::replay
