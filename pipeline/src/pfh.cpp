// PFH pair features (as PCL), IBS point sampling, and the all-pairs histogram.
#include <bisector/pipeline/pfh.h>

#include <bisector/pipeline/ibs.h>

#include "random.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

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

OrientedPoints sample_ibs(const Ibs& ibs, const std::vector<double>& weights, int count,
                          uint64_t seed) {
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
    while (next < before + w && static_cast<int>(out.points.size()) < count) {
      // Where in the ridge's weight the sample falls picks the fan triangle; the point in
      // the triangle is uniform.
      const double frac = (next - before) / w * acc;
      const size_t t = std::min<size_t>(std::upper_bound(tri.begin(), tri.end(), frac) - tri.begin(),
                                        tri.size() - 1);
      const Eigen::Vector3d& p1 = ibs.vertices[ibs.polygon[r.first + t + 1]];
      const Eigen::Vector3d& p2 = ibs.vertices[ibs.polygon[r.first + t + 2]];
      double a = rng.uniform(), b = rng.uniform();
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

std::array<float, 125> pfh_histogram(const OrientedPoints& pts) {
  std::array<float, 125> hist{};
  const int n = static_cast<int>(pts.points.size());
  if (n < 2) return hist;
  // Structure of arrays, so Eigen's packet math runs the pair loop 4 (SSE) or 8 (AVX) wide.
  std::vector<float> px(n), py(n), pz(n), nx(n), ny(n), nz(n);
  for (int i = 0; i < n; ++i) {
    px[i] = pts.points[i].x();
    py[i] = pts.points[i].y();
    pz[i] = pts.points[i].z();
    nx[i] = pts.normals[i].x();
    ny[i] = pts.normals[i].y();
    nz[i] = pts.normals[i].z();
  }
  constexpr int kBlock = 128;
  using Blk = Eigen::Array<float, Eigen::Dynamic, 1, Eigen::ColMajor, kBlock, 1>;
  using BlkI = Eigen::Array<int, Eigen::Dynamic, 1, Eigen::ColMajor, kBlock, 1>;
  using Map = Eigen::Map<const Eigen::ArrayXf>;
  // Bin edges of f1 = atan2(Y, X) at +-36 and +-108 degrees, tested with cross products.
  const float c36 = static_cast<float>(std::cos(M_PI / 5)), s36 = static_cast<float>(std::sin(M_PI / 5));
  const float c108 = static_cast<float>(std::cos(3 * M_PI / 5)),
              s108 = static_cast<float>(std::sin(3 * M_PI / 5));
  std::array<uint64_t, 125> counts{};
  uint64_t pairs = 0;
  Blk dx, dy, dz, inv, a1, a2, ux, uy, uz, mx, my, mz, f3, vx, vy, vz, vn2, wx, wy, wz, f2, yy, xx;
  BlkI bin;
  Eigen::Array<bool, Eigen::Dynamic, 1, Eigen::ColMajor, kBlock, 1> swap, valid;
  for (int i = 0; i + 1 < n; ++i) {
    const float pix = px[i], piy = py[i], piz = pz[i], nix = nx[i], niy = ny[i], niz = nz[i];
    for (int j0 = i + 1; j0 < n; j0 += kBlock) {
      const int m = std::min(kBlock, n - j0);
      const Map PX(px.data() + j0, m), PY(py.data() + j0, m), PZ(pz.data() + j0, m);
      const Map NX(nx.data() + j0, m), NY(ny.data() + j0, m), NZ(nz.data() + j0, m);
      dx = PX - pix;
      dy = PY - piy;
      dz = PZ - piz;
      const Blk f4sq = dx * dx + dy * dy + dz * dz;
      inv = (f4sq > 0.0f).select(f4sq.rsqrt(), 0.0f);
      a1 = (nix * dx + niy * dy + niz * dz) * inv;
      a2 = (NX * dx + NY * dy + NZ * dz) * inv;
      // acos|a1| > acos|a2|  <=>  |a1| < |a2|: swap source and target.
      swap = a1.abs() < a2.abs();
      ux = swap.select(NX, nix);
      uy = swap.select(NY, niy);
      uz = swap.select(NZ, niz);
      mx = swap.select(nix, NX);
      my = swap.select(niy, NY);
      mz = swap.select(niz, NZ);
      f3 = swap.select(-a2, a1);
      const Blk sgn = swap.select(Blk::Constant(m, -1.0f), 1.0f);
      vx = sgn * (dy * uz - dz * uy);
      vy = sgn * (dz * ux - dx * uz);
      vz = sgn * (dx * uy - dy * ux);
      vn2 = vx * vx + vy * vy + vz * vz;
      valid = (f4sq > 0.0f) && (vn2 > 0.0f);
      const Blk ivn = valid.select(vn2.rsqrt(), 0.0f);
      vx *= ivn;
      vy *= ivn;
      vz *= ivn;
      wx = uy * vz - uz * vy;
      wy = uz * vx - ux * vz;
      wz = ux * vy - uy * vx;
      f2 = vx * mx + vy * my + vz * mz;
      yy = wx * mx + wy * my + wz * mz;
      xx = ux * mx + uy * my + uz * mz;
      const BlkI i2 = ((f2 + 1.0f) * 2.5f).cast<int>().max(0).min(4);
      const BlkI i3 = ((f3 + 1.0f) * 2.5f).cast<int>().max(0).min(4);
      const BlkI pos = (yy >= 0.0f).cast<int>();
      const BlkI i1 =
          pos * (2 + (yy * c36 - xx * s36 >= 0.0f).cast<int>() +
                 (yy * c108 - xx * s108 >= 0.0f).cast<int>()) +
          (1 - pos) * ((yy * c36 + xx * s36 >= 0.0f).cast<int>() +
                       (yy * c108 + xx * s108 >= 0.0f).cast<int>());
      bin = i1 + 5 * i2 + 25 * i3;
      for (int k = 0; k < m; ++k)
        if (valid[k]) {
          ++counts[bin[k]];
          ++pairs;
        }
    }
  }
  if (pairs == 0) return hist;
  for (int b = 0; b < 125; ++b) hist[b] = static_cast<float>(static_cast<double>(counts[b]) / pairs);
  return hist;
}

}  // namespace bisector::pipeline
