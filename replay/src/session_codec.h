// The session file's byte layout in code: little-endian encoding of the header and of every
// record kind, shared by the writer, the reader and the annotation appender. Private to
// replay/; docs/session-format.md is the same layout in prose.
#pragma once

#include <bisector/replay/session.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace bisector::replay::codec {

/// PNG-style magic: the high-bit byte catches 7-bit transfers, "\r\n" and "\n" catch
/// CR/LF conversion either way, 0x1a stops a DOS `type`.
inline constexpr char kMagic[8] = {'\x89', 'B', 'S', 'N', '\r', '\n', '\x1a', '\n'};
inline constexpr size_t kMagicSize = 8;
/// magic, u16 version, u16 flags, then the header record's u32 length and u32 CRC.
inline constexpr size_t kPreambleSize = kMagicSize + 2 + 2;
inline constexpr size_t kHeaderRecordHead = 8;
inline constexpr uint32_t kMaxHeaderPayload = 16u << 20;
/// Record: 4-byte tag, u32 payload length, u32 CRC-32 over tag, length and payload.
inline constexpr size_t kRecordHead = 12;
inline constexpr uint32_t kMaxRecordPayload = 64u << 20;
/// Bytes of one sample in a chunk (see docs/session-format.md for the field order).
inline constexpr size_t kSampleSize = 88;

constexpr uint32_t make_tag(const char (&t)[5]) {
  return uint32_t(uint8_t(t[0])) | uint32_t(uint8_t(t[1])) << 8 | uint32_t(uint8_t(t[2])) << 16 |
         uint32_t(uint8_t(t[3])) << 24;
}
inline constexpr uint32_t kTagSamples = make_tag("SMPL");
inline constexpr uint32_t kTagAnnotationAdd = make_tag("ANNO");
inline constexpr uint32_t kTagAnnotationRemove = make_tag("ANRM");
inline constexpr uint32_t kTagEvent = make_tag("EVNT");
/// The tag as printable text for messages ("SMPL", or hex if it is not printable).
std::string tag_text(uint32_t tag);

/// Appends little-endian values to a byte string.
class Encoder {
 public:
  explicit Encoder(std::string& out) : out_(out) {}
  void u8(uint8_t v) { out_.push_back(char(v)); }
  void u16(uint16_t v) { put(v, 2); }
  void u32(uint32_t v) { put(v, 4); }
  void u64(uint64_t v) { put(v, 8); }
  void f32(float v) {
    uint32_t b;
    std::memcpy(&b, &v, 4);
    u32(b);
  }
  void f64(double v) {
    uint64_t b;
    std::memcpy(&b, &v, 8);
    u64(b);
  }
  void str(std::string_view s) {
    u32(uint32_t(s.size()));
    out_.append(s);
  }

 private:
  void put(uint64_t v, int n) {
    char b[8];
    for (int i = 0; i < n; ++i) b[i] = char(v >> (8 * i));
    out_.append(b, size_t(n));
  }
  std::string& out_;
};

/// Reads little-endian values from a byte view; every getter fails (returns false) instead of
/// reading past the end, and the first failure sticks.
class Decoder {
 public:
  explicit Decoder(std::string_view in) : in_(in) {}
  bool u8(uint8_t& v) { return get(v, 1); }
  bool u16(uint16_t& v) { return get(v, 2); }
  bool u32(uint32_t& v) { return get(v, 4); }
  bool u64(uint64_t& v) { return get(v, 8); }
  bool f32(float& v) {
    uint32_t b = 0;
    if (!u32(b)) return false;
    std::memcpy(&v, &b, 4);
    return true;
  }
  bool f64(double& v) {
    uint64_t b = 0;
    if (!u64(b)) return false;
    std::memcpy(&v, &b, 8);
    return true;
  }
  bool str(std::string& s) {
    uint32_t n = 0;
    if (!u32(n)) return false;
    if (n > in_.size() - pos_) return fail();
    s.assign(in_.substr(pos_, n));
    pos_ += n;
    return true;
  }
  size_t pos() const { return pos_; }
  size_t remaining() const { return in_.size() - pos_; }
  bool ok() const { return ok_; }

 private:
  template <typename T>
  bool get(T& v, size_t n) {
    if (!ok_ || in_.size() - pos_ < n) return fail();
    uint64_t r = 0;
    for (size_t i = 0; i < n; ++i) r |= uint64_t(uint8_t(in_[pos_ + i])) << (8 * i);
    v = T(r);
    pos_ += n;
    return true;
  }
  bool fail() {
    ok_ = false;
    return false;
  }
  std::string_view in_;
  size_t pos_ = 0;
  bool ok_ = true;
};

uint32_t crc32_of(std::string_view bytes, uint32_t crc = 0);
/// The CRC a record carries: over its tag, its length and its payload.
uint32_t record_crc(uint32_t tag, std::string_view payload);

/// Magic, version, flags and the header record: the first bytes of every session file.
std::string encode_file_header(const SessionMetadata& meta, const RigConfig& rig);
/// Appends one whole record (head + payload) to `out`.
void append_record(std::string& out, uint32_t tag, std::string_view payload);
/// Appends a sample-chunk record for `samples` to `out` (encoded in place, no copy).
void append_samples_record(std::string& out, std::span<const SensorSample> samples);
void append_annotation_record(std::string& out, const Annotation& a);
void append_removal_record(std::string& out, uint32_t id);
void append_event_record(std::string& out, const drivers::SourceEvent& e);

/// Payload decoders: nullopt/false means the payload is malformed (`why` says how).
bool decode_samples(std::string_view payload, std::vector<SensorSample>& out, std::string& why);
/// Checks a sample payload's count against its length; returns the count.
std::optional<uint32_t> sample_count(std::string_view payload, std::string& why);
/// Everything decode_samples() checks (count, status values) without decoding.
std::optional<uint32_t> validate_samples(std::string_view payload, std::string& why);
bool decode_annotation(std::string_view payload, Annotation& a, std::string& why);
bool decode_removal(std::string_view payload, uint32_t& id, std::string& why);
bool decode_event(std::string_view payload, drivers::SourceEvent& e, std::string& why);

/// The header record's payload fields.
struct HeaderFields {
  SessionMetadata metadata;
  std::string rig_toml;
  std::string rig_base_dir;
};
bool decode_header_payload(std::string_view payload, HeaderFields& h, std::string& why);

}  // namespace bisector::replay::codec
