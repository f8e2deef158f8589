// BVH parser and forward kinematics. Hand-written because no Debian-packaged library parses
// BVH; it is a small line/token grammar. Every error names the file and line.
#include <bisector/replay/bvh.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace bisector::replay {

namespace {

// Limits that keep hostile input from exhausting memory or the stack; far above any real
// motion-capture skeleton.
constexpr size_t kMaxJoints = 10000;
constexpr size_t kMaxDepth = 1000;

struct Token {
  std::string_view text;
  uint64_t line = 0;
};

// Splits the hierarchy part into whitespace-separated tokens, tracking lines.
class Lexer {
 public:
  Lexer(std::string_view text) : text_(text) {}

  // Next token, or an empty one at end of input.
  Token next() {
    skip_space();
    Token t{{}, line_};
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    t.text = text_.substr(start, pos_ - start);
    return t;
  }
  Token peek() {
    const size_t p = pos_;
    const uint64_t l = line_;
    Token t = next();
    pos_ = p;
    line_ = l;
    return t;
  }
  uint64_t line() const { return line_; }
  size_t pos() const { return pos_; }
  // Moves to the start of the next line.
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }

  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  }

 private:
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  size_t pos_ = 0;
  uint64_t line_ = 1;
};

std::string quoted(std::string_view s) {
  if (s.empty()) return "end of file";
  std::string q(s.substr(0, 40));
  return "'" + q + (s.size() > 40 ? "...'" : "'");
}

// Parses one finite number; accepts a leading '+', which from_chars does not.
bool parse_number(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(out);
}

