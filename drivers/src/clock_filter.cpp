// Line fit of host time against device time (see clock_filter.h for why a lower envelope).
#include <bisector/drivers/clock_filter.h>

#include <algorithm>
#include <cmath>

namespace bisector::drivers {

ClockFilter::ClockFilter(size_t window) : window_(std::max<size_t>(window, 8)) {}

void ClockFilter::reset() {
  obs_.clear();
  sd_ = sh_ = sdd_ = sdh_ = 0;
  slope_ = 1.0;
  offset_ = 0.0;
  last_ = -1e300;
  since_refit_ = 0;
}

void ClockFilter::refit() {
  const double n = static_cast<double>(obs_.size());
  const double var = sdd_ - sd_ * sd_ / n;
  const double span = obs_.back().d - obs_.front().d;
  // Fit the drift only over a useful span; a short span would turn jitter into slope.
  if (n >= 16 && span > 1.0 && var > 0) {
    const double s = (sdh_ - sd_ * sh_ / n) / var;
    // Crystals disagree by parts per million; anything far off is a broken clock, not drift.
    if (std::abs(s - 1.0) < 0.01) slope_ = s;
  }
  double off = 1e300;
  for (const Obs& o : obs_) off = std::min(off, (o.h - h0_) - slope_ * (o.d - d0_));
  offset_ = off;
  since_refit_ = 0;
}

double ClockFilter::update(double device, double host) {
  if (obs_.empty()) {
    d0_ = device;
    h0_ = host;
  }
  const Obs o{device, host};
  obs_.push_back(o);
  const double dd = device - d0_, dh = host - h0_;
  sd_ += dd;
  sh_ += dh;
  sdd_ += dd * dd;
  sdh_ += dd * dh;
  if (obs_.size() > window_) {
    const Obs& f = obs_.front();
    const double fd = f.d - d0_, fh = f.h - h0_;
    sd_ -= fd;
    sh_ -= fh;
    sdd_ -= fd * fd;
    sdh_ -= fd * fh;
    obs_.pop_front();
  }
  if (obs_.size() < 64 || ++since_refit_ >= 32) {
    refit();
  } else {
    offset_ = std::min(offset_, dh - slope_ * dd);
  }
  const double t = map(device);
  last_ = std::max(last_, t);
  return last_;
}

double ClockFilter::map(double device) const {
  if (obs_.empty()) return device;
  return h0_ + offset_ + slope_ * (device - d0_);
}

}  // namespace bisector::drivers
