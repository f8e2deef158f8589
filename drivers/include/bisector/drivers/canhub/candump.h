// The can-utils log format (`candump -l`, read by `canplayer`):
//   (1436509052.249713) can0 181#0102030405060708
// one frame per line: a timestamp with exactly 6 or 9 fractional digits (canplayer rejects
// anything else), an interface name, and the frame: 3 hex digits for 11-bit ids, 8 for
// 29-bit ids and error frames (CAN_ERR_FLAG 0x20000000 set), '#', up to 8 data bytes in hex
// (or R[len] for a remote frame). An optional trailing direction token (R/T) is accepted.
#pragma once

#include <bisector/drivers/canhub/protocol.h>
#include <bisector/result.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::drivers::canhub {

struct CandumpRecord {
  int64_t seconds = 0;  ///< wall-clock seconds of the timestamp
  uint32_t nanos = 0;   ///< fraction, ns (6-digit logs have multiples of 1000)
  std::string iface = "can0";
  CanFrame frame;
  double time() const { return static_cast<double>(seconds) + nanos * 1e-9; }
  bool operator==(const CandumpRecord&) const = default;
};

/// Parses one line (without its newline). `where` and `line_no` name it in errors.
Result<CandumpRecord> parse_candump_line(std::string_view line, const std::string& where,
                                         uint64_t line_no);
/// Formats one line as candump -l does (6 fractional digits, no newline).
std::string format_candump_line(const CandumpRecord& r);

/// Reads a log line by line; blank lines and lines starting with '#' are skipped.
class CandumpReader {
 public:
  /// Opens `path`; an Error if it cannot be read.
  static Result<std::unique_ptr<CandumpReader>> open(const std::string& path);
  ~CandumpReader();
  /// The next record, nullopt at the end, or an Error naming the file and line.
  Result<std::optional<CandumpRecord>> next();
  uint64_t line() const { return line_; }
  const std::string& path() const { return path_; }

 private:
  CandumpReader() = default;
  std::FILE* f_ = nullptr;
  std::string path_;
  uint64_t line_ = 0;
  std::vector<char> in_;  ///< block buffer; unread bytes are [pos_, end_)
  size_t pos_ = 0, end_ = 0;
  bool eof_ = false;
};

/// Writes a log that canplayer accepts. Throws BisectorError if the file cannot be created.
class CandumpWriter {
 public:
  explicit CandumpWriter(const std::string& path);
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;
  void write(const CandumpRecord& r);
  /// Writes `f` stamped with wall-clock time `unix_seconds` on interface `iface`.
  void write(const CanFrame& f, double unix_seconds, const std::string& iface);
  void flush();
  void close();
  uint64_t frames_written() const { return frames_; }

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
  uint64_t frames_ = 0;
};

}  // namespace bisector::drivers::canhub
