// Shared helpers for the Polhemus transport tests: fast driver timings and a reader that
// collects a source's output until a condition holds.
#pragma once

#include <bisector/drivers/polhemus/polhemus_source.h>

#include <chrono>
#include <functional>

namespace bisector::drivers::test {

/// Timings short enough for tests, with the same logic as the lab defaults.
inline polhemus::PolhemusOptions fast_options() {
  polhemus::PolhemusOptions o;
  o.drain_quiet = std::chrono::milliseconds(40);
  o.drain_max = std::chrono::milliseconds(500);
  o.reply_timeout = std::chrono::milliseconds(200);
  o.reinit_wait = std::chrono::milliseconds(400);
  o.watchdog = std::chrono::milliseconds(300);
  o.backoff_initial = std::chrono::milliseconds(20);
  o.backoff_max = std::chrono::milliseconds(100);
  return o;
}

/// Reads from `src` into `all` until `done(all)` or `seconds` pass; returns done's value.
inline bool collect(Source& src, SampleBatch& all, double seconds,
                    const std::function<bool(const SampleBatch&)>& done) {
  const double end = steady_seconds() + seconds;
  while (steady_seconds() < end) {
    SampleBatch b;
    if (src.read(b, std::chrono::milliseconds(20)) == ReadStatus::end) break;
    all.samples.insert(all.samples.end(), b.samples.begin(), b.samples.end());
    all.events.insert(all.events.end(), b.events.begin(), b.events.end());
    if (done(all)) return true;
  }
  return done(all);
}

inline size_t count_events(const SampleBatch& b, SourceEvent::Kind k) {
  size_t n = 0;
  for (const auto& e : b.events) n += e.kind == k;
  return n;
}

}  // namespace bisector::drivers::test
