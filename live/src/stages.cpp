// The live pipeline's stages and what they share (stages.h).
#include "stages.h"

#include <algorithm>
#include <deque>

namespace bisector::live::stages {

double wall() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// ---------------------------------------------------------------- LatencyLog, Counters

void LatencyLog::add(double seconds) {
  if (v_.size() >= kMax) v_[next_++ % kMax] = seconds;
  else v_.push_back(seconds);
}

LatencySummary LatencyLog::summary() const {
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

void Counters::add_read(const drivers::SampleBatch& batch) {
  std::lock_guard lock(mu_);
  c_.samples += batch.samples.size();
  for (const auto& e : batch.events) {
    if (e.kind == drivers::SourceEvent::Kind::resync) c_.resyncs += std::max<uint64_t>(e.count, 1);
    if (e.kind == drivers::SourceEvent::Kind::dropped_frames) c_.device_dropped_frames += e.count;
  }
}

void Counters::add_decimated() {
  std::lock_guard lock(mu_);
  ++c_.decimated;
}

void Counters::set_assembly(const pipeline::AssemblyStats& a) {
  std::lock_guard lock(mu_);
  c_.frames = a.frames;
  c_.invalid_frames = a.invalid_frames;
  c_.rejected_poses = a.rejected;
  c_.held_poses = a.held;
}

void Counters::add_recorded(size_t samples) {
  std::lock_guard lock(mu_);
  c_.recorded += samples;
}

void Counters::add_feature(const FeatureJob& job) {
  std::lock_guard lock(mu_);
  ++c_.features;
  if (!job.feature.valid) ++c_.invalid_features;
  feature_lat_.add(job.done - job.arrival);
  c_.stream_seconds = job.feature.time;
}

void Counters::set_keyframes(uint64_t n) {
  std::lock_guard lock(mu_);
  c_.keyframes = n;
}

void Counters::add_event(std::optional<double> latency) {
  std::lock_guard lock(mu_);
  ++c_.events;
  if (latency) event_lat_.add(*latency);
}

void Counters::set_wall(double seconds) {
  std::lock_guard lock(mu_);
  c_.wall_seconds = seconds;
}

LiveCounters Counters::snapshot() const {
  std::lock_guard lock(mu_);
  LiveCounters r = c_;
  r.feature_latency = feature_lat_.summary();
  r.event_latency = event_lat_.summary();
  return r;
}

// ---------------------------------------------------------------- Reorder

std::optional<std::pair<uint64_t, FrameJob>> Reorder::take(FrameQueue& frames, std::chrono::milliseconds timeout) {
  std::lock_guard take(take_mu_);
  {
    std::unique_lock lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return waiting_.size() < limit_ || aborted_; }) || aborted_)
      return std::nullopt;
  }
  std::optional<FrameJob> job = frames.pop(timeout);
  if (!job) return std::nullopt;
  return std::make_pair(next_seq_++, std::move(*job));
}

void Reorder::put(uint64_t seq, FeatureJob result) {
  std::lock_guard lock(mu_);
  waiting_.emplace(seq, std::move(result));
  cv_.notify_all();
}

void Reorder::worker_done() {
  std::lock_guard lock(mu_);
  --workers_;
  cv_.notify_all();
}

Reorder::Next Reorder::next(FeatureJob& out, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  auto ready = [&] { return !waiting_.empty() && waiting_.begin()->first == want_; };
  cv_.wait_for(lock, timeout, [&] { return ready() || workers_ == 0 || aborted_; });
  if (ready()) {
    out = std::move(waiting_.begin()->second);
    waiting_.erase(waiting_.begin());
    ++want_;
    cv_.notify_all();  // room for the workers
    return Next::result;
  }
  return aborted_ || (workers_ == 0 && waiting_.empty()) ? Next::end : Next::waiting;
}

void Reorder::abort() {
  aborted_ = true;
  std::lock_guard lock(mu_);
  cv_.notify_all();
}

// ---------------------------------------------------------------- the stages

