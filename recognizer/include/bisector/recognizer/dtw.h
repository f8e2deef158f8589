// Dynamic time warping over key-frame sequences (paper §4.2) with a cost callback, an
// optional Sakoe-Chiba band and early abandoning, plus the lower bounds the k-NN search
// prunes with. Header-only templates so the cost call inlines in the hot loop.
//
// Distance convention (all of recognizer/): the cumulative cost of the cheapest warping path
// with steps (1,0), (0,1), (1,1), all of weight 1, divided by n + m. The divisor depends only
// on the two lengths, so a bound on the normalised distance is a bound on the sum, and clips
// with few key-frames are not favoured merely for being short.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace bisector::recognizer {

inline constexpr double kDtwInfinity = std::numeric_limits<double>::infinity();

/// The band radius (in key-frames) for a window fraction of the longer side; -1 = no band.
inline int sakoe_chiba_radius(int n, int m, double fraction) {
  if (!(fraction > 0.0)) return -1;
  return std::max(1, static_cast<int>(std::ceil(fraction * std::max(n, m))));
}

/// Column range [lo, hi] of row i allowed by a band of `radius` around the diagonal scaled to
/// an n x m grid (radius < 0: the whole row). Consecutive rows always connect, so a path exists.
inline void dtw_band_row(int i, int n, int m, int radius, int prev_hi, int& lo, int& hi) {
  if (radius < 0) {
    lo = 0, hi = m - 1;
    return;
  }
  const double centre = n > 1 ? static_cast<double>(i) * (m - 1) / (n - 1) : 0.0;
  lo = std::max(0, static_cast<int>(std::floor(centre - radius)));
  hi = std::min(m - 1, static_cast<int>(std::ceil(centre + radius)));
  if (i == n - 1) hi = m - 1;
  if (i == 0) lo = 0;
  if (prev_hi >= 0) lo = std::min(lo, prev_hi + 1);  // keep row i reachable from row i-1
  hi = std::max(hi, lo);
}

/// DTW distance of sequences of lengths n and m; cost(i, j) >= 0 is the frame distance of
/// element i of the first and j of the second. `radius` < 0: no band. Returns kDtwInfinity if
/// n or m is 0, or as soon as every partial path costs more than `abandon_above` (normalised,
/// as the result): the caller only needs to know that the pair is not within its bound.
/// O(n m) cost calls at most, two rows of memory.
template <typename Cost>
double dtw(int n, int m, Cost&& cost, int radius = -1, double abandon_above = kDtwInfinity) {
  if (n <= 0 || m <= 0) return kDtwInfinity;
  const double bound = abandon_above * (n + m);
  std::vector<double> prev(m, kDtwInfinity), cur(m, kDtwInfinity);
  int prev_hi = -1;
  for (int i = 0; i < n; ++i) {
    int lo, hi;
    dtw_band_row(i, n, m, radius, prev_hi, lo, hi);
    std::fill(cur.begin(), cur.end(), kDtwInfinity);
    double row_min = kDtwInfinity;
    for (int j = lo; j <= hi; ++j) {
      double best;
      if (i == 0 && j == 0) {
        best = 0.0;
      } else {
        best = prev[j];
        if (j > 0) best = std::min(best, std::min(cur[j - 1], prev[j - 1]));
      }
      if (best == kDtwInfinity) continue;  // unreachable cell: outside the band of row i-1
      cur[j] = best + cost(i, j);
      row_min = std::min(row_min, cur[j]);
    }
    if (row_min > bound) return kDtwInfinity;
    std::swap(prev, cur);
    prev_hi = hi;
  }
  return prev[m - 1] / (n + m);
}

/// Reference DTW: plain full-matrix dynamic programme (no band, no abandoning), for tests
/// and for the brute-force baseline of the benchmark.
template <typename Cost>
double dtw_reference(int n, int m, Cost&& cost) {
  if (n <= 0 || m <= 0) return kDtwInfinity;
  std::vector<double> acc(static_cast<size_t>(n) * m, kDtwInfinity);
  auto at = [&](int i, int j) -> double& { return acc[static_cast<size_t>(i) * m + j]; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      double best = 0.0;
      if (i > 0 || j > 0) {
        best = kDtwInfinity;
        if (i > 0) best = std::min(best, at(i - 1, j));
        if (j > 0) best = std::min(best, at(i, j - 1));
        if (i > 0 && j > 0) best = std::min(best, at(i - 1, j - 1));
      }
      at(i, j) = best + cost(i, j);
    }
  return at(n - 1, m - 1) / (n + m);
}

/// Lower bound of dtw(n, m, cost) (same normalisation, any band): a warping path visits (0,0)
/// and (n-1, m-1) and at least one cell of every row between, so
///   LB = cost(0,0) + cost(n-1,m-1) + sum_{0<i<n-1} row_lb(i)
/// where row_lb(i) <= min_j cost(i, j) (e.g. the distance from query element i to the
/// bounding box of the other sequence). With row_lb = 0 this is LB_Kim's first/last bound.
template <typename Cost, typename RowLb>
double dtw_lower_bound(int n, int m, Cost&& cost, RowLb&& row_lb) {
  if (n <= 0 || m <= 0) return kDtwInfinity;
  if (n == 1 && m == 1) return cost(0, 0) / 2.0;
  double s = cost(0, 0) + cost(n - 1, m - 1);
  for (int i = 1; i + 1 < n; ++i) s += row_lb(i);
  return s / (n + m);
}

}  // namespace bisector::recognizer
