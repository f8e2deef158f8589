// Encoding and decoding of the session header and records (layout: docs/session-format.md).
#include "session_codec.h"

#include <zlib.h>

#include <bit>
#include <cstdio>

namespace bisector::replay::codec {
namespace {

// Fixed-width little-endian stores/loads for the hot sample path (a plain memcpy on
// little-endian hosts, byte shifts elsewhere).
template <typename T>
inline void store(char* p, T v) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(p, &v, sizeof(T));
  } else {
    for (size_t i = 0; i < sizeof(T); ++i) p[i] = char(uint64_t(v) >> (8 * i));
  }
}
template <typename T>
inline T load(const char* p) {
  if constexpr (std::endian::native == std::endian::little) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
  } else {
    uint64_t r = 0;
    for (size_t i = 0; i < sizeof(T); ++i) r |= uint64_t(uint8_t(p[i])) << (8 * i);
    return T(r);
  }
}
inline void store_f64(char* p, double d) { store<uint64_t>(p, std::bit_cast<uint64_t>(d)); }
inline double load_f64(const char* p) { return std::bit_cast<double>(load<uint64_t>(p)); }

constexpr uint8_t kMaxStatus = uint8_t(SensorStatus::invalid);
constexpr uint8_t kMaxEventKind = uint8_t(drivers::SourceEvent::Kind::info);

void put_record_head(char* p, uint32_t tag, uint32_t len, uint32_t crc) {
  store<uint32_t>(p, tag);
  store<uint32_t>(p + 4, len);
  store<uint32_t>(p + 8, crc);
}

}  // namespace

std::string tag_text(uint32_t tag) {
  std::string s;
  bool printable = true;
  for (int i = 0; i < 4; ++i) {
    const char c = char(tag >> (8 * i));
    printable = printable && c >= 0x20 && c < 0x7f;
    s.push_back(c);
  }
  if (printable) return "\"" + s + "\"";
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", tag);
  return buf;
}

uint32_t crc32_of(std::string_view bytes, uint32_t crc) {
  // zlib's crc32 takes a uInt length: feed large buffers in pieces.
  uLong c = crc;
  const auto* p = reinterpret_cast<const Bytef*>(bytes.data());
  size_t n = bytes.size();
  while (n > 0) {
    const uInt step = n > (1u << 30) ? (1u << 30) : uInt(n);
    c = ::crc32(c, p, step);
    p += step;
    n -= step;
  }
  return uint32_t(c);
}

uint32_t record_crc(uint32_t tag, std::string_view payload) {
  char head[8];
  store<uint32_t>(head, tag);
  store<uint32_t>(head + 4, uint32_t(payload.size()));
  return crc32_of(payload, crc32_of(std::string_view(head, 8)));
}

std::string encode_file_header(const SessionMetadata& meta, const RigConfig& rig) {
  std::string payload;
  Encoder e(payload);
  e.f64(meta.sample_rate);
  e.str(meta.subject);
  e.str(meta.object);
  e.str(meta.notes);
  e.u32(uint32_t(meta.extra.size()));
  for (const auto& [k, v] : meta.extra) {
    e.str(k);
    e.str(v);
  }
  e.str(rig.base_dir);
  e.str(rig_to_toml(rig));

  std::string out(kMagic, kMagicSize);
  Encoder h(out);
  h.u16(kSessionFormatVersion);
  h.u16(0);  // flags: none defined in version 1
  h.u32(uint32_t(payload.size()));
  h.u32(crc32_of(payload));
  out += payload;
  return out;
}

void append_record(std::string& out, uint32_t tag, std::string_view payload) {
  const size_t at = out.size();
  out.resize(at + kRecordHead);
  put_record_head(out.data() + at, tag, uint32_t(payload.size()), record_crc(tag, payload));
  out.append(payload);
}

void append_samples_record(std::string& out, std::span<const SensorSample> samples) {
  const size_t at = out.size();
  const size_t len = 4 + samples.size() * kSampleSize;
  out.resize(at + kRecordHead + len);
  char* p = out.data() + at + kRecordHead;
  store<uint32_t>(p, uint32_t(samples.size()));
  p += 4;
  for (const SensorSample& s : samples) {
    store<uint16_t>(p, s.sensor_id);
    p[2] = char(uint8_t(s.status));
    p[3] = 0;
    store<uint32_t>(p + 4, std::bit_cast<uint32_t>(s.quality));
    store<uint64_t>(p + 8, s.frame_no);
    store_f64(p + 16, s.device_time);
    store_f64(p + 24, s.host_time);
    store_f64(p + 32, s.position.x());
    store_f64(p + 40, s.position.y());
    store_f64(p + 48, s.position.z());
    store_f64(p + 56, s.orientation.w());
    store_f64(p + 64, s.orientation.x());
    store_f64(p + 72, s.orientation.y());
    store_f64(p + 80, s.orientation.z());
    p += kSampleSize;
  }
  const std::string_view payload(out.data() + at + kRecordHead, len);
  put_record_head(out.data() + at, kTagSamples, uint32_t(len), record_crc(kTagSamples, payload));
}

void append_annotation_record(std::string& out, const Annotation& a) {
  std::string payload;
  Encoder e(payload);
  e.u32(a.id);
  e.f64(a.start);
  e.f64(a.end);
  e.str(a.label);
  e.str(a.object);
  append_record(out, kTagAnnotationAdd, payload);
}

