// Numbers written for people and for JSON readers: to a fixed number of decimals.
#pragma once

#include <cmath>

namespace bisector {

/// `x` to `decimals` places (times to 0.1 ms, scores to 1e-4, ...): what a reader needs, without
/// float noise. Divided by a power of ten, the double printed is the short decimal. Non-finite
/// values are returned as they are (a JSON writer turns them into null).
inline double rounded(double x, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::isfinite(x) ? std::round(x * scale) / scale : x;
}

}  // namespace bisector