bool parse_int(std::string_view s, long long& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

bool channel_from_name(std::string_view s, BvhChannel& c) {
  static constexpr std::string_view kNames[] = {"Xposition", "Yposition", "Zposition",
                                                "Xrotation", "Yrotation", "Zrotation"};
  for (int i = 0; i < 6; ++i) {
    if (s == kNames[i]) {
      c = static_cast<BvhChannel>(i);
      return true;
    }
  }
  return false;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& source)
      : text_(text), lex_(text), source_(source) {}

  Result<BvhClip> run() {
    clip_.source = source_;
    if (auto e = hierarchy()) return *e;
    if (auto e = motion()) return *e;
    return std::move(clip_);
  }

 private:
  Error err(uint64_t line, std::string msg) const {
    return Error{std::move(msg), source_, {}, line};
  }

  std::optional<Error> expect(std::string_view what) {
    const Token t = lex_.next();
    if (t.text != what)
      return err(t.line, "expected '" + std::string(what) + "', found " + quoted(t.text));
    return std::nullopt;
  }

  std::optional<Error> number(double& out, std::string_view what) {
    const Token t = lex_.next();
    if (!parse_number(t.text, out))
      return err(t.line, "expected a number (" + std::string(what) + "), found " + quoted(t.text));
    return std::nullopt;
  }

  std::optional<Error> hierarchy() {
    if (auto e = expect("HIERARCHY")) return e;
    // Iterative descent (explicit stack) so deep nesting cannot overflow the call stack.
    Token t = lex_.next();
    if (t.text != "ROOT") return err(t.line, "expected 'ROOT', found " + quoted(t.text));
    while (t.text == "ROOT") {
      if (auto e = node(-1, false, t.line)) return e;
      t = lex_.peek();
      if (t.text == "ROOT") lex_.next();
    }
    if (auto e = expect("MOTION")) return e;
    return std::nullopt;
  }

  // Parses a ROOT/JOINT/End Site body after its keyword, including nested nodes.
  std::optional<Error> node(int parent, bool end_site, uint64_t keyword_line) {
    struct Open {
      int index;
      bool seen_offset;
      bool seen_channels;
    };
    std::vector<Open> stack;
    auto open = [&](int par, bool is_end, uint64_t line) -> std::optional<Error> {
      if (clip_.skeleton.joints.size() >= kMaxJoints)
        return err(line, "too many joints (more than " + std::to_string(kMaxJoints) + ")");
      if (stack.size() >= kMaxDepth) return err(line, "hierarchy nested too deeply");
      BvhJoint j;
      j.parent = par;
      j.end_site = is_end;
      j.line = line;
      if (is_end) {
        const Token site = lex_.next();
        if (site.text != "Site")
          return err(site.line, "expected 'Site' after 'End', found " + quoted(site.text));
        j.name = clip_.skeleton.joints[par].name + ".end";
      } else {
        const Token name = lex_.next();
        if (name.text.empty() || name.text == "{")
          return err(name.line, "expected a joint name, found " + quoted(name.text));
        std::string full(name.text);
        if (clip_.skeleton.find(full) >= 0)
          return err(name.line, "duplicate joint name '" + full + "'");
        j.name = std::move(full);
      }
      if (auto e = expect("{")) return e;
      const int idx = static_cast<int>(clip_.skeleton.joints.size());
      if (par >= 0) clip_.skeleton.joints[par].children.push_back(idx);
      clip_.skeleton.joints.push_back(std::move(j));
      stack.push_back({idx, false, false});
      return std::nullopt;
    };
    if (auto e = open(parent, end_site, keyword_line)) return e;
    while (!stack.empty()) {
      Open& top = stack.back();
      BvhJoint& j = clip_.skeleton.joints[top.index];
      const Token t = lex_.next();
      if (t.text == "OFFSET") {
        if (top.seen_offset) return err(t.line, "second OFFSET in '" + j.name + "'");
        top.seen_offset = true;
        for (int k = 0; k < 3; ++k) {
          double v;
          if (auto e = number(v, "OFFSET of '" + j.name + "'")) return e;
          j.offset[k] = v;
        }
      } else if (t.text == "CHANNELS") {
        if (j.end_site) return err(t.line, "an End Site has no CHANNELS");
        if (top.seen_channels) return err(t.line, "second CHANNELS in '" + j.name + "'");
        top.seen_channels = true;
        const Token n = lex_.next();
        long long count;
        if (!parse_int(n.text, count) || count < 0 || count > 6)
          return err(n.line, "expected a channel count 0..6, found " + quoted(n.text));
        j.first_channel = clip_.skeleton.channel_count;
        for (long long k = 0; k < count; ++k) {
          const Token c = lex_.next();
          BvhChannel ch;
          if (!channel_from_name(c.text, ch))
            return err(c.line, "expected a channel name (Xposition..Zrotation), found " +
                                   quoted(c.text) + " (CHANNELS says " + std::to_string(count) +
                                   ")");
          if (std::find(j.channels.begin(), j.channels.end(), ch) != j.channels.end())
            return err(c.line, "channel " + std::string(c.text) + " repeated in '" + j.name + "'");
          j.channels.push_back(ch);
        }
        clip_.skeleton.channel_count += static_cast<int>(count);
      } else if (t.text == "JOINT" || t.text == "End") {
        if (j.end_site) return err(t.line, "an End Site has no children");
        if (!top.seen_offset)
          return err(t.line, "'" + j.name + "' has no OFFSET before " + quoted(t.text));
        if (auto e = open(top.index, t.text == "End", t.line)) return e;
      } else if (t.text == "}") {
        if (!top.seen_offset) return err(t.line, "'" + j.name + "' has no OFFSET");
        if (!j.end_site && j.children.empty())
          return err(t.line, "joint '" + j.name + "' has neither children nor an End Site");
        stack.pop_back();
      } else {
        return err(t.line, "unexpected " + quoted(t.text) + " in '" + j.name +
                               "' (expected OFFSET, CHANNELS, JOINT, End Site or '}')");
      }
    }
    return std::nullopt;
  }

  std::optional<Error> motion() {
    Token t = lex_.next();
    if (t.text != "Frames:") return err(t.line, "expected 'Frames:', found " + quoted(t.text));
    const uint64_t frames_line = t.line;
    t = lex_.next();
    long long frames;
    if (!parse_int(t.text, frames) || frames < 0 || frames > (1LL << 31) - 1)
      return err(t.line, "expected a frame count, found " + quoted(t.text));
    t = lex_.next();
    if (t.text != "Frame") return err(t.line, "expected 'Frame Time:', found " + quoted(t.text));
    if (auto e = expect("Time:")) return e;
    double ft;
    t = lex_.peek();
    if (auto e = number(ft, "Frame Time")) return e;
    if (!(ft > 0.0)) return err(t.line, "Frame Time must be positive");
    clip_.frame_time = ft;
    lex_.skip_line();

    // Motion: exactly one frame per line; blank lines allowed only at the end.
    const size_t n = static_cast<size_t>(clip_.skeleton.channel_count);
    const size_t remaining = text_.size() - std::min(text_.size(), lex_.pos());
    // Do not trust a huge Frames: value to size the buffer; each value needs >= 2 bytes.
    const size_t bound = n == 0 ? static_cast<size_t>(frames) : remaining / (2 * n) + 1;
    clip_.motion.reserve(std::min(static_cast<size_t>(frames), bound) * n);
    size_t pos = lex_.pos();
    uint64_t line = lex_.line();
    clip_.first_motion_line = line;
    long long got = 0;
    uint64_t first_blank = 0;
    while (pos < text_.size()) {
      size_t eol = text_.find('\n', pos);
      if (eol == std::string_view::npos) eol = text_.size();
      std::string_view row = text_.substr(pos, eol - pos);
      pos = eol + 1;
      const uint64_t this_line = line++;
      size_t i = 0;
      auto skip_ws = [&] {
        while (i < row.size() && Lexer::is_space(row[i])) ++i;
      };
      skip_ws();
      if (i == row.size()) {
        if (first_blank == 0) first_blank = this_line;
        continue;
      }
      if (first_blank != 0) return err(first_blank, "blank line inside the motion data");
      if (got == frames)
        return err(this_line, "more motion lines than 'Frames: " + std::to_string(frames) +
                                  "' (line " + std::to_string(frames_line) + ")");
      size_t values = 0;
      while (i < row.size()) {
        size_t j = i;
        while (j < row.size() && !Lexer::is_space(row[j])) ++j;
        const std::string_view tok = row.substr(i, j - i);
        double v;
        if (!parse_number(tok, v))
          return err(this_line, "frame " + std::to_string(got) + ": value " +
                                    std::to_string(values + 1) +
                                    " is not a number: " + quoted(tok));
        if (values < n) clip_.motion.push_back(v);
        ++values;
        i = j;
        skip_ws();
      }
      if (values != n)
        return err(this_line, "frame " + std::to_string(got) + " has " + std::to_string(values) +
                                  " values, the hierarchy has " + std::to_string(n) + " channels");
      ++got;
    }
    if (got != frames)
      return err(first_blank ? first_blank : line,
                 "file ends after " + std::to_string(got) + " motion lines, 'Frames:' (line " +
                     std::to_string(frames_line) + ") says " + std::to_string(frames));
    clip_.frame_count = static_cast<int>(frames);
    return std::nullopt;
  }

  std::string_view text_;
  Lexer lex_;
  const std::string& source_;
  BvhClip clip_;
};

}  // namespace