void append_removal_record(std::string& out, uint32_t id) {
  std::string payload;
  Encoder(payload).u32(id);
  append_record(out, kTagAnnotationRemove, payload);
}

void append_event_record(std::string& out, const drivers::SourceEvent& ev) {
  std::string payload;
  Encoder e(payload);
  e.u8(uint8_t(ev.kind));
  e.f64(ev.time);
  e.u64(ev.count);
  e.str(ev.message);
  append_record(out, kTagEvent, payload);
}

std::optional<uint32_t> sample_count(std::string_view payload, std::string& why) {
  if (payload.size() < 4) {
    why = "sample chunk shorter than its count field";
    return std::nullopt;
  }
  const uint32_t n = load<uint32_t>(payload.data());
  if (uint64_t(n) * kSampleSize + 4 != payload.size()) {
    why = "sample chunk says " + std::to_string(n) + " samples but holds " +
          std::to_string(payload.size()) + " bytes (expected " +
          std::to_string(uint64_t(n) * kSampleSize + 4) + ")";
    return std::nullopt;
  }
  return n;
}

std::optional<uint32_t> validate_samples(std::string_view payload, std::string& why) {
  const auto n = sample_count(payload, why);
  if (!n) return n;
  const char* p = payload.data() + 4;
  for (uint32_t i = 0; i < *n; ++i, p += kSampleSize)
    if (uint8_t(p[2]) > kMaxStatus) {
      why = "sample " + std::to_string(i) + " of the chunk has unknown status " +
            std::to_string(uint8_t(p[2]));
      return std::nullopt;
    }
  return n;
}

bool decode_samples(std::string_view payload, std::vector<SensorSample>& out, std::string& why) {
  const auto n = sample_count(payload, why);
  if (!n) return false;
  const size_t first = out.size();
  out.resize(first + *n);
  const char* p = payload.data() + 4;
  for (uint32_t i = 0; i < *n; ++i, p += kSampleSize) {
    SensorSample& s = out[first + i];
    const auto status = uint8_t(p[2]);
    if (status > kMaxStatus) {
      why = "sample " + std::to_string(i) + " of the chunk has unknown status " +
            std::to_string(status);
      out.resize(first);
      return false;
    }
    s.sensor_id = load<uint16_t>(p);
    s.status = SensorStatus(status);
    s.quality = std::bit_cast<float>(load<uint32_t>(p + 4));
    s.frame_no = load<uint64_t>(p + 8);
    s.device_time = load_f64(p + 16);
    s.host_time = load_f64(p + 24);
    s.position = {load_f64(p + 32), load_f64(p + 40), load_f64(p + 48)};
    s.orientation.w() = load_f64(p + 56);
    s.orientation.x() = load_f64(p + 64);
    s.orientation.y() = load_f64(p + 72);
    s.orientation.z() = load_f64(p + 80);
  }
  return true;
}

namespace {
bool finish(const Decoder& d, const char* what, std::string& why) {
  if (!d.ok()) {
    why = std::string(what) + " record is shorter than its fields";
    return false;
  }
  if (d.remaining() != 0) {
    why = std::string(what) + " record has " + std::to_string(d.remaining()) +
          " unexpected trailing bytes";
    return false;
  }
  return true;
}
}  // namespace

bool decode_annotation(std::string_view payload, Annotation& a, std::string& why) {
  Decoder d(payload);
  d.u32(a.id) && d.f64(a.start) && d.f64(a.end) && d.str(a.label) && d.str(a.object);
  return finish(d, "annotation", why);
}

bool decode_removal(std::string_view payload, uint32_t& id, std::string& why) {
  Decoder d(payload);
  d.u32(id);
  return finish(d, "annotation-removal", why);
}

bool decode_event(std::string_view payload, drivers::SourceEvent& e, std::string& why) {
  Decoder d(payload);
  uint8_t kind = 0;
  d.u8(kind) && d.f64(e.time) && d.u64(e.count) && d.str(e.message);
  if (!finish(d, "event", why)) return false;
  if (kind > kMaxEventKind) {
    why = "event record has unknown kind " + std::to_string(kind);
    return false;
  }
  e.kind = drivers::SourceEvent::Kind(kind);
  return true;
}

bool decode_header_payload(std::string_view payload, HeaderFields& h, std::string& why) {
  Decoder d(payload);
  uint32_t n_extra = 0;
  d.f64(h.metadata.sample_rate) && d.str(h.metadata.subject) && d.str(h.metadata.object) &&
      d.str(h.metadata.notes) && d.u32(n_extra);
  // Each pair needs at least 8 bytes: a count beyond that is corrupt, not a reason to loop.
  if (d.ok() && uint64_t(n_extra) * 8 > d.remaining()) {
    why = "header metadata claims " + std::to_string(n_extra) + " extra entries";
    return false;
  }
  for (uint32_t i = 0; d.ok() && i < n_extra; ++i) {
    std::string k, v;
    if (d.str(k) && d.str(v)) h.metadata.extra[k] = v;
  }
  d.str(h.rig_base_dir) && d.str(h.rig_toml);
  if (!d.ok()) {
    why = "header payload is shorter than its fields";
    return false;
  }
  // Trailing bytes are allowed: later minor revisions may append header fields.
  return true;
}

}  // namespace bisector::replay::codec
