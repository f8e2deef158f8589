// The live pipeline's runner: the stages (stages.h) on a thread pool, joined by their queues.
#include <bisector/live/pipeline.h>

#include "stages.h"

#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>

#include <algorithm>
#include <exception>
#include <thread>

namespace bisector::live {

using stages::wall;

struct OnlinePipeline::Impl {
  drivers::Source& source;
  RigConfig rig;
  std::optional<recognizer::OnlineRecognizer> recognizer;
  LiveOptions opts;
  pipeline::FeatureEngine engine;
  std::vector<EventSink*> sinks;

  stages::FrameQueue frames;
  // Raw batches from ingest to the recorder: bounded and never dropping (a full queue, a disk
  // slower than the source for minutes, makes ingest wait; the device queue then counts what
  // it drops). The feature stage is not on this path: it cannot cost a recorded sample.
  stages::BatchQueue batches;
  std::optional<replay::SessionWriter> recorder;  // opened by run(), written by the recorder stage
  stages::Counters counters;

  // A stage failed: the first exception, kept for run() to rethrow. The source is stopped and
  // every queue and wait woken, so no stage waits for what will never come.
  std::mutex failure_mu;
  std::exception_ptr failure;
  void fail(std::exception_ptr e, stages::Reorder& results) {
    {
      std::lock_guard lock(failure_mu);
      if (!failure) failure = e;
    }
    source.stop();
    frames.close();
    results.abort();
  }

  static constexpr size_t kRecordBatches = 8192;  // reads (each up to 50 ms of samples)

  Impl(drivers::Source& src, const RigConfig& r, std::optional<recognizer::OnlineRecognizer> rec, LiveOptions o)
      : source(src),
        rig(r),
        recognizer(std::move(rec)),
        opts(std::move(o)),
        engine(rig, opts.cfg),
        frames(static_cast<size_t>(opts.cfg.live.queue_frames),
               src.is_live() ? pipeline::Backpressure::drop_oldest : pipeline::Backpressure::wait),
        batches(kRecordBatches, pipeline::Backpressure::wait) {}

  LiveCounters snapshot() const {
    LiveCounters r = counters.snapshot();
    r.dropped = frames.dropped();
    return r;
  }
};

OnlinePipeline::OnlinePipeline(drivers::Source& source, const RigConfig& rig,
                               std::optional<recognizer::OnlineRecognizer> recognizer, LiveOptions opts)
    : impl_(std::make_unique<Impl>(source, rig, std::move(recognizer), std::move(opts))) {}

OnlinePipeline::~OnlinePipeline() = default;

void OnlinePipeline::add_sink(EventSink* sink) { impl_->sinks.push_back(sink); }

void OnlinePipeline::stop() { impl_->source.stop(); }

LiveCounters OnlinePipeline::counters() const { return impl_->snapshot(); }

LiveCounters OnlinePipeline::run() {
  Impl& m = *impl_;
  const double t0 = wall();
  int nworkers = m.opts.cfg.live.feature_threads;
  if (nworkers <= 0) nworkers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!m.opts.record_path.empty()) {
    // Opened here, so that a file that cannot be created fails the run before it starts.
    replay::SessionMetadata meta;
    meta.sample_rate = m.source.nominal_rate();
    meta.notes = "recorded by bisector live from " + m.source.describe();
    m.recorder.emplace(m.opts.record_path, meta, m.rig);
  }
  const bool recording = m.recorder.has_value();
  // Results waiting for an earlier frame; past this the workers wait (a slow sink).
  stages::Reorder results(2 * static_cast<size_t>(std::max(1, m.opts.cfg.live.queue_frames)), nworkers);
  boost::asio::thread_pool pool(static_cast<size_t>(nworkers + 3));
  auto start = [&](auto stage) {
    boost::asio::post(pool, [&m, &results, stage] {
      try {
        stage();
      } catch (...) {
        m.fail(std::current_exception(), results);
      }
    });
  };
  start([&] { stages::ingest(m.source, m.rig, m.opts.cfg.live, m.sinks, m.frames, recording ? &m.batches : nullptr,
                             m.counters); });
  if (recording) start([&] { stages::record(m.batches, m.recorder, m.counters); });
  for (int i = 0; i < nworkers; ++i)
    start([&] { stages::feature_worker(m.frames, results, m.engine, m.opts.feature_fault); });
  start([&] {
    stages::recognize(results, m.recognizer ? &*m.recognizer : nullptr, m.sinks, m.counters,
                      [&] { return m.snapshot(); }, m.opts.tick_interval);
  });
  pool.join();
  m.counters.set_wall(wall() - t0);
  LiveCounters c = counters();
  for (EventSink* s : m.sinks) s->close(c);
  if (m.failure) std::rethrow_exception(m.failure);
  return c;
}

}  // namespace bisector::live
