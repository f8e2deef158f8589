// Key-framed channels of the procedural motion model: values at key times, interpolated by
// monotone cubic Hermite splines (Fritsch-Carlson tangents, so a channel never overshoots its
// keys: feet stay above the floor, hands do not swing through objects) and quaternions by
// slerp with smoothstep timing.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

namespace bisector::synth {

namespace track_detail {
template <typename V>
double comp(const V& v, int i) {
  if constexpr (std::is_same_v<V, double>)
    return v;
  else
    return v[i];
}
template <typename V>
double& comp_ref(V& v, int i) {
  if constexpr (std::is_same_v<V, double>)
    return v;
  else
    return v[i];
}
template <typename T>
constexpr int dims() {
  if constexpr (std::is_same_v<T, double>)
    return 1;
  else
    return T::RowsAtCompileTime;
}
}  // namespace track_detail

template <typename T>
class Track {
 public:
  /// Adds a key; keys must come in non-decreasing time (a key at the time of the last one
  /// replaces it).
  void key(double t, const T& v) {
    if (!t_.empty() && t <= t_.back() + 1e-9) {
      if (t < t_.back() - 1e-9) {
        // Out of order: insert in place (rare; keeps the builder forgiving).
        auto it = std::upper_bound(t_.begin(), t_.end(), t);
        const auto i = it - t_.begin();
        t_.insert(it, t);
        v_.insert(v_.begin() + i, v);
        return;
      }
      v_.back() = v;
      return;
    }
    t_.push_back(t);
    v_.push_back(v);
  }
  bool empty() const { return t_.empty(); }
  double last_time() const { return t_.empty() ? 0.0 : t_.back(); }
  const T& last() const { return v_.back(); }
  const std::vector<double>& times() const { return t_; }
  std::vector<T>& values() { return v_; }

  T at(double t) const {
    if (t_.size() == 1 || t <= t_.front()) return v_.front();
    if (t >= t_.back()) return v_.back();
    const size_t i = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin() - 1;
    const double h = t_[i + 1] - t_[i];
    const double u = (t - t_[i]) / h;
    T out = v_[i];
    constexpr int n = track_detail::dims<T>();
    for (int c = 0; c < n; ++c) {
      const double p0 = track_detail::comp(v_[i], c), p1 = track_detail::comp(v_[i + 1], c);
      const double m0 = tangent(i, c), m1 = tangent(i + 1, c);
      const double u2 = u * u, u3 = u2 * u;
      track_detail::comp_ref(out, c) = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * h * m0 +
                                   (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * h * m1;
    }
    return out;
  }

 private:
  double slope(size_t k, int c) const {
    return (track_detail::comp(v_[k + 1], c) - track_detail::comp(v_[k], c)) / (t_[k + 1] - t_[k]);
  }
  // Fritsch-Butland tangent: zero at the ends and at local extrema, a weighted harmonic
  // mean of the neighbouring slopes elsewhere (monotone between keys).
  double tangent(size_t k, int c) const {
    if (k == 0 || k + 1 >= t_.size()) return 0.0;
    const double d0 = slope(k - 1, c), d1 = slope(k, c);
    if (d0 * d1 <= 0) return 0.0;
    const double h0 = t_[k] - t_[k - 1], h1 = t_[k + 1] - t_[k];
    return 3 * (h0 + h1) / ((2 * h1 + h0) / d0 + (h1 + 2 * h0) / d1);
  }

  std::vector<double> t_;
  std::vector<T> v_;
};

/// Orientation channel: slerp between neighbouring keys with smoothstep timing (C1, no
/// overshoot).
class QuatTrack {
 public:
  void key(double t, const Eigen::Quaterniond& q) {
    Eigen::Quaterniond k = q.normalized();
    if (!q_.empty() && q_.back().dot(k) < 0) k.coeffs() = -k.coeffs();  // shortest arc
    if (!t_.empty() && std::abs(t - t_.back()) < 1e-9) {
      q_.back() = k;
      return;
    }
    t_.push_back(t);
    q_.push_back(k);
  }
  bool empty() const { return t_.empty(); }
  Eigen::Quaterniond at(double t) const {
    if (t_.size() == 1 || t <= t_.front()) return q_.front();
    if (t >= t_.back()) return q_.back();
    const size_t i = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin() - 1;
    double u = (t - t_[i]) / (t_[i + 1] - t_[i]);
    u = u * u * (3 - 2 * u);
    return q_[i].slerp(u, q_[i + 1]).normalized();
  }

 private:
  std::vector<double> t_;
  std::vector<Eigen::Quaterniond> q_;
};

}  // namespace bisector::synth