void ingest(drivers::Source& source, const RigConfig& rig, const LiveConfig& live, const std::vector<EventSink*>& sinks,
            FrameQueue& frames, BatchQueue* batches, Counters& counters) {
  // However ingest ends, the recorder drains what it was given and closes the file; the
  // feature stage drains the frames.
  struct Close {
    FrameQueue& frames;
    BatchQueue* batches;
    ~Close() {
      if (batches) batches->close();
      frames.close();
    }
  } close{frames, batches};
  pipeline::FrameAssembler assembler(rig, live);
  const double period = 1.0 / live.feature_rate;
  double last_passed = -1e300;
  drivers::SampleBatch batch;
  std::vector<RigFrame> out;
  auto dispatch = [&](double arrival) {
    for (RigFrame& f : out) {
      for (EventSink* s : sinks) s->on_frame(f);
      if (f.time - last_passed < period * 0.999) {
        counters.add_decimated();
        continue;
      }
      last_passed = f.time;
      frames.push(FrameJob{std::move(f), arrival});
    }
    out.clear();
  };
  while (true) {
    batch.clear();
    const auto st = source.read(batch, std::chrono::milliseconds(50));
    const double arrival = wall();
    for (const auto& s : batch.samples) assembler.push(s, out);
    counters.add_read(batch);
    // To the recorder before the frames go to the feature stage (which may wait in replay).
    if (batches && (!batch.samples.empty() || !batch.events.empty())) batches->push(std::move(batch));
    dispatch(arrival);
    if (st == drivers::ReadStatus::end) break;
  }
  assembler.finish(out);
  dispatch(wall());
  counters.set_assembly(assembler.stats());
}

void record(BatchQueue& batches, std::optional<replay::SessionWriter>& writer, Counters& counters) {
  try {
    while (true) {
      std::optional<drivers::SampleBatch> b = batches.pop(std::chrono::milliseconds(100));
      if (!b) {
        if (batches.closed_and_empty()) break;
        continue;
      }
      writer->write(b->samples);
      for (const auto& e : b->events) writer->write_event(e);
      counters.add_recorded(b->samples.size());
    }
    writer->close();
  } catch (...) {
    batches.close();  // ingest must not wait for a recorder that is gone
    writer.reset();   // closes the file (a second write error is only logged)
    throw;
  }
}

void feature_worker(FrameQueue& frames, Reorder& results, const pipeline::FeatureEngine& engine,
                    const std::function<void(const RigFrame&)>& fault) {
  // However the loop ends (the queue drained, or a throw), this worker is no longer running:
  // the recognizer stage ends once every worker has. A throw fails the run (the runner aborts
  // it), so the recognizer stage never waits for this frame's result.
  struct Done {
    Reorder& r;
    ~Done() { r.worker_done(); }
  } done{results};
  while (!results.aborted()) {
    auto job = results.take(frames, std::chrono::milliseconds(50));
    if (!job) {
      if (frames.closed_and_empty()) break;
      continue;
    }
    if (fault) fault(job->second.frame);
    results.put(job->first, FeatureJob{engine.compute(job->second.frame), job->second.arrival, wall()});
  }
}

void recognize(Reorder& results, recognizer::OnlineRecognizer* recognizer, const std::vector<EventSink*>& sinks,
               Counters& counters, const std::function<LiveCounters()>& snapshot, double tick_interval) {
  double last_tick = wall();
  std::deque<std::pair<double, double>> arrivals;  // (stream time, wall arrival) of recent frames
  auto deliver = [&](const std::vector<recognizer::InteractionEvent>& evs) {
    for (const auto& e : evs) {
      std::optional<double> latency;
      for (const auto& [t, a] : arrivals)
        if (t >= e.end_time) {
          latency = wall() - a;
          break;
        }
      counters.add_event(latency);
      for (EventSink* s : sinks) s->on_event(e);
    }
  };
  FeatureJob job;
  while (true) {
    const Reorder::Next n = results.next(job, std::chrono::milliseconds(100));
    if (n == Reorder::Next::end) break;
    if (n == Reorder::Next::result) {
      const auto& f = job.feature;
      counters.add_feature(job);
      arrivals.emplace_back(f.time, job.arrival);
      if (arrivals.size() > 2048) arrivals.pop_front();
      for (EventSink* s : sinks) s->on_feature(f);
      if (recognizer) {
        deliver(recognizer->push(f));
        for (const recognizer::ProvisionalLabel& pl : recognizer->take_provisional())
          for (EventSink* s : sinks) s->on_provisional(pl);
        counters.set_keyframes(recognizer->keyframes());
      }
    }
    if (wall() - last_tick >= tick_interval) {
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

}  // namespace bisector::live::stages
