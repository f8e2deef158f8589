// The hand-over between a device thread and Source::read(): batches pushed by the device
// thread, taken (all at once) by the consumer with a timeout. Bounded: when the consumer
// falls far behind, the oldest samples are dropped and counted (live data, never silently).
#pragma once

#include <bisector/drivers/source.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>

namespace bisector::drivers::detail {

class SourceQueue {
 public:
  explicit SourceQueue(size_t max_samples = 240 * 16 * 30) : max_(max_samples) {}

  void push(SampleBatch&& b) {
    if (b.samples.empty() && b.events.empty()) return;
    {
      std::lock_guard lock(mu_);
      for (auto& s : b.samples) samples_.push_back(std::move(s));
      for (auto& e : b.events) events_.push_back(std::move(e));
      while (samples_.size() > max_) {
        samples_.pop_front();
        ++overflow_;
      }
    }
    b.clear();
    cv_.notify_all();
  }

  /// Moves everything queued into `out`; waits up to `timeout` for something.
  ReadStatus pop(SampleBatch& out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, timeout, [&] { return stopped_ || !samples_.empty() || !events_.empty(); });
    if (samples_.empty() && events_.empty())
      return stopped_ ? ReadStatus::end : ReadStatus::timeout;
    if (overflow_ > 0) {
      SourceEvent e;
      e.kind = SourceEvent::Kind::info;
      e.time = samples_.empty() ? 0.0 : samples_.front().host_time;
      e.count = overflow_;
      e.message = "reader fell behind: " + std::to_string(overflow_) + " samples dropped";
      out.events.push_back(std::move(e));
      overflow_ = 0;
    }
    out.samples.insert(out.samples.end(), std::make_move_iterator(samples_.begin()),
                       std::make_move_iterator(samples_.end()));
    out.events.insert(out.events.end(), std::make_move_iterator(events_.begin()),
                      std::make_move_iterator(events_.end()));
    samples_.clear();
    events_.clear();
    return ReadStatus::data;
  }

  /// Readers see the end once the queue is drained; sleepers wake at once.
  void stop() {
    {
      std::lock_guard lock(mu_);
      stopped_ = true;
    }
    cv_.notify_all();
    stop_cv_.notify_all();
  }
  bool stopped() const {
    std::lock_guard lock(mu_);
    return stopped_;
  }
  /// Sleeps up to `d`, waking early on stop(); returns false if stopped.
  bool sleep_for(std::chrono::milliseconds d) {
    std::unique_lock lock(mu_);
    stop_cv_.wait_for(lock, d, [&] { return stopped_; });
    return !stopped_;
  }
  void wake_sleepers() { stop_cv_.notify_all(); }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_, stop_cv_;
  std::deque<SensorSample> samples_;
  std::deque<SourceEvent> events_;
  size_t max_;
  uint64_t overflow_ = 0;
  bool stopped_ = false;
};

}  // namespace bisector::drivers::detail
