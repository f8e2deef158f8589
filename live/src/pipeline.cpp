// The stage loops of the live pipeline and the runner that wires them to threads.
#include <bisector/live/pipeline.h>

#include <bisector/pipeline/bounded_queue.h>
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/replay/session.h>

#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <map>
#include <thread>

namespace bisector::live {
namespace {

using Clock = std::chrono::steady_clock;
double wall() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

struct FrameJob {
  RigFrame frame;
  double arrival = 0.0;  ///< wall time the frame's last sample arrived
  uint64_t seq = 0;
};

struct FeatureJob {
  pipeline::FrameFeature feature;
  double arrival = 0.0;
  double done = 0.0;
};

/// Latency samples, kept bounded (a reservoir of the most recent ones).
class LatencyLog {
 public:
  void add(double seconds) {
    if (v_.size() >= kMax) v_[next_++ % kMax] = seconds;
    else v_.push_back(seconds);
  }
  LatencySummary summary() const {
    LatencySummary s;
    s.count = v_.size();
    if (v_.empty()) return s;
    std::vector<double> v = v_;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) { return 1000.0 * v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))]; };
    s.p50_ms = at(0.5);
    s.p99_ms = at(0.99);
    s.max_ms = 1000.0 * v.back();
    return s;
  }

 private:
  static constexpr size_t kMax = 200000;
  std::vector<double> v_;
  size_t next_ = 0;
};

}  // namespace

struct OnlinePipeline::Impl {
  drivers::Source& source;
  RigConfig rig;
  std::optional<recognizer::OnlineRecognizer> recognizer;
  LiveOptions opts;
  pipeline::FeatureEngine engine;
  std::vector<EventSink*> sinks;

  pipeline::BoundedQueue<FrameJob> frames;
  // Raw batches from ingest to the recorder: bounded and never dropping (a full queue, a disk
  // slower than the source for minutes, makes ingest wait; the device queue then counts what
  // it drops). The feature stage is not on this path: it cannot cost a recorded sample.
  pipeline::BoundedQueue<drivers::SampleBatch> record_q;
  std::optional<replay::SessionWriter> recorder;  // opened by run(), written by the recorder stage
  bool recording = false;                         // set by run() before the stages start
  // Feature results, put back in frame order by the recognizer stage.
  std::mutex reorder_mu;
  std::condition_variable reorder_cv;
  std::map<uint64_t, FeatureJob> reorder;
  std::mutex take_mu;
  uint64_t next_seq = 0;  // assigned when a worker takes a frame (so drops leave no gap)
  int workers_running = 0;
  size_t reorder_limit = 0;  // results waiting for an earlier frame; workers wait past it

  mutable std::mutex counters_mu;
  LiveCounters c;
  LatencyLog feature_lat, event_lat;
  std::atomic<bool> stopping{false};
  // A stage failed: the first exception, kept for run() to rethrow. Every wait below also
  // wakes on it, so no stage waits for a result that will never come.
  std::atomic<bool> failed{false};
  std::mutex failure_mu;
  std::exception_ptr failure;
  void fail(std::exception_ptr e) {
    {
      std::lock_guard lock(failure_mu);
      if (!failure) failure = e;
    }
    failed = true;
    source.stop();
    frames.close();
    std::lock_guard lock(reorder_mu);
    reorder_cv.notify_all();
  }
  std::atomic<uint64_t> keyframes{0};  // written by the recognizer stage
  std::atomic<uint64_t> recorded{0};   // samples handed to the session writer

  Impl(drivers::Source& src, const RigConfig& r, std::optional<recognizer::OnlineRecognizer> rec, LiveOptions o)
      : source(src),
        rig(r),
        recognizer(std::move(rec)),
        opts(std::move(o)),
        engine(rig, opts.cfg),
        frames(static_cast<size_t>(opts.cfg.live.queue_frames),
               src.is_live() ? pipeline::Backpressure::drop_oldest : pipeline::Backpressure::wait),
        record_q(kRecordBatches, pipeline::Backpressure::wait),
        reorder_limit(2 * static_cast<size_t>(std::max(1, opts.cfg.live.queue_frames))) {}

  static constexpr size_t kRecordBatches = 8192;  // reads (each up to 50 ms of samples)

  LiveCounters snapshot() const {
    std::lock_guard lock(counters_mu);
    LiveCounters r = c;
    r.dropped = frames.dropped();
    r.feature_latency = feature_lat.summary();
    r.event_latency = event_lat.summary();
    r.keyframes = keyframes.load();
    r.recorded = recorded.load();
    return r;
  }

