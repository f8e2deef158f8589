// The CAN hub decoder: a pure state machine, CAN frames in, samples and events out.
// A sample is emitted when both halves (position 0x180+s, orientation 0x280+s) carry the
// frame counter byte of the current SYNC; at the next SYNC (or flush) every sensor the SYNC
// announced but that did not complete is reported missing, never paired across frames.
#pragma once

#include <bisector/drivers/canhub/protocol.h>
#include <bisector/drivers/clock_filter.h>
#include <bisector/drivers/source.h>

#include <array>
#include <cstdint>
#include <optional>

namespace bisector::drivers::canhub {

struct HubCodecOptions {
  uint16_t sensor_id_base = 0;  ///< sensor id of index s is s + base (device channels)
  size_t clock_window = 2048;
};

struct HubCounters {
  uint64_t frames = 0;  ///< CAN frames fed
  uint64_t syncs = 0;
  uint64_t samples = 0;     ///< complete samples
  uint64_t missing = 0;     ///< samples reported missing
  uint64_t mismatched = 0;  ///< halves whose counter byte was not the current SYNC's
  uint64_t malformed = 0;   ///< wrong DLC, RTR, index out of range, ...
  uint64_t error_frames = 0;
  uint64_t dropped_frames = 0;
  uint64_t ignored = 0;  ///< ids not in the protocol
};

class HubCodec {
 public:
  explicit HubCodec(HubCodecOptions opts = {});

  /// Decodes one frame that arrived at `host_time` (NaN offline: host time = hub time).
  void feed(const CanFrame& f, double host_time, SampleBatch& out);
  /// Ends the current hub frame (end of stream): its incomplete sensors become missing.
  void flush(SampleBatch& out);
  /// Forgets the current frame and the clock (after a reconnect). Counters are kept.
  void reset_stream();

  const HubCounters& counters() const { return counters_; }
  /// The rate the last SYNC announced, Hz (0 before any).
  double rate() const { return rate_; }

 private:
  struct Half {
    bool have_pos = false, have_rot = false, emitted = false;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    uint8_t status = 0;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    bool q_valid = true;
  };
  void finish_frame(SampleBatch& out);
  void try_emit(int s, SampleBatch& out);
  void event(SampleBatch& out, SourceEvent::Kind k, uint64_t count, std::string msg);

  HubCodecOptions opts_;
  bool in_frame_ = false;
  uint8_t counter_low_ = 0;
  uint8_t sensor_count_ = 0;
  uint64_t frame_no_ = 0;
  double device_time_ = 0.0;
  double host_time_ = 0.0;   ///< filtered host time of the current SYNC
  double event_time_ = 0.0;  ///< arrival time of the frame being decoded
  std::optional<uint16_t> last_counter_;
  std::optional<uint32_t> last_hub_time_;
  uint64_t hub_time_hi_ = 0;
  std::array<Half, kMaxSensors> halves_{};
  std::array<int16_t, 128> node_state_{};
  double last_error_event_ = -1e300;
  double rate_ = 0.0;
  ClockFilter clock_;
  HubCounters counters_;
};

}  // namespace bisector::drivers::canhub
