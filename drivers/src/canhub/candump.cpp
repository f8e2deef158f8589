// candump log parsing and formatting, following can-utils' lib.c (parse_canframe,
// sprint_canframe) and canplayer's timestamp rule.
#include <bisector/drivers/canhub/candump.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace bisector::drivers::canhub {

namespace {

constexpr uint32_t kErrFlag = 0x20000000u;  // CAN_ERR_FLAG
constexpr uint32_t kErrMask = 0x1fffffffu;

// Hex digit values by table, -1 for anything else: the digits of CAN data are random, and a
// chain of range tests mispredicts on about every other one (most of the parse time).
constexpr std::array<int8_t, 256> kHex = [] {
  std::array<int8_t, 256> t{};
  for (auto& v : t) v = -1;
  for (int c = '0'; c <= '9'; ++c) t[c] = static_cast<int8_t>(c - '0');
  for (int c = 'a'; c <= 'f'; ++c) t[c] = static_cast<int8_t>(c - 'a' + 10);
  for (int c = 'A'; c <= 'F'; ++c) t[c] = static_cast<int8_t>(c - 'A' + 10);
  return t;
}();

int hexval(char c) { return kHex[static_cast<unsigned char>(c)]; }

Error err(const std::string& where, uint64_t line, std::string msg) {
  return Error{std::move(msg), where, std::nullopt, line};
}

}  // namespace

Result<CandumpRecord> parse_candump_line(std::string_view line, const std::string& where,
                                         uint64_t line_no) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
    line.remove_suffix(1);
  CandumpRecord r;
  const char* p = line.data();
  const char* const end = p + line.size();
  if (p == end || *p != '(') return err(where, line_no, "expected '(' opening the timestamp");
  ++p;
  const char* const sec_start = p;
  int64_t sec = 0;
  for (; p < end && static_cast<unsigned>(*p - '0') < 10; ++p) {
    if (p - sec_start >= 18) return err(where, line_no, "timestamp seconds too long");
    sec = sec * 10 + (*p - '0');
  }
  if (p == sec_start || p == end || *p != '.')
    return err(where, line_no, "timestamp must be (SECONDS.FRACTION)");
  ++p;
  const char* const frac_start = p;
  uint64_t frac = 0;
  for (; p < end && static_cast<unsigned>(*p - '0') < 10; ++p)
    if (p - frac_start < 10) frac = frac * 10 + static_cast<unsigned>(*p - '0');
  const auto digits = static_cast<size_t>(p - frac_start);
  if (digits != 6 && digits != 9)
    return err(where, line_no,
               "timestamp has " + std::to_string(digits) +
                   " fractional digits; canplayer accepts exactly 6 or 9");
  r.seconds = sec;
  r.nanos = static_cast<uint32_t>(digits == 6 ? frac * 1000 : frac);
  if (p == end || *p != ')') return err(where, line_no, "expected ')' after timestamp");
  ++p;
  if (p == end || *p != ' ') return err(where, line_no, "expected ' ' after timestamp");
  while (p < end && *p == ' ') ++p;
  const char* const if_start = p;
  bool if_bad = false;
  for (; p < end && *p != ' '; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if_bad |= c < 0x20 || c >= 0x7f;
  }
  if (p == if_start) return err(where, line_no, "missing interface name");
  // Linux interface names: at most 15 printable characters (IFNAMSIZ - 1).
  if (p - if_start > 15) return err(where, line_no, "interface name longer than 15 characters");
  if (if_bad) return err(where, line_no, "interface name has a control or non-ASCII character");
  r.iface.assign(if_start, static_cast<size_t>(p - if_start));
  while (p < end && *p == ' ') ++p;
  const char* const fr_start = p;
  while (p < end && *p != ' ') ++p;
  const std::string_view fr(fr_start, static_cast<size_t>(p - fr_start));
  while (p < end && *p == ' ') ++p;
  const std::string_view rest(p, static_cast<size_t>(end - p));
  if (!rest.empty() && rest != "R" && rest != "T")
    return err(where, line_no, "unexpected text after the frame: '" + std::string(rest) + "'");
  if (fr.empty()) return err(where, line_no, "missing frame");

  const size_t hash = fr.find('#');
  if (hash == std::string_view::npos) return err(where, line_no, "frame has no '#'");
  if (hash != 3 && hash != 8)
    return err(where, line_no, "CAN id must have 3 (standard) or 8 (extended) hex digits");
  uint32_t id = 0;
  int bad = 0;
  for (size_t k = 0; k < hash; ++k) {
    const int v = hexval(fr[k]);
    bad |= v;
    id = id << 4 | static_cast<uint32_t>(v & 0xf);
  }
  if (bad < 0) return err(where, line_no, "bad hex digit in CAN id");
  CanFrame& f = r.frame;
  if (hash == 3) {
    if (id > 0x7ff) return err(where, line_no, "11-bit CAN id out of range");
    f.id = id;
  } else if (id & kErrFlag) {
    f.error = true;
    f.id = id & kErrMask;
  } else {
    if (id > kErrMask) return err(where, line_no, "29-bit CAN id out of range");
    f.extended = true;
    f.id = id;
  }
  const std::string_view data = fr.substr(hash + 1);
  if (!data.empty() && data[0] == '#')
    return err(where, line_no, "CAN FD frame ('##'): the hub protocol is classic CAN");
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    f.rtr = true;
    f.dlc = 0;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8')
      f.dlc = static_cast<uint8_t>(data[1] - '0');
    else if (data.size() != 1)
      return err(where, line_no, "bad remote frame length");
    return r;
  }
  uint8_t n = 0;
  for (size_t k = 0; k < data.size();) {
    if (data[k] == '.') {  // lib.c allows '.' between bytes
      ++k;
      continue;
    }
    if (k + 1 >= data.size()) return err(where, line_no, "odd number of hex digits in data");
    const int hi = hexval(data[k]), lo = hexval(data[k + 1]);
    if ((hi | lo) < 0) return err(where, line_no, "bad hex digit in data");
    if (n >= 8) return err(where, line_no, "more than 8 data bytes in a classic CAN frame");
    f.data[n++] = static_cast<uint8_t>(hi << 4 | lo);
    k += 2;
  }
  f.dlc = n;
  return r;
}

