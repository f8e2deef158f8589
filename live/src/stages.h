// The live pipeline's stages, each a function over the queues it reads and writes, and the
// little they share: the run's counters (one lock) and the hand-off that puts feature results
// back in frame order. OnlinePipeline::run (pipeline.cpp) starts each on its own thread and
// joins them; a stage that throws fails the run there.
//
//   source --ingest--> frames --feature_worker (N)--> Reorder --recognize--> sinks
//             \--> batches --record--> session file
#pragma once

#include <bisector/live/pipeline.h>
#include <bisector/pipeline/bounded_queue.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/replay/session.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace bisector::live::stages {

/// Wall time in seconds (steady clock).
double wall();

struct FrameJob {
  RigFrame frame;
  double arrival = 0.0;  ///< wall time the frame's last sample arrived
};

struct FeatureJob {
  pipeline::FrameFeature feature;
  double arrival = 0.0;
  double done = 0.0;  ///< wall time the feature was computed
};

using FrameQueue = pipeline::BoundedQueue<FrameJob>;
using BatchQueue = pipeline::BoundedQueue<drivers::SampleBatch>;

/// Latency samples, kept bounded (a reservoir of the most recent ones).
class LatencyLog {
 public:
  void add(double seconds);
  LatencySummary summary() const;

 private:
  static constexpr size_t kMax = 200000;
  std::vector<double> v_;
  size_t next_ = 0;
};

/// The run's counters and latencies. Every stage adds to them; counters() reads a snapshot.
class Counters {
 public:
  void add_read(const drivers::SampleBatch& batch);
  void add_decimated();
  void set_assembly(const pipeline::AssemblyStats& stats);
  void add_recorded(size_t samples);
  void add_feature(const FeatureJob& job);
  void set_keyframes(uint64_t n);
  /// An event, with the time from its last key-frame's arrival when known.
  void add_event(std::optional<double> latency);
  void set_wall(double seconds);
  LiveCounters snapshot() const;

 private:
  mutable std::mutex mu_;
  LiveCounters c_;
  LatencyLog feature_lat_, event_lat_;
};

/// Feature results back in frame order. A worker takes a frame and its sequence number in one
/// step (take), so the results have no gaps; the recognizer stage takes them in that order
/// (next). Bounded: while `limit` results wait for an earlier one, workers take no frame (a
/// slow sink holds up recognition; live, the frame queue then drops the oldest, counted).
/// abort() wakes every wait, so no stage waits for a result that will never come.
class Reorder {
 public:
  Reorder(size_t limit, int workers) : limit_(limit), workers_(workers) {}
  /// The next frame of `frames` and its number; nullopt on timeout, after abort(), or when the
  /// queue is closed and drained (frames.closed_and_empty()).
  std::optional<std::pair<uint64_t, FrameJob>> take(FrameQueue& frames, std::chrono::milliseconds timeout);
  void put(uint64_t seq, FeatureJob result);
  /// A worker has ended (drained, or failed): next() ends once every worker has.
  void worker_done();
  enum class Next { result, waiting, end };
  /// `result`: the next in frame order, in `out`. `end`: every worker is done and every result
  /// taken, or the run was aborted (the results in order before the failure come first).
  Next next(FeatureJob& out, std::chrono::milliseconds timeout);
  void abort();
  bool aborted() const { return aborted_; }

 private:
  const size_t limit_;
  std::mutex take_mu_;  // held while a worker waits for room and a frame: numbers in queue order
  uint64_t next_seq_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<uint64_t, FeatureJob> waiting_;
  uint64_t want_ = 0;
  int workers_;
  std::atomic<bool> aborted_{false};
};

/// Reads the source until it ends: every batch to `batches` (when recording; closed however
/// ingest ends), frames assembled, every frame to the sinks' on_frame, the feature rate kept,
/// the rest to `frames` (closed at the end).
void ingest(drivers::Source& source, const RigConfig& rig, const LiveConfig& live, const std::vector<EventSink*>& sinks,
            FrameQueue& frames, BatchQueue* batches, Counters& counters);

/// Every batch, in order, to the session file, then closes it. A write error (disk full)
/// throws with the file and offset; what was written before stays readable, the file is closed
/// and `batches` closed so that ingest never waits for a recorder that is gone.
void record(BatchQueue& batches, std::optional<replay::SessionWriter>& writer, Counters& counters);

/// One of the feature stage's threads: frames to features until the queue drains or the run
/// is aborted. `fault` (tests) is called before each frame's feature.
void feature_worker(FrameQueue& frames, Reorder& results, const pipeline::FeatureEngine& engine,
                    const std::function<void(const RigFrame&)>& fault);

/// Features in frame order to key-frames, the recognizer (if any) and the sinks; a tick to the
/// sinks every `tick_interval` s of wall time; the recognizer's last matches at the end.
void recognize(Reorder& results, recognizer::OnlineRecognizer* recognizer, const std::vector<EventSink*>& sinks,
               Counters& counters, const std::function<LiveCounters()>& snapshot, double tick_interval);

}  // namespace bisector::live::stages
