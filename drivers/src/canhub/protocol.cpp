// CAN hub v1 payload encoding (little-endian).
#include <bisector/drivers/canhub/protocol.h>

#include <algorithm>
#include <cmath>

namespace bisector::drivers::canhub {

namespace {

void put_i16(CanFrame& f, int at, double v) {
  const long r = std::lround(std::clamp(v, -32767.0, 32767.0));
  const uint16_t u = static_cast<uint16_t>(static_cast<int16_t>(r));
  f.data[at] = static_cast<uint8_t>(u & 0xff);
  f.data[at + 1] = static_cast<uint8_t>(u >> 8);
}

}  // namespace

CanFrame encode_sync(const SyncPayload& s) {
  CanFrame f;
  f.id = kSyncId;
  f.dlc = 8;
  for (int i = 0; i < 4; ++i) f.data[i] = static_cast<uint8_t>(s.hub_time_us >> (8 * i));
  f.data[4] = static_cast<uint8_t>(s.frame_counter & 0xff);
  f.data[5] = static_cast<uint8_t>(s.frame_counter >> 8);
  f.data[6] = s.sensor_count;
  f.data[7] = s.rate_half_hz;
  return f;
}

CanFrame encode_position(int sensor, const Eigen::Vector3d& position, uint8_t counter_low,
                         uint8_t status) {
  CanFrame f;
  f.id = kPositionBase + static_cast<uint32_t>(sensor);
  f.dlc = 8;
  for (int i = 0; i < 3; ++i) put_i16(f, 2 * i, position[i] / kMetresPerPositionUnit);
  f.data[6] = counter_low;
  f.data[7] = status;
  return f;
}

CanFrame encode_orientation(int sensor, const Eigen::Quaterniond& q, uint8_t counter_low) {
  const Eigen::Quaterniond n = q.normalized();
  CanFrame f;
  f.id = kOrientationBase + static_cast<uint32_t>(sensor);
  f.dlc = 8;
  put_i16(f, 0, n.x() * kQuaternionScale);
  put_i16(f, 2, n.y() * kQuaternionScale);
  put_i16(f, 4, n.z() * kQuaternionScale);
  f.data[6] = counter_low;
  f.data[7] = n.w() < 0 ? 1 : 0;
  return f;
}

CanFrame encode_heartbeat(int node, uint8_t state) {
  CanFrame f;
  f.id = kHeartbeatBase + static_cast<uint32_t>(node);
  f.dlc = 1;
  f.data[0] = state;
  return f;
}

SyncPayload decode_sync(const CanFrame& f) {
  SyncPayload s;
  s.hub_time_us = uint32_t(f.data[0]) | uint32_t(f.data[1]) << 8 | uint32_t(f.data[2]) << 16 |
                  uint32_t(f.data[3]) << 24;
  s.frame_counter = static_cast<uint16_t>(f.data[4] | (f.data[5] << 8));
  s.sensor_count = f.data[6];
  s.rate_half_hz = f.data[7];
  return s;
}

}  // namespace bisector::drivers::canhub