std::string format_candump_line(const CandumpRecord& r) {
  char buf[128];
  int n = std::snprintf(buf, sizeof buf, "(%010lld.%06u) %s ", static_cast<long long>(r.seconds),
                        r.nanos / 1000, r.iface.c_str());
  std::string s(buf, static_cast<size_t>(n));
  const CanFrame& f = r.frame;
  if (f.error)
    n = std::snprintf(buf, sizeof buf, "%08X#", (f.id & kErrMask) | kErrFlag);
  else if (f.extended)
    n = std::snprintf(buf, sizeof buf, "%08X#", f.id & kErrMask);
  else
    n = std::snprintf(buf, sizeof buf, "%03X#", f.id & 0x7ff);
  s.append(buf, static_cast<size_t>(n));
  if (f.rtr) {
    s += 'R';
    if (f.dlc > 0) s += static_cast<char>('0' + std::min<int>(f.dlc, 8));
    return s;
  }
  static const char* hex = "0123456789ABCDEF";
  for (int k = 0; k < f.dlc && k < 8; ++k) {
    s += hex[f.data[k] >> 4];
    s += hex[f.data[k] & 0xf];
  }
  return s;
}

Result<std::unique_ptr<CandumpReader>> CandumpReader::open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Error{std::string("cannot open: ") + std::strerror(errno), path, {}, {}};
  std::unique_ptr<CandumpReader> r(new CandumpReader());
  r->f_ = f;
  r->path_ = path;
  return r;
}

CandumpReader::~CandumpReader() {
  if (f_) std::fclose(f_);
}

Result<std::optional<CandumpRecord>> CandumpReader::next() {
  // Lines are cut from a block buffer (a character at a time through stdio was most of the
  // time of reading a log); the buffer always has room for the longest line allowed.
  constexpr size_t kMaxLine = 4096;
  if (in_.empty()) in_.resize(64 * 1024);
  for (;;) {
    const char* b = in_.data() + pos_;
    const auto* nl = static_cast<const char*>(std::memchr(b, '\n', end_ - pos_));
    std::string_view text;
    if (nl != nullptr) {
      text = std::string_view(b, static_cast<size_t>(nl - b));
      pos_ += text.size() + 1;
    } else if (end_ - pos_ > kMaxLine) {
      return err(path_, line_ + 1, "line longer than 4096 bytes");
    } else if (!eof_) {
      std::memmove(in_.data(), b, end_ - pos_);
      end_ -= pos_;
      pos_ = 0;
      const size_t n = std::fread(in_.data() + end_, 1, in_.size() - end_, f_);
      end_ += n;
      if (n == 0) {
        if (std::ferror(f_))
          return err(path_, line_ + 1, std::string("read error: ") + std::strerror(errno));
        eof_ = true;
      }
      continue;
    } else if (pos_ == end_) {
      return std::optional<CandumpRecord>{};
    } else {
      text = std::string_view(b, end_ - pos_);  // the last line has no newline
      pos_ = end_;
    }
    if (text.size() > kMaxLine) return err(path_, line_ + 1, "line longer than 4096 bytes");
    ++line_;
    size_t k = 0;
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t' || text[k] == '\r')) ++k;
    if (k == text.size() || text[k] == '#') continue;
    auto r = parse_candump_line(text, path_, line_);
    if (!r) return r.error();
    return std::optional<CandumpRecord>(std::move(*r));
  }
}

CandumpWriter::CandumpWriter(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_)
    throw BisectorError(Error{std::string("cannot create: ") + std::strerror(errno), path, {}, {}});
}

CandumpWriter::~CandumpWriter() { close(); }

void CandumpWriter::write(const CandumpRecord& r) {
  if (!f_) return;
  const std::string s = format_candump_line(r);
  std::fwrite(s.data(), 1, s.size(), f_);
  std::fputc('\n', f_);
  ++frames_;
}

void CandumpWriter::write(const CanFrame& f, double unix_seconds, const std::string& iface) {
  CandumpRecord r;
  double sec = std::floor(unix_seconds);
  int64_t us = std::llround((unix_seconds - sec) * 1e6);
  if (us >= 1000000) {
    sec += 1;
    us -= 1000000;
  }
  r.seconds = static_cast<int64_t>(sec);
  r.nanos = static_cast<uint32_t>(us * 1000);
  r.iface = iface;
  r.frame = f;
  write(r);
}

void CandumpWriter::flush() {
  if (f_) std::fflush(f_);
}

void CandumpWriter::close() {
  if (f_) {
    std::fclose(f_);
    f_ = nullptr;
  }
}

}  // namespace bisector::drivers::canhub
