// Encoding and decoding of Polhemus binary records (little-endian, 8-byte header).
#include <bisector/drivers/polhemus/records.h>

#include <cstring>

namespace bisector::drivers::polhemus {

namespace {

void put_u16(std::vector<uint8_t>& out, uint16_t v) {
  out.push_back(static_cast<uint8_t>(v & 0xff));
  out.push_back(static_cast<uint8_t>(v >> 8));
}
void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f32(std::vector<uint8_t>& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  put_u32(out, v);
}
uint32_t get_u32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
float get_f32(const uint8_t* p) {
  const uint32_t v = get_u32(p);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

}  // namespace

std::string_view family_name(Family f) {
  switch (f) {
    case Family::liberty:
      return "Liberty";
    case Family::patriot:
      return "Patriot";
    case Family::latus:
      return "Latus";
  }
  return "unknown";
}

std::array<uint8_t, 2> family_magic(Family f) {
  switch (f) {
    case Family::liberty:
      return {'L', 'Y'};
    case Family::patriot:
      return {'P', 'A'};
    case Family::latus:
      return {'L', 'U'};
  }
  return {0, 0};
}

std::optional<Family> family_from_magic(uint8_t a, uint8_t b) {
  if (a == 'L' && b == 'Y') return Family::liberty;
  if (a == 'P' && b == 'A') return Family::patriot;
  if (a == 'L' && b == 'U') return Family::latus;
  return std::nullopt;
}

void append_record(std::vector<uint8_t>& out, const RecordHeader& h,
                   std::span<const uint8_t> payload) {
  const auto m = family_magic(h.family);
  out.push_back(m[0]);
  out.push_back(m[1]);
  out.push_back(h.station);
  out.push_back(h.command);
  out.push_back(h.error);
  out.push_back(0);
  put_u16(out, static_cast<uint16_t>(payload.size()));
  out.insert(out.end(), payload.begin(), payload.end());
}

void append_data_record(std::vector<uint8_t>& out, Family f, uint8_t station, const DataRecord& r,
                        uint8_t command) {
  std::vector<uint8_t> p;
  p.reserve(kDataPayloadSize);
  put_u32(p, r.timestamp_ms);
  put_u32(p, r.frame_count);
  put_u32(p, static_cast<uint32_t>(r.distortion));
  for (float v : r.position) put_f32(p, v);
  for (float v : r.quaternion) put_f32(p, v);
  append_record(out, RecordHeader{f, station, command, 0, kDataPayloadSize}, p);
}

void append_station_reply(std::vector<uint8_t>& out, Family f, uint32_t detected, uint32_t active) {
  std::vector<uint8_t> p;
  put_u32(p, detected);
  put_u32(p, active);
  append_record(out, RecordHeader{f, 0, kCmdActiveStations, 0, 8}, p);
}

DataRecord decode_data_payload(std::span<const uint8_t> payload) {
  DataRecord r;
  if (payload.size() < kDataPayloadSize) return r;
  const uint8_t* p = payload.data();
  r.timestamp_ms = get_u32(p);
  r.frame_count = get_u32(p + 4);
  r.distortion = static_cast<int32_t>(get_u32(p + 8));
  for (int i = 0; i < 3; ++i) r.position[i] = get_f32(p + 12 + 4 * i);
  for (int i = 0; i < 4; ++i) r.quaternion[i] = get_f32(p + 24 + 4 * i);
  return r;
}

}  // namespace bisector::drivers::polhemus
