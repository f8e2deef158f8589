// Host time from a device clock: a line fit of host arrival time against device time, so
// samples carry the host time at which the device measured them, free of USB/serial jitter
// and corrected for the drift between the two crystals.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>

namespace bisector::drivers {

/// Fits host = offset + slope * device over a sliding window of observations. The slope is
/// a least-squares fit (drift); the offset is the lower envelope (the smallest transport
/// delay seen), because delays are never negative: the earliest arrival is the best
/// estimate of when the device measured. Amortised O(1) per update.
class ClockFilter {
 public:
  /// `window`: observations kept (at 240 Hz, 2048 is 8.5 s).
  explicit ClockFilter(size_t window = 2048);

  /// Adds one observation (device time, host arrival time, seconds) and returns the
  /// filtered host time of `device`. Results never decrease.
  double update(double device, double host);
  /// The filtered host time of a device time, with the current fit.
  double map(double device) const;
  /// Forgets everything (after a device clock reset or a reconnect).
  void reset();
  /// Host seconds per device second minus one (0 until there is a span of data).
  double drift() const { return slope_ - 1.0; }
  size_t size() const { return obs_.size(); }

 private:
  void refit();

  struct Obs {
    double d, h;
  };
  size_t window_;
  std::deque<Obs> obs_;
  // Running sums relative to the first observation, for a well-conditioned fit.
  double d0_ = 0.0, h0_ = 0.0;
  double sd_ = 0, sh_ = 0, sdd_ = 0, sdh_ = 0;
  double slope_ = 1.0;
  double offset_ = 0.0;  ///< host - h0_ at device d0_ (relative)
  double last_ = -1e300;
  uint32_t since_refit_ = 0;
};

}  // namespace bisector::drivers
