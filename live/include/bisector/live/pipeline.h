// The live pipeline: source -> frame assembly -> feature workers -> key-frames and the online
// recognizer -> sinks, as stages joined by bounded queues and run on a Boost.Asio thread pool.
// The same code runs live (frames may be decimated and, past that, dropped and counted) and in
// replay (nothing is dropped: the source waits).
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>
#include <bisector/recognizer/online.h>
#include <bisector/rig.h>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace bisector::live {

/// Median and 99th percentile of a latency, in milliseconds.
struct LatencySummary {
  size_t count = 0;
  double p50_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
};

struct LiveCounters {
  uint64_t samples = 0;          ///< read from the source
  uint64_t recorded = 0;         ///< handed to the session writer (all samples, unless it failed)
  uint64_t frames = 0;           ///< assembled
  uint64_t invalid_frames = 0;   ///< assembled with a bone or the object missing
  uint64_t rejected_poses = 0;   ///< NaN / non-unit / out-of-volume readings
  uint64_t held_poses = 0;       ///< missing readings filled from the last pose
  uint64_t decimated = 0;        ///< frames skipped to keep the feature rate
  uint64_t dropped = 0;          ///< frames dropped because features fell behind (live only)
  uint64_t features = 0;         ///< computed
  uint64_t invalid_features = 0; ///< computed but not valid (no IBS, ...)
  uint64_t keyframes = 0;
  uint64_t events = 0;
  uint64_t resyncs = 0;          ///< reported by the source
  uint64_t device_dropped_frames = 0;
  double stream_seconds = 0.0;   ///< recording time covered
  double wall_seconds = 0.0;
  LatencySummary feature_latency;  ///< sample arrival -> its frame's feature
  LatencySummary event_latency;    ///< arrival of a match's last key-frame -> its event
};

/// What sinks are told every half second or so.
struct Tick {
  double stream_time = 0.0;
  std::optional<recognizer::Candidate> candidate;
  std::vector<recognizer::Candidate> classes;  ///< every class's best candidate now (OnlineRecognizer::class_candidates)
  LiveCounters counters;
};

/// Where events go. Called from one thread (the recognizer's), one call at a time. A sink that
/// is slow holds up recognition only: ingest and the recording go on (live, frames waiting for
/// features are then dropped and counted); events are never dropped. docs/reliability.md.
class EventSink {
 public:
  virtual ~EventSink() = default;
  virtual void on_event(const recognizer::InteractionEvent& e) = 0;
  virtual void on_tick(const Tick&) {}
  /// The provisional label changed (OnlineRecognizer::take_provisional), in stream order.
  virtual void on_provisional(const recognizer::ProvisionalLabel&) {}
  virtual void on_feature(const pipeline::FrameFeature&) {}
  /// Every assembled frame, before decimation (the monitor's bone poses). Called from the
  /// ingest thread, not the recognizer's: it must return at once and never block.
  virtual void on_frame(const RigFrame&) {}
  virtual void close(const LiveCounters&) {}
};

struct LiveOptions {
  PipelineConfig cfg;
  recognizer::RecognizerOptions recognizer;
  /// If set, every raw sample is recorded here (never dropped), by a recorder stage of its own
  /// fed straight from the source's reads: a slow feature stage or sink cannot cost a sample.
  std::string record_path;
  double tick_interval = 0.5;   ///< s of wall time between ticks
  /// Fault injection (tests): called by the feature stage before each frame's feature; an
  /// exception from it fails the stage as a failing feature engine would.
  std::function<void(const RigFrame&)> feature_fault;
};

class OnlinePipeline {
 public:
  /// `recognizer` may be empty (features and counters only). Throws BisectorError if the
  /// feature engine cannot be built (e.g. the object mesh is missing).
  OnlinePipeline(drivers::Source& source, const RigConfig& rig,
                 std::optional<recognizer::OnlineRecognizer> recognizer, LiveOptions opts);
  ~OnlinePipeline();
  void add_sink(EventSink* sink);
  /// Runs until the source ends or stop() is called; drains every stage, joins every thread.
  /// A stage that throws ends the run promptly: the source is stopped, what was recognised
  /// before the failure is delivered and the sinks closed, then the exception is rethrown.
  LiveCounters run();
  /// Thread-safe (call it from a signal handler's executor): ends the stream and drains.
  void stop();
  /// A snapshot, thread-safe.
  LiveCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::live
