// The CAN sensor hub protocol v1 (docs/protocols.md, binding): frame ids, payload layout,
// and encoders for the emulator and tests. CanFrame is our own std-only frame type; the
// SocketCAN adapter converts from struct can_frame.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cstdint>

namespace bisector::drivers::canhub {

/// One classic CAN frame. `id` is the 11- or 29-bit identifier (no flag bits); for error
/// frames it holds the error class bits (linux/can/error.h CAN_ERR_*).
struct CanFrame {
  uint32_t id = 0;
  uint8_t dlc = 0;
  std::array<uint8_t, 8> data{};
  bool extended = false;
  bool rtr = false;
  bool error = false;
  bool operator==(const CanFrame&) const = default;
};

inline constexpr uint32_t kSyncId = 0x080;
inline constexpr uint32_t kPositionBase = 0x180;
inline constexpr uint32_t kOrientationBase = 0x280;
inline constexpr uint32_t kHeartbeatBase = 0x700;
inline constexpr int kMaxSensors = 16;

/// Heartbeat states (CANopen NMT style).
inline constexpr uint8_t kStateBoot = 0;
inline constexpr uint8_t kStateOperational = 5;
inline constexpr uint8_t kStatePreOperational = 127;

/// Position status byte.
inline constexpr uint8_t kHubOk = 0, kHubMissing = 1, kHubOutOfRange = 2, kHubDistorted = 3;

inline constexpr double kMetresPerPositionUnit = 1e-4;  ///< 0.1 mm
inline constexpr double kQuaternionScale = 32767.0;

struct SyncPayload {
  uint32_t hub_time_us = 0;
  uint16_t frame_counter = 0;
  uint8_t sensor_count = 0;
  uint8_t rate_half_hz = 0;  ///< rate in Hz / 2
};

CanFrame encode_sync(const SyncPayload& s);
/// Position of sensor s; `position` in metres (clamped to +-3.2767 m).
CanFrame encode_position(int sensor, const Eigen::Vector3d& position, uint8_t counter_low,
                         uint8_t status);
/// Orientation of sensor s (w, x, y, z; sign of w in flag bit 0).
CanFrame encode_orientation(int sensor, const Eigen::Quaterniond& q, uint8_t counter_low);
CanFrame encode_heartbeat(int node, uint8_t state);

SyncPayload decode_sync(const CanFrame& f);

}  // namespace bisector::drivers::canhub