  // Stage 1: read the source, hand every batch to the recorder, assemble frames, keep the
  // feature rate.
  void ingest() {
    // However ingest ends, the recorder drains what it was given and closes the file.
    struct CloseRecording {
      pipeline::BoundedQueue<drivers::SampleBatch>& q;
      ~CloseRecording() { q.close(); }
    } close_recording{record_q};
    pipeline::FrameAssembler assembler(rig, opts.cfg.live);
    const double period = 1.0 / opts.cfg.live.feature_rate;
    double last_passed = -1e300;
    drivers::SampleBatch batch;
    std::vector<RigFrame> out;
    auto dispatch = [&](double arrival) {
      for (RigFrame& f : out) {
        for (EventSink* s : sinks) s->on_frame(f);
        if (f.time - last_passed < period * 0.999) {
          std::lock_guard lock(counters_mu);
          ++c.decimated;
          continue;
        }
        last_passed = f.time;
        frames.push(FrameJob{std::move(f), arrival, 0});
      }
      out.clear();
    };
    while (true) {
      batch.clear();
      const auto st = source.read(batch, std::chrono::milliseconds(50));
      const double arrival = wall();
      for (const auto& s : batch.samples) assembler.push(s, out);
      {
        std::lock_guard lock(counters_mu);
        c.samples += batch.samples.size();
        for (const auto& e : batch.events) {
          if (e.kind == drivers::SourceEvent::Kind::resync) c.resyncs += std::max<uint64_t>(e.count, 1);
          if (e.kind == drivers::SourceEvent::Kind::dropped_frames) c.device_dropped_frames += e.count;
        }
      }
      // To the recorder before the frames go to the feature stage (which may wait in replay).
      if (recording && (!batch.samples.empty() || !batch.events.empty()))
        record_q.push(std::move(batch));
      dispatch(arrival);
      if (st == drivers::ReadStatus::end) break;
    }
    assembler.finish(out);
    dispatch(wall());
    {
      std::lock_guard lock(counters_mu);
      const auto& a = assembler.stats();
      c.frames = a.frames;
      c.invalid_frames = a.invalid_frames;
      c.rejected_poses = a.rejected;
      c.held_poses = a.held;
    }
    frames.close();
  }

  // Stage 1b: the recorder, on its own thread: every batch ingest read, in order, to the
  // session file. A write error (disk full) fails the run with the file and offset; what was
  // written before it stays readable.
  void record() {
    try {
      while (true) {
        std::optional<drivers::SampleBatch> b = record_q.pop(std::chrono::milliseconds(100));
        if (!b) {
          if (record_q.closed_and_empty()) break;
          continue;
        }
        recorder->write(b->samples);
        for (const auto& e : b->events) recorder->write_event(e);
        recorded += b->samples.size();
      }
      recorder->close();
    } catch (...) {
      record_q.close();  // ingest must not wait for a recorder that is gone
      recorder.reset();  // closes the file (a second write error is only logged)
      throw;
    }
  }

  // Stage 2 (several threads): one feature per frame.
  void feature_worker() {
    // However the loop ends (the queue drained, or a throw), this worker is no longer running:
    // the recognizer stage waits on that count.
    struct Done {
      Impl& m;
      ~Done() {
        std::lock_guard lock(m.reorder_mu);
        --m.workers_running;
        m.reorder_cv.notify_all();
      }
    } done{*this};
    try {
      while (!failed) {
        uint64_t seq = 0;
        std::optional<FrameJob> job;
        {
          // Taking a frame and its sequence number is one step, so results have no gaps and
          // keep the queue's order; a worker waiting here holds only take_mu.
          std::lock_guard take(take_mu);
          {
            // A slow or blocked sink holds up the recognizer stage: results wait for it up to
            // reorder_limit, then the workers stop taking frames and the frame queue does what
            // it does when features fall behind (live: drops the oldest, counted).
            std::unique_lock lock(reorder_mu);
            if (!reorder_cv.wait_for(lock, std::chrono::milliseconds(50),
                                     [&] { return reorder.size() < reorder_limit || failed; }))
              continue;
          }
          job = frames.pop(std::chrono::milliseconds(50));
          if (job) seq = next_seq++;
        }
        if (!job) {
          if (frames.closed_and_empty()) break;
          continue;
        }
        if (opts.feature_fault) opts.feature_fault(job->frame);
        FeatureJob r{engine.compute(job->frame), job->arrival, wall()};
        std::lock_guard lock(reorder_mu);
        reorder.emplace(seq, std::move(r));
        reorder_cv.notify_all();
      }
    } catch (...) {
      // This frame's result will never come: fail the run rather than wait for it.
      fail(std::current_exception());
    }
  }