std::string_view bvh_channel_name(BvhChannel c) {
  static constexpr std::string_view kNames[] = {"Xposition", "Yposition", "Zposition",
                                                "Xrotation", "Yrotation", "Zrotation"};
  return kNames[static_cast<int>(c)];
}

int BvhSkeleton::find(std::string_view name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

Result<BvhClip> parse_bvh(std::string_view text, const std::string& source) {
  return Parser(text, source).run();
}

Result<BvhClip> load_bvh(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open BVH file", path, {}, {}};
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Error{"read error", path, {}, {}};
  return parse_bvh(ss.str(), path);
}

Pose bvh_local_pose(const BvhJoint& j, std::span<const double> values) {
  Pose p;
  p.position = j.offset;
  constexpr double kDeg = M_PI / 180.0;
  for (size_t k = 0; k < j.channels.size(); ++k) {
    const double v = values[j.first_channel + k];
    switch (j.channels[k]) {
      case BvhChannel::x_position:
        p.position.x() += v;
        break;
      case BvhChannel::y_position:
        p.position.y() += v;
        break;
      case BvhChannel::z_position:
        p.position.z() += v;
        break;
      case BvhChannel::x_rotation:
        p.orientation *= Eigen::Quaterniond(Eigen::AngleAxisd(v * kDeg, Eigen::Vector3d::UnitX()));
        break;
      case BvhChannel::y_rotation:
        p.orientation *= Eigen::Quaterniond(Eigen::AngleAxisd(v * kDeg, Eigen::Vector3d::UnitY()));
        break;
      case BvhChannel::z_rotation:
        p.orientation *= Eigen::Quaterniond(Eigen::AngleAxisd(v * kDeg, Eigen::Vector3d::UnitZ()));
        break;
    }
  }
  p.orientation.normalize();
  return p;
}

void bvh_forward_kinematics(const BvhClip& clip, int frame, std::vector<Pose>& out) {
  const auto& joints = clip.skeleton.joints;
  out.resize(joints.size());
  std::vector<double> zeros;
  std::span<const double> values;
  if (frame < 0) {
    zeros.assign(static_cast<size_t>(clip.skeleton.channel_count), 0.0);
    values = zeros;
  } else {
    values = clip.frame(frame);
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    const BvhJoint& j = joints[i];
    const Pose local = bvh_local_pose(j, values);
    out[i] = j.parent < 0 ? local : out[static_cast<size_t>(j.parent)] * local;
  }
}

}  // namespace bisector::replay
