// PFH pair features (as PCL), IBS point sampling, and the all-pairs histogram.
#include <bisector/pipeline/pfh.h>

#include <bisector/pipeline/ibs.h>

#include "random.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <immintrin.h>

// 64-byte vectors are only passed between functions inlined into one another.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace bisector::pipeline {

bool pair_features(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                   const Eigen::Vector3f& n2, float& f1, float& f2, float& f3, float& f4) {
  // Transcribed from pcl/features/src/pfh.cpp (computePairFeatures), float throughout.
  Eigen::Vector3f dp = p2 - p1;
  f4 = dp.norm();
  if (f4 == 0.0f) {
    f1 = f2 = f3 = f4 = 0.0f;
    return false;
  }
  Eigen::Vector3f u = n1, t = n2;
  const float angle1 = u.dot(dp) / f4;
  const float angle2 = t.dot(dp) / f4;
  if (std::acos(std::fabs(angle1)) > std::acos(std::fabs(angle2))) {
    u = n2;  // make the same point the source whichever order the pair comes in
    t = n1;
    dp *= -1.0f;
    f3 = -angle2;
  } else {
    f3 = angle1;
  }
  Eigen::Vector3f v = dp.cross(u);
  const float v_norm = v.norm();
  if (v_norm == 0.0f) {
    f1 = f2 = f3 = f4 = 0.0f;
    return false;
  }
  v /= v_norm;
  const Eigen::Vector3f w = u.cross(v);
  f2 = v.dot(t);
  f1 = std::atan2(w.dot(t), u.dot(t));
  return true;
}

int pfh_bin(float f1, float f2, float f3) {
  auto clamp = [](int i) { return std::clamp(i, 0, 4); };
  const int i1 = clamp(static_cast<int>(std::floor(5 * ((f1 + M_PI) * (1.0 / (2.0 * M_PI))))));
  const int i2 = clamp(static_cast<int>(std::floor(5 * ((f2 + 1.0) * 0.5))));
  const int i3 = clamp(static_cast<int>(std::floor(5 * ((f3 + 1.0) * 0.5))));
  return i1 + 5 * i2 + 25 * i3;
}

namespace {

// The stream for the j-th point of the ridge named `key`.
SplitMix64 point_stream(uint64_t seed, uint64_t key, uint64_t j) {
  SplitMix64 mix(seed * 0x94D049BB133111EBull + 7);
  SplitMix64 r(mix.next() ^ (key * 0x9E3779B97F4A7C15ull) ^ ((j + 1) * 0xD6E8FEB86659FD93ull));
  r.next();
  return r;
}

}  // namespace

OrientedPoints sample_ibs(const Ibs& ibs, const std::vector<double>& weights, int count,
                          uint64_t seed, const std::vector<uint64_t>* keys) {
  OrientedPoints out;
  double total = 0.0;
  for (double w : weights) total += w;
  if (!(total > 0.0) || count <= 0) return out;
  out.points.reserve(count);
  out.normals.reserve(count);
  SplitMix64 rng(seed * 0x94D049BB133111EBull + 7);
  const double step = total / count;
  double next = step * rng.uniform();  // systematic: one random offset, then even steps
  double before = 0.0;                 // weight of the ridges before ridge k
  std::vector<double> tri;
  for (size_t k = 0; k < ibs.ridges.size() && static_cast<int>(out.points.size()) < count; ++k) {
    const double w = weights[k];
    if (!(w > 0.0)) continue;
    const IbsRidge& r = ibs.ridges[k];
    if (next >= before + w) {
      before += w;
      continue;
    }
    const Eigen::Vector3d& p0 = ibs.vertices[ibs.polygon[r.first]];
    tri.assign(r.count - 2, 0.0);
    double acc = 0.0;
    for (int t = 0; t + 2 < r.count; ++t) {
      const Eigen::Vector3d& p1 = ibs.vertices[ibs.polygon[r.first + t + 1]];
      const Eigen::Vector3d& p2 = ibs.vertices[ibs.polygon[r.first + t + 2]];
      acc += (p1 - p0).cross(p2 - p0).norm();
      tri[t] = acc;
    }
    const uint64_t key = keys ? (*keys)[k] : static_cast<uint64_t>(k);
    for (uint64_t j = 0; next < before + w && static_cast<int>(out.points.size()) < count; ++j) {
      // The fan triangle by area, then a uniform point in it, from the point's own stream.
      SplitMix64 pr = point_stream(seed, key, j);
      const double u = pr.uniform() * acc;
      const size_t t = std::min<size_t>(std::upper_bound(tri.begin(), tri.end(), u) - tri.begin(),
                                        tri.size() - 1);
      const Eigen::Vector3d& p1 = ibs.vertices[ibs.polygon[r.first + t + 1]];
      const Eigen::Vector3d& p2 = ibs.vertices[ibs.polygon[r.first + t + 2]];
      double a = pr.uniform(), b = pr.uniform();
      if (a + b > 1.0) {
        a = 1.0 - a;
        b = 1.0 - b;
      }
      out.points.push_back((p0 + a * (p1 - p0) + b * (p2 - p0)).cast<float>());
      out.normals.push_back(r.normal.cast<float>());
      next += step;
    }
    before += w;
  }
  return out;
}

