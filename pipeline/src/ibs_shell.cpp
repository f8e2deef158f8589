// The shell of sites that bounds the IBS: a Fibonacci sphere, made mirror-symmetric.
#include <bisector/pipeline/ibs.h>

#include <cmath>

namespace bisector::pipeline {

std::vector<Eigen::Vector3d> fibonacci_shell(const Eigen::Vector3d& centre, double radius,
                                             int count) {
  std::vector<Eigen::Vector3d> out;
  if (count <= 0) return out;
  out.reserve(count);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  // Polar axis along x; the points with x < 0 are the mirror images of those with x > 0,
  // which keeps the spiral's even spacing and makes the set symmetric under x -> -x.
  for (int i = 0; i < count / 2; ++i) {
    const double t = 1.0 - (2.0 * i + 1.0) / count;
    const double rho = std::sqrt(std::max(0.0, 1.0 - t * t));
    const double phi = golden * i;
    const Eigen::Vector3d u(t, rho * std::cos(phi), rho * std::sin(phi));
    out.push_back(centre + radius * u);
    out.push_back(centre + radius * Eigen::Vector3d(-u.x(), u.y(), u.z()));
  }
  if (count % 2 == 1) {
    const double phi = golden * (count / 2);
    out.push_back(centre + radius * Eigen::Vector3d(0.0, std::cos(phi), std::sin(phi)));
  }
  return out;
}

}  // namespace bisector::pipeline