  // Stage 3: features in frame order -> key-frames -> recognizer -> sinks.
  void recognize() {
    uint64_t want = 0;
    double last_tick = wall();
    std::deque<std::pair<double, double>> arrivals;  // (stream time, wall arrival) of recent frames
    auto deliver = [&](const std::vector<recognizer::InteractionEvent>& evs) {
      for (const auto& e : evs) {
        const double now = wall();
        for (const auto& [t, a] : arrivals)
          if (t >= e.end_time) {
            std::lock_guard lock(counters_mu);
            event_lat.add(now - a);
            break;
          }
        {
          std::lock_guard lock(counters_mu);
          ++c.events;
        }
        for (EventSink* s : sinks) s->on_event(e);
      }
    };
    while (true) {
      std::optional<FeatureJob> job;
      {
        std::unique_lock lock(reorder_mu);
        reorder_cv.wait_for(lock, std::chrono::milliseconds(100), [&] {
          return (!reorder.empty() && reorder.begin()->first == want) || workers_running == 0 || failed;
        });
        if (!reorder.empty() && reorder.begin()->first == want) {
          job = std::move(reorder.begin()->second);
          reorder.erase(reorder.begin());
          ++want;
        } else if (failed || (workers_running == 0 && reorder.empty())) {
          // Failed: the frames in order up to the failure are delivered; the rest never come.
          break;
        }
      }
      if (job) {
        const auto& f = job->feature;
        {
          std::lock_guard lock(counters_mu);
          ++c.features;
          if (!f.valid) ++c.invalid_features;
          feature_lat.add(job->done - job->arrival);
          c.stream_seconds = f.time;
        }
        arrivals.emplace_back(f.time, job->arrival);
        if (arrivals.size() > 2048) arrivals.pop_front();
        for (EventSink* s : sinks) s->on_feature(f);
        if (recognizer) {
          deliver(recognizer->push(f));
          for (const recognizer::ProvisionalLabel& pl : recognizer->take_provisional())
            for (EventSink* s : sinks) s->on_provisional(pl);
          keyframes = recognizer->keyframes();
        }
      }
      if (wall() - last_tick >= opts.tick_interval) {
        last_tick = wall();
        Tick t;
        t.counters = snapshot();
        t.stream_time = t.counters.stream_seconds;
        if (recognizer) {
          t.candidate = recognizer->best_candidate();
          t.classes = recognizer->class_candidates();
        }
        for (EventSink* s : sinks) s->on_tick(t);
      }
    }
    if (recognizer) deliver(recognizer->finish());
  }
};

OnlinePipeline::OnlinePipeline(drivers::Source& source, const RigConfig& rig,
                               std::optional<recognizer::OnlineRecognizer> recognizer, LiveOptions opts)
    : impl_(std::make_unique<Impl>(source, rig, std::move(recognizer), std::move(opts))) {}

OnlinePipeline::~OnlinePipeline() = default;

void OnlinePipeline::add_sink(EventSink* sink) { impl_->sinks.push_back(sink); }

void OnlinePipeline::stop() {
  impl_->stopping = true;
  impl_->source.stop();
}

LiveCounters OnlinePipeline::counters() const { return impl_->snapshot(); }

LiveCounters OnlinePipeline::run() {
  Impl& m = *impl_;
  const double t0 = wall();
  int nworkers = m.opts.cfg.live.feature_threads;
  if (nworkers <= 0) nworkers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  m.workers_running = nworkers;
  if (!m.opts.record_path.empty()) {
    // Opened here, so that a file that cannot be created fails the run before it starts.
    replay::SessionMetadata meta;
    meta.sample_rate = m.source.nominal_rate();
    meta.notes = "recorded by bisector live from " + m.source.describe();
    m.recorder.emplace(m.opts.record_path, meta, m.rig);
    m.recording = true;
  }
  boost::asio::thread_pool pool(static_cast<size_t>(nworkers + 3));
  auto guarded = [&](auto fn) {
    return [&, fn] {
      try {
        fn();
      } catch (...) {
        m.fail(std::current_exception());
      }
    };
  };
  boost::asio::post(pool, guarded([&] { m.ingest(); }));
  if (m.recording) boost::asio::post(pool, guarded([&] { m.record(); }));
  for (int i = 0; i < nworkers; ++i) boost::asio::post(pool, guarded([&] { m.feature_worker(); }));
  boost::asio::post(pool, guarded([&] { m.recognize(); }));
  pool.join();
  {
    std::lock_guard lock(m.counters_mu);
    m.c.wall_seconds = wall() - t0;
  }
  LiveCounters c = counters();
  for (EventSink* s : m.sinks) s->close(c);
  if (m.failure) std::rethrow_exception(m.failure);
  return c;
}

}  // namespace bisector::live
