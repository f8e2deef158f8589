// The Polhemus Liberty/Patriot/Latus binary record: layout, constants, and an encoder (used
// by the emulated device, tests and fuzz seeds). Facts from docs/protocols.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace bisector::drivers::polhemus {

/// The device family, as told by the 2-byte magic that opens every binary record.
enum class Family : uint8_t { liberty = 0, patriot = 1, latus = 2 };
std::string_view family_name(Family f);
/// The record magic of a family: "LY", "PA", "LU".
std::array<uint8_t, 2> family_magic(Family f);
/// The family whose magic is (a, b), if any.
std::optional<Family> family_from_magic(uint8_t a, uint8_t b);

inline constexpr size_t kHeaderSize = 8;
/// The largest payload a record may announce; anything above is garbage (the longest real
/// reply, a full 16-station status record, is far below this).
inline constexpr uint16_t kMaxPayload = 512;
/// Stations are 1-based; Liberty 240/16 has the most.
inline constexpr int kMaxStations = 16;

/// Command bytes seen in record headers.
inline constexpr uint8_t kCmdContinuous = 'C';     ///< a record of continuous output
inline constexpr uint8_t kCmdSingle = 'P';         ///< a record answering a single-shot P
inline constexpr uint8_t kCmdActiveStations = 21;  ///< ^U: detected/active station masks

/// Payload of one station's record for the output list O*,8,9,11,3,7:
/// u32 timestamp_ms, u32 frame_count, i32 distortion, f32 x, y, z, f32 qw, qx, qy, qz (LE).
inline constexpr uint16_t kDataPayloadSize = 40;

/// The distortion word, as we interpret it (Liberty item 11): bits 0..7 a distortion level
/// 0..255 (0 none); a negative word (bit 31) means the sensor is outside the motion box.
inline constexpr int32_t kDistortionOutOfRange = INT32_MIN;

struct RecordHeader {
  Family family = Family::liberty;
  uint8_t station = 0;  ///< 1-based; 0 in replies that concern the whole unit
  uint8_t command = 0;
  uint8_t error = 0;  ///< device error code (0 none)
  uint16_t payload_size = 0;
};

/// One station's data record, decoded but still in device units.
struct DataRecord {
  uint32_t timestamp_ms = 0;
  uint32_t frame_count = 0;
  int32_t distortion = 0;
  std::array<float, 3> position{};              ///< device units (cm after U1)
  std::array<float, 4> quaternion{1, 0, 0, 0};  ///< w, x, y, z
};

/// Appends a record header + payload to `out`.
void append_record(std::vector<uint8_t>& out, const RecordHeader& h,
                   std::span<const uint8_t> payload);
/// Appends a continuous-output data record for `station`.
void append_data_record(std::vector<uint8_t>& out, Family f, uint8_t station, const DataRecord& r,
                        uint8_t command = kCmdContinuous);
/// Appends the ^U0 reply: u32 detected mask, u32 active mask (bit i = station i+1).
void append_station_reply(std::vector<uint8_t>& out, Family f, uint32_t detected, uint32_t active);
/// Decodes a data payload (exactly kDataPayloadSize bytes).
DataRecord decode_data_payload(std::span<const uint8_t> payload);

}  // namespace bisector::drivers::polhemus
