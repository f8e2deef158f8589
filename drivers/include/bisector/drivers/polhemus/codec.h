// The Polhemus byte-stream decoder: a pure state machine (bytes in, samples, events and
// command replies out), after VRPN's: SYNCING looks for a record magic, AWAITING_STATION
// range-checks the station, HEADER checks the announced size, PARTIAL waits for the payload.
// Any mismatch advances one byte and counts toward a resync.
#pragma once

#include <bisector/drivers/clock_filter.h>
#include <bisector/drivers/polhemus/records.h>
#include <bisector/drivers/source.h>

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace bisector::drivers::polhemus {

/// A record that is not station data: the answer to a command (^U0, errors, ...).
struct Reply {
  RecordHeader header;
  std::vector<uint8_t> payload;
};

struct CodecOptions {
  double metres_per_unit = 0.01;  ///< after U1 the device reports centimetres
  int max_stations = kMaxStations;
  /// Accept only this family's magic (once known, a stray "PA" in a Liberty stream is noise).
  std::optional<Family> family;
  /// Sensor id of station s is s - 1 + sensor_id_base (device channels, see rig.h).
  uint16_t sensor_id_base = 0;
  size_t clock_window = 2048;
};

struct CodecCounters {
  uint64_t bytes = 0;    ///< bytes fed
  uint64_t records = 0;  ///< well-formed records decoded (data and replies)
  uint64_t samples = 0;
  uint64_t resyncs = 0;  ///< runs of skipped bytes
  uint64_t bytes_skipped = 0;
  uint64_t dropped_frames = 0;
  uint64_t unexpected_records = 0;  ///< data records of a different output list
};

class Codec {
 public:
  enum class State : uint8_t { syncing, awaiting_station, header, partial };

  explicit Codec(CodecOptions opts = {});

  /// Decodes `bytes`, which arrived at `host_time` (host steady clock, s). For offline data
  /// with no host clock pass NaN: host time is then the device time. Appends samples and
  /// events to `out`, command replies to `replies` (if given; else they are dropped).
  void feed(std::span<const uint8_t> bytes, double host_time, SampleBatch& out,
            std::vector<Reply>* replies = nullptr);
  /// Forgets any partial record, the frame counter and the clock fit (after a reconnect or
  /// a device clock reset with Q0). Counters are kept.
  void reset_stream();

  State state() const { return state_; }
  const CodecCounters& counters() const { return counters_; }
  /// The family seen in the last well-formed record, if any.
  std::optional<Family> family() const { return seen_family_; }
  const ClockFilter& clock() const { return clock_; }

 private:
  void skip_one();
  bool dispatch(const RecordHeader& h, const uint8_t* payload, double host_time, SampleBatch& out,
                std::vector<Reply>* replies);

  CodecOptions opts_;
  State state_ = State::syncing;
  std::vector<uint8_t> buf_;  ///< unconsumed bytes; parsing starts at pos_
  size_t pos_ = 0;
  uint64_t stream_offset_ = 0;  ///< stream offset of buf_[0]
  uint64_t skip_run_ = 0;       ///< bytes skipped since the last good record
  uint64_t skip_start_ = 0;     ///< stream offset where that run began
  std::optional<Family> seen_family_;
  // Device counters extended past their 32-bit wrap.
  std::optional<uint32_t> last_frame_raw_;
  uint64_t frame_hi_ = 0;
  std::optional<uint32_t> last_ts_raw_;
  uint64_t ts_hi_ = 0;
  std::optional<uint64_t> last_frame_;
  double frame_host_ = 0.0;  ///< filtered host time of last_frame_
  ClockFilter clock_;
  CodecCounters counters_;
  bool warned_unexpected_ = false;
};

}  // namespace bisector::drivers::polhemus
