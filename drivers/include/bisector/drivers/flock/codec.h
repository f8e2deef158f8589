// The Ascension Flock of Birds / trakSTAR POS_QUAT record decoder (shared/design/
// PROTOCOLS.md): a pure state machine, bytes in, samples and resync events out. A record is
// 7 words of two bytes (position x, y, z; quaternion w, x, y, z), 14 bytes, plus the bird's
// address byte in group mode. Only the first byte of a record has bit 7 (the phasing bit)
// set, so framing is recovered at the next such byte after garbage: SYNCING waits for it,
// RECORD collects the rest, and a phasing bit inside a record restarts it there.
#pragma once

#include <bisector/drivers/source.h>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace bisector::drivers::flock {

inline constexpr size_t kRecordSize = 14;  ///< POS_QUAT, without the group-mode address
inline constexpr int kMaxAddress = 30;     ///< FBB addresses 1..30 (extended mode: 126)
inline constexpr double kMetresPerInch = 0.0254;

/// The Flock of Birds command bytes used by a driver (RS-232 or trakSTAR USB).
inline constexpr uint8_t kCmdPoint = 0x42, kCmdRun = 0x46, kCmdSleep = 0x47, kCmdExamine = 0x4F,
                         kCmdChange = 0x50, kCmdPosAngles = 0x59, kCmdPosQuat = 0x5D,
                         kCmdHemisphere = 0x4C, kCmdReset = 0x62, kAddressBase = 0xF0;

struct FlockCodecOptions {
  double range_inches = 36.0;  ///< transmitter range R: 36 (standard), 72 or 144 (extended)
  bool group_mode = false;     ///< records end with the bird's address byte
  /// Sensor id of bird address a (group mode) is a - 1 + sensor_id_base; without group mode
  /// every record is sensor sensor_id_base.
  uint16_t sensor_id_base = 0;
  double nominal_rate = 100.0;  ///< Hz, for time stamps of offline data (host time NaN)
};

struct FlockCounters {
  uint64_t bytes = 0;    ///< bytes fed
  uint64_t records = 0;  ///< well-framed records
  uint64_t samples = 0;  ///< of them, with a unit quaternion (the others: status invalid)
  uint64_t resyncs = 0;  ///< runs of skipped bytes
  uint64_t bytes_skipped = 0;
  uint64_t bad_address = 0;  ///< group-mode records with an address outside 1..30
};

class FlockCodec {
 public:
  enum class State : uint8_t { syncing, record };

  explicit FlockCodec(FlockCodecOptions opts = {});

  /// Decodes `bytes`, which arrived at `host_time` (s; NaN for offline data, when host and
  /// device time are the frame number divided by the nominal rate). Appends to `out`.
  void feed(std::span<const uint8_t> bytes, double host_time, SampleBatch& out);
  /// Forgets a partial record (after a reconnect). Counters are kept.
  void reset_stream();

  State state() const { return state_; }
  const FlockCounters& counters() const { return counters_; }

 private:
  void record(double host_time, SampleBatch& out);
  void end_skip(double host_time, SampleBatch& out);

  FlockCodecOptions opts_;
  FlockCounters counters_;
  State state_ = State::syncing;
  std::array<uint8_t, kRecordSize + 1> rec_{};
  size_t have_ = 0;
  uint64_t frame_ = 0;          ///< frame number: records (group mode: rounds of addresses)
  int last_address_ = 1 << 30;  ///< group mode: a new round starts when the address does not rise
  uint64_t skip_run_ = 0, skip_start_ = 0;
};

/// The signed 16-bit value of word `i` of a record: ((b[2i+1] << 7) | (b[2i] & 0x7f)) << 2.
int16_t record_word(std::span<const uint8_t> rec, int i);

/// Encodes a POS_QUAT record of `pose` (metres; world-from-sensor as sent) for tests and
/// emulators; `address` > 0 appends the group-mode address byte. Positions beyond the range
/// are clamped.
void append_pos_quat(std::vector<uint8_t>& out, const Pose& pose, double range_inches,
                     int address = 0);

}  // namespace bisector::drivers::flock