// The all-pairs histogram. PCL's features, for the pair (p1, n1), (p2, n2), dp = p2 - p1
// (pair_features above), rewritten with c1 = n1.dp, c2 = n2.dp and u the source normal:
//   f3 = s3 / |dp|                  s3 = swap ? -c2 : c1
//   f2 = (dp x u).t / |dp x u|      (dp x u).t = dp.(n1 x n2) either way, |dp x u|^2 = |dp|^2 |u|^2 - s3^2
//   f1 = atan2(w.t, u.t)            w.t = (u x v).t / |v| = (g |u|^2 - s3 (n1.n2)) / |v|, g = swap ? -c1 : c2
// A bin edge k of f = s / r (r > 0) is crossed where s = k r: with s^2 and r^2 that is decided
// without square roots or divisions; f1's edges take one square root, |v|.
// Compiled for AVX-512, AVX2 and SSE2 (chosen at run time) from one source with GCC vector
// extensions, FMA contraction off so every variant rounds alike.
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
namespace {

constexpr int kMaxLanes = 16;  // the arrays are padded by this many
constexpr int kTrash = 125;    // the bin of pairs that are not counted

struct Soa {
  int n = 0;
  const float *px, *py, *pz, *nx, *ny, *nz, *nn;
};
using Counts = uint64_t[4][128];

// Vectors of N lanes: one register of the instruction set (16 AVX-512, 8 AVX2, 4 SSE2), so
// that the kernel's two dozen live vectors fit the register file.
template <int N>
struct Lanes {
  static constexpr int n = N;
  typedef float VF __attribute__((vector_size(N * sizeof(float))));
  typedef int VI __attribute__((vector_size(N * sizeof(int))));
  static inline __attribute__((always_inline)) VF load(const float* p) {
    VF v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  // The bin of a ratio s / r (r > 0) against the edges -0.6, -0.2, 0.2, 0.6, from s and r^2.
  static inline __attribute__((always_inline)) VI edge_bin(VF s, VF r2) {
    const VF q = s * s, a = 0.04f * r2, b = 0.36f * r2;
    return s >= 0.0f ? 2 - (q >= a) - (q >= b) : -(q <= b) - (q <= a);
  }
};

template <class Isa>
inline __attribute__((always_inline)) void count_rows(const Soa& s, Counts& counts) {
  using L = Lanes<Isa::lanes>;
  using VF = typename L::VF;
  using VI = typename L::VI;
  constexpr int N = L::n;
  const float c36 = static_cast<float>(std::cos(M_PI / 5)), s36 = static_cast<float>(std::sin(M_PI / 5));
  const float c108 = static_cast<float>(std::cos(3 * M_PI / 5)),
              s108 = static_cast<float>(std::sin(3 * M_PI / 5));
  alignas(64) int bins[N];
  for (int i = 0; i + 1 < s.n; ++i) {
    const float pix = s.px[i], piy = s.py[i], piz = s.pz[i];
    const float nix = s.nx[i], niy = s.ny[i], niz = s.nz[i], nni = s.nn[i];
    for (int j0 = i + 1; j0 < s.n; j0 += N) {
      const VF dx = L::load(s.px + j0) - pix, dy = L::load(s.py + j0) - piy,
               dz = L::load(s.pz + j0) - piz;
      const VF mx = L::load(s.nx + j0), my = L::load(s.ny + j0), mz = L::load(s.nz + j0);
      const VF nnj = L::load(s.nn + j0);
      const VF d2 = dx * dx + dy * dy + dz * dz;
      const VF c1 = nix * dx + niy * dy + niz * dz;
      const VF c2 = mx * dx + my * dy + mz * dz;
      const VF xx = nix * mx + niy * my + niz * mz;
      const VF f2s = dx * (niy * mz - niz * my) + dy * (niz * mx - nix * mz) + dz * (nix * my - niy * mx);
      const VI abs_mask = VI{} + 0x7fffffff;
      const VI swap = (VF)((VI)c1 & abs_mask) < (VF)((VI)c2 & abs_mask);  // |c1| < |c2|
      const VF s3 = swap ? -c2 : c1;
      const VF g = swap ? -c1 : c2;
      const VF uu = swap ? nnj : VF{} + nni;
      const VF v2 = d2 * uu - s3 * s3;
      const VF yy = g * uu - s3 * xx;
      const VI valid = (d2 > 0.0f) & (v2 > 0.0f);
      const VI i3 = L::edge_bin(s3, d2);
      const VI i2 = L::edge_bin(f2s, v2);
      // f1 = atan2(yy / |v|, xx): its bin edges (+-36, +-108 degrees) tested with cross
      // products against (yy, xx |v|).
      const VF xv = xx * Isa::sqrt(v2 > 0.0f ? v2 : 0.0f);
      const VI i1 = yy >= 0.0f ? 2 - (yy * c36 - xv * s36 >= 0.0f) - (yy * c108 - xv * s108 >= 0.0f)
                               : -(yy * c36 + xv * s36 >= 0.0f) - (yy * c108 + xv * s108 >= 0.0f);
      const VI bin = valid ? i1 + 5 * i2 + 25 * i3 : VI{} + kTrash;
      std::memcpy(bins, &bin, sizeof bins);
      for (int k = 0; k < N; k += 4) {
        ++counts[0][bins[k]];
        ++counts[1][bins[k + 1]];
        ++counts[2][bins[k + 2]];
        ++counts[3][bins[k + 3]];
      }
    }
  }
}

// Lane-wise square roots (correctly rounded, so every variant agrees), per instruction set.
struct Sse2 {
  static constexpr int lanes = 4;
  using VF = Lanes<4>::VF;
  static inline __attribute__((always_inline)) VF sqrt(VF x) {
    alignas(16) float f[4];
    std::memcpy(f, &x, sizeof f);
    _mm_store_ps(f, _mm_sqrt_ps(_mm_load_ps(f)));
    std::memcpy(&x, f, sizeof f);
    return x;
  }
};
struct Avx2 {
  static constexpr int lanes = 8;
  using VF = Lanes<8>::VF;
  static inline __attribute__((target("avx2"))) VF sqrt(VF x) {
    alignas(32) float f[8];
    std::memcpy(f, &x, sizeof f);
    _mm256_store_ps(f, _mm256_sqrt_ps(_mm256_load_ps(f)));
    std::memcpy(&x, f, sizeof f);
    return x;
  }
};
struct Avx512 {
  static constexpr int lanes = 16;
  using VF = Lanes<16>::VF;
  static inline __attribute__((target("avx512f,avx512dq"))) VF sqrt(VF x) {
    alignas(64) float f[16];
    std::memcpy(f, &x, sizeof f);
    _mm512_store_ps(f, _mm512_maskz_sqrt_ps(0xffff, _mm512_load_ps(f)));
    std::memcpy(&x, f, sizeof f);
    return x;
  }
};

void count_generic(const Soa& s, Counts& c) { count_rows<Sse2>(s, c); }
__attribute__((target("avx2"), flatten)) void count_avx2(const Soa& s, Counts& c) { count_rows<Avx2>(s, c); }
__attribute__((target("avx512f,avx512dq"), flatten)) void count_avx512(const Soa& s, Counts& c) {
  count_rows<Avx512>(s, c);
}

using CountFn = void (*)(const Soa&, Counts&);
CountFn count_for(PfhIsa isa) {
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  const bool avx2 = __builtin_cpu_supports("avx2");
  switch (isa) {
    case PfhIsa::sse2:
      return count_generic;
    case PfhIsa::avx2:
      return avx2 ? count_avx2 : nullptr;
    case PfhIsa::avx512:
      return avx512 ? count_avx512 : nullptr;
    default:
      // AVX2 first: as fast as AVX-512 here (an AMD EPYC runs 512-bit vectors as two halves)
      // and never slowed by the clock drop some Intel parts take on 512-bit code.
      return avx2 ? count_avx2 : avx512 ? count_avx512 : count_generic;
  }
}

}  // namespace
#pragma GCC pop_options

bool pfh_histogram_with(const OrientedPoints& pts, PfhIsa isa, std::array<float, 125>& hist) {
  static const CountFn best = count_for(PfhIsa::best);
  const CountFn count = isa == PfhIsa::best ? best : count_for(isa);
  if (!count) return false;
  hist.fill(0.0f);
  const int n = static_cast<int>(pts.points.size());
  if (n < 2) return true;
  // Structure of arrays, padded by one vector of NaN positions (their pairs are not counted).
  const size_t padded = static_cast<size_t>(n) + kMaxLanes;
  std::vector<float> buf(7 * padded, 0.0f);
  float* px = buf.data();
  float *py = px + padded, *pz = py + padded, *nx = pz + padded, *ny = nx + padded,
        *nz = ny + padded, *nn = nz + padded;
  for (int i = 0; i < n; ++i) {
    px[i] = pts.points[i].x();
    py[i] = pts.points[i].y();
    pz[i] = pts.points[i].z();
    nx[i] = pts.normals[i].x();
    ny[i] = pts.normals[i].y();
    nz[i] = pts.normals[i].z();
    nn[i] = nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i];
  }
  for (size_t i = n; i < padded; ++i) px[i] = py[i] = pz[i] = std::numeric_limits<float>::quiet_NaN();
  Soa s{n, px, py, pz, nx, ny, nz, nn};
  Counts counts{};
  count(s, counts);
  uint64_t pairs = 0;
  std::array<uint64_t, 125> total{};
  for (int b = 0; b < 125; ++b) {
    total[b] = counts[0][b] + counts[1][b] + counts[2][b] + counts[3][b];
    pairs += total[b];
  }
  if (pairs == 0) return true;
  for (int b = 0; b < 125; ++b) hist[b] = static_cast<float>(static_cast<double>(total[b]) / pairs);
  return true;
}

std::array<float, 125> pfh_histogram(const OrientedPoints& pts) {
  std::array<float, 125> hist{};
  pfh_histogram_with(pts, PfhIsa::best, hist);
  return hist;
}

}  // namespace bisector::pipeline
