// The one door every sample stream comes through: hardware drivers and the replay source
// implement Source, and every stage behind it is the same code live and in replay.
#pragma once

#include <bisector/rig.h>
#include <bisector/sample.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace bisector::drivers {

/// Something that happened to the stream rather than a sample: the stream records it.
struct SourceEvent {
  enum class Kind : uint8_t {
    connected = 0,
    disconnected = 1,  ///< device lost (unplug, watchdog); a gap starts at `time`
    reconnected = 2,   ///< device back; the gap ends at `time`
    resync = 3,        ///< garbage skipped in the byte stream (`count` bytes)
    dropped_frames = 4,///< device frame counter jumped (`count` frames lost)
    reset = 5,         ///< the driver reset the device
    info = 6,          ///< anything else worth logging (`message`)
  };
  Kind kind = Kind::info;
  double time = 0.0;      ///< host time, s
  uint64_t count = 0;
  std::string message;
};
std::string_view event_kind_name(SourceEvent::Kind k);

/// What one read() returned.
enum class ReadStatus {
  data,     ///< samples and/or events were appended
  timeout,  ///< nothing arrived within the timeout (not an error)
  end,      ///< the stream has ended (replay finished, stop() called); no more data
};

struct SampleBatch {
  std::vector<SensorSample> samples;
  std::vector<SourceEvent> events;
  void clear() {
    samples.clear();
    events.clear();
  }
};

/// Counters every source keeps.
struct SourceStats {
  uint64_t samples = 0;
  uint64_t resyncs = 0;
  uint64_t dropped_frames = 0;
  uint64_t reconnects = 0;
};

/// A labelled stretch of the stream (recording time), as the source knows it.
struct StreamLabel {
  std::string label;
  double start = 0.0;  ///< s, host time
  double end = 0.0;
  std::string object;  ///< may be empty
};

/// What a source knows about its stream beyond the samples: for a replayed session its
/// recording's metadata and labelled segments (the ground truth of an evaluation, what a copy
/// keeps); live, nothing.
struct StreamInfo {
  std::string subject;
  std::string object;
  std::string notes;
  std::map<std::string, std::string> extra;
  std::vector<StreamLabel> labels;
};

class Source {
 public:
  virtual ~Source() = default;
  /// A one-line description ("replay:foo.bsn x1.0", "polhemus-usb:0f44:ff12 serial ...").
  virtual std::string describe() const = 0;
  /// True for hardware: the consumer may drop when behind. False for replay: it must not.
  virtual bool is_live() const = 0;
  /// The rig the stream was recorded with, if the source knows it (replay does).
  virtual std::optional<RigConfig> rig() const { return std::nullopt; }
  /// Nominal device frame rate, Hz (0 if unknown).
  virtual double nominal_rate() const { return 0.0; }
  /// What the source knows of the stream beyond its samples (nothing, for live hardware).
  virtual StreamInfo stream_info() const { return {}; }
  /// Appends what has arrived to `out`, waiting at most `timeout` for something.
  /// Thread-safe against stop() only.
  virtual ReadStatus read(SampleBatch& out, std::chrono::milliseconds timeout) = 0;
  /// Asks the stream to end; a blocked read() returns soon after with `end`.
  virtual void stop() = 0;
  /// The clock the pipeline runs on, in the samples' host_time base: for replay, recording
  /// time (so replayed time is recording time); live, the host's steady clock.
  virtual double now() const = 0;
  virtual SourceStats stats() const = 0;
};

/// Seconds on the host's steady clock (the host_time base of live sources).
double steady_seconds();

}  // namespace bisector::drivers
