// The shell of sites that bounds the IBS: a Fibonacci sphere, made mirror-symmetric.
#include <bisector/pipeline/ibs.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace bisector::pipeline {

std::vector<Eigen::Vector3d> fibonacci_shell(const Eigen::Vector3d& centre, double radius,
                                             int count) {
  std::vector<Eigen::Vector3d> out;
  if (count <= 0) return out;
  out.reserve(count);
  // Polar axis along x. Mirroring a spiral that covers the hemisphere x > 0 would put the
  // spiral's last points (x = 1/count) 2/count from their own mirror images: near-coincident
  // pairs qhull has to merge. Instead `ring` sites, spaced by the mean spacing
  // s = sqrt(4 pi / count), lie on the great circle x = 0 (each its own mirror image), and a
  // Fibonacci spiral covers x in (0.8 s, 1], mirrored to x < 0: every site is then at least
  // about 0.8 s from any other (a plain Fibonacci sphere: 0.87 s), mirror images included.
  const double s = std::sqrt(4.0 * M_PI / count);
  int ring = static_cast<int>(std::lround(2.0 * M_PI / s));
  if ((ring - count) % 2 != 0) ring += ring < count ? 1 : -1;  // the rest pairs up
  ring = std::clamp(ring, count % 2, count);
  const int half = (count - ring) / 2;
  const double band = std::min(0.8 * s, 0.5);
  // Each site (and its mirror image alike) is moved off the sphere by a deterministic amount
  // of at most 1e-9 of the radius: exactly cospherical sites make qhull merge facets all over
  // the shell's part of the hull, which costs a third of a frame's triangulation time, while
  // no ridge we keep depends on where on the sphere (to a nanometre) a shell site is.
  auto radius_of = [radius](uint64_t k) {
    const uint64_t h = (k + 1) * 0x9E3779B97F4A7C15ull;
    const double u = static_cast<double>((h ^ (h >> 29)) >> 11) * 0x1.0p-53;  // [0, 1)
    return radius * (1.0 + 1e-9 * (2.0 * u - 1.0));
  };
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < half; ++i) {
    const double t = 1.0 - (1.0 - band) * (2.0 * i + 1.0) / (2.0 * half);
    const double rho = std::sqrt(std::max(0.0, 1.0 - t * t));
    const double phi = golden * i;
    const Eigen::Vector3d u(t, rho * std::cos(phi), rho * std::sin(phi));
    const double r = radius_of(static_cast<uint64_t>(i));
    out.push_back(centre + r * u);
    out.push_back(centre + r * Eigen::Vector3d(-u.x(), u.y(), u.z()));
  }
  for (int j = 0; j < ring; ++j) {
    const double phi = 2.0 * M_PI * (j + 0.5) / ring;
    out.push_back(centre + radius_of(static_cast<uint64_t>(half + j)) *
                               Eigen::Vector3d(0.0, std::cos(phi), std::sin(phi)));
  }
  return out;
}

}  // namespace bisector::pipeline
