// A bounded multi-producer multi-consumer queue joining two streaming stages, with the two
// back-pressure policies the pipeline needs: the producer waits (replay, batch: lossless), or
// the oldest waiting item is dropped and counted (live: fresh data matters more).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace bisector::pipeline {

enum class Backpressure { wait, drop_oldest };

template <typename T>
class BoundedQueue {
 public:
  BoundedQueue(size_t capacity, Backpressure policy) : capacity_(capacity ? capacity : 1), policy_(policy) {}

  /// Adds `item`. With `wait` blocks while full; with `drop_oldest` evicts the oldest item
  /// (counted in dropped()). Returns false if the queue was closed (the item is discarded).
  bool push(T item) {
    std::unique_lock lock(mu_);
    if (policy_ == Backpressure::wait)
      not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    if (items_.size() >= capacity_) {
      items_.pop_front();
      ++dropped_;
    }
    items_.push_back(std::move(item));
    high_water_ = std::max(high_water_, items_.size());
    not_empty_.notify_one();
    return true;
  }

  /// Takes the oldest item, waiting at most `timeout`. nullopt on timeout or when closed and
  /// drained (check closed_and_empty() to tell them apart).
  std::optional<T> pop(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    if (!not_empty_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); }))
      return std::nullopt;
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return item;
  }

  /// No more pushes; consumers drain what is left, then see closed_and_empty().
  void close() {
    std::lock_guard lock(mu_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }
  bool closed_and_empty() const {
    std::lock_guard lock(mu_);
    return closed_ && items_.empty();
  }
  size_t size() const {
    std::lock_guard lock(mu_);
    return items_.size();
  }
  uint64_t dropped() const {
    std::lock_guard lock(mu_);
    return dropped_;
  }
  size_t high_water() const {
    std::lock_guard lock(mu_);
    return high_water_;
  }
  size_t capacity() const { return capacity_; }

 private:
  const size_t capacity_;
  const Backpressure policy_;
  mutable std::mutex mu_;
  std::condition_variable not_empty_, not_full_;
  std::deque<T> items_;
  bool closed_ = false;
  uint64_t dropped_ = 0;
  size_t high_water_ = 0;
};

}  // namespace bisector::pipeline
