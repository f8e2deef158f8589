// Object sampling and nearest-sample queries (nanoflann k-d tree over the object samples,
// built once in object coordinates).
#include <bisector/pipeline/object_model.h>

#include <bisector/pipeline/ibs.h>

#include "random.h"

#include "point_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace bisector::pipeline {

double TriangleMesh::area() const {
  double a = 0.0;
  for (const auto& t : triangles)
    a += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return a;
}

std::vector<Eigen::Vector3d> sample_mesh(const TriangleMesh& mesh, int count, uint64_t seed) {
  std::vector<Eigen::Vector3d> out;
  if (mesh.triangles.empty() || count <= 0) return out;
  std::vector<double> cum(mesh.triangles.size());
  double total = 0.0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    total += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                       .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]])
                       .norm();
    cum[i] = total;
  }
  if (!(total > 0.0)) return out;
  SplitMix64 rng(seed * 0xD1B54A32D192ED03ull + 0x5DEECE66Dull);
  out.reserve(count);
  for (int k = 0; k < count; ++k) {
    const double u = rng.uniform() * total;
    const size_t i =
        std::min(static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), u) - cum.begin()),
                 cum.size() - 1);
    const auto& t = mesh.triangles[i];
    // Uniform on the triangle: fold the unit square onto it.
    double a = rng.uniform(), b = rng.uniform();
    if (a + b > 1.0) {
      a = 1.0 - a;
      b = 1.0 - b;
    }
    out.push_back(mesh.vertices[t[0]] + a * (mesh.vertices[t[1]] - mesh.vertices[t[0]]) +
                  b * (mesh.vertices[t[2]] - mesh.vertices[t[0]]));
  }
  return out;
}

namespace {

// Free-cone directions: a mirror-symmetric Fibonacci set. Its covering radius (the largest
// angle from any direction to the nearest of the set) is 0.10894 rad, measured exactly as the
// largest circumradius of its convex hull's facets; kCap rounds it up.
constexpr int kDirections = 1000;
constexpr double kCap = 0.1095;

const std::vector<Eigen::Vector3d>& cone_directions() {
  static const std::vector<Eigen::Vector3d> d = fibonacci_shell(Eigen::Vector3d::Zero(), 1.0, kDirections);
  return d;
}

// The least t(g, q) over kChunk blockers in float (free_cones), and which blocker gives it;
// +inf if none blocks g. Four lanes at a time (SSE2, every x86-64 has it).
constexpr size_t kChunk = 16;
float least_reach(float gx, float gy, float gz, float cos_cap, float sin_cap, float slack,
                  const float* ux, const float* uy, const float* uz, const float* n, int& which) {
  alignas(16) float t[kChunk];
#if defined(__SSE2__)
  const __m128 vgx = _mm_set1_ps(gx), vgy = _mm_set1_ps(gy), vgz = _mm_set1_ps(gz);
  const __m128 vc = _mm_set1_ps(cos_cap), vs = _mm_set1_ps(sin_cap), vsl = _mm_set1_ps(slack);
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), two = _mm_set1_ps(2.0f);
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  for (size_t j = 0; j < kChunk; j += 4) {
    const __m128 c = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vgx, _mm_loadu_ps(ux + j)),
                                           _mm_mul_ps(vgy, _mm_loadu_ps(uy + j))),
                                _mm_mul_ps(vgz, _mm_loadu_ps(uz + j)));
    const __m128 sn = _mm_sqrt_ps(_mm_max_ps(zero, _mm_sub_ps(one, _mm_mul_ps(c, c))));
    const __m128 cw = _mm_sub_ps(_mm_mul_ps(c, vc), _mm_mul_ps(sn, vs));
    const __m128 nj = _mm_loadu_ps(n + j);
    const __m128 den = _mm_mul_ps(two, _mm_sub_ps(_mm_mul_ps(nj, cw), vsl));
    const __m128 np = _mm_add_ps(nj, vsl);
    const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(den, zero), _mm_cmpgt_ps(c, zero));
    const __m128 tj = _mm_div_ps(_mm_mul_ps(np, np), _mm_max_ps(den, _mm_set1_ps(1e-30f)));
    _mm_store_ps(t + j, _mm_or_ps(_mm_and_ps(ok, tj), _mm_andnot_ps(ok, inf)));
  }
#else
  for (size_t j = 0; j < kChunk; ++j) {
    const float c = gx * ux[j] + gy * uy[j] + gz * uz[j];
    const float cw = c * cos_cap - std::sqrt(std::max(0.0f, 1.0f - c * c)) * sin_cap;
    const float den = 2.0f * (n[j] * cw - slack);
    t[j] = c > 0.0f && den > 0.0f ? (n[j] + slack) * (n[j] + slack) / den
                                  : std::numeric_limits<float>::infinity();
  }
#endif
  which = 0;
  for (size_t j = 1; j < kChunk; ++j)
    if (t[j] < t[which]) which = static_cast<int>(j);
  return t[which];
}

}  // namespace

double free_cone_cap() { return kCap; }

double free_cone_radius(int level) { return 0.01 * std::exp2(0.5 * level); }

int free_cone_level(double d) {
  if (!(d >= free_cone_radius(0))) return -1;
  int l = 0;
  while (l + 1 < kFreeConeLevels && free_cone_radius(l + 1) <= d) ++l;
  return l;
}

std::vector<FreeCone> free_cones(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<Eigen::Vector3d>& blockers, double slack,
                                 const std::function<bool(const Eigen::Vector3d&, double,
                                                          const Eigen::Vector3d&)>& solid,
                                 double solid_margin) {
  // A blocker q (u = q - p) is inside the ball of radius d at p + d e iff e.u > |u|^2 / 2d.
  // For every e within kCap of a direction g, with q anywhere within `slack` of where it is
  // given: e.u >= |u| cos(phi + kCap) - slack, phi the angle between g and u, and
  // |u|^2 <= (|u| + slack)^2. So q blocks g's whole cap for every radius d above
  //   t(g, q) = (|u| + slack)^2 / (2 (|u| cos(phi + kCap) - slack)),
  // and g is free at a level iff the level's radius is at most T(g) = min over q of t(g, q).
  // t >= |u| / 2, so the blockers are visited nearest first until |u| / 2 passes T(g) or the
  // largest level's radius.
  // The blockers of one point go in chunks of kChunk, nearest first.
  const std::vector<Eigen::Vector3d>& dirs = cone_directions();
  const double cos_cap = std::cos(kCap), sin_cap = std::sin(kCap);
  const float cos_capf = static_cast<float>(cos_cap), sin_capf = static_cast<float>(sin_cap);
  const double d_max = free_cone_radius(kFreeConeLevels - 1);
  std::vector<FreeCone> out(points.size() * kFreeConeLevels);
  struct Blocker {
    Eigen::Vector3d dir;  // unit, from the point
    double n;             // distance
  };
  std::vector<Blocker> near;
  std::vector<float> ux, uy, uz, nf;  // float copies, padded to whole chunks with far blockers
  std::vector<double> reach(dirs.size());
  std::vector<int> free_dirs;
  for (size_t i = 0; i < points.size(); ++i) {
    near.clear();
    for (const auto& q : blockers) {
      const Eigen::Vector3d u = q - points[i];
      const double n = u.norm();
      if (n > 1e-9) near.push_back({u / n, n});
    }
    std::sort(near.begin(), near.end(), [](const Blocker& a, const Blocker& b) { return a.n < b.n; });
    const size_t padded = (near.size() + kChunk - 1) / kChunk * kChunk;
    ux.assign(padded, 0.0f);
    uy.assign(padded, 0.0f);
    uz.assign(padded, -1.0f);
    nf.assign(padded, 1e30f);
    for (size_t b = 0; b < near.size(); ++b) {
      ux[b] = static_cast<float>(near[b].dir.x());
      uy[b] = static_cast<float>(near[b].dir.y());
      uz[b] = static_cast<float>(near[b].dir.z());
      nf[b] = static_cast<float>(near[b].n);
    }
    for (size_t g = 0; g < dirs.size(); ++g) {
      const float gx = static_cast<float>(dirs[g].x()), gy = static_cast<float>(dirs[g].y()),
                  gz = static_cast<float>(dirs[g].z());
      double t_min = std::numeric_limits<double>::infinity();
      for (size_t j0 = 0; j0 < near.size(); j0 += kChunk) {
        if (0.5 * near[j0].n >= std::min(t_min, d_max)) break;
        // The chunk's least t in float picks a blocker; its t is then computed exactly, so
        // T(g) only ever takes a true blocker's value (a float slip can only keep it larger).
        int which = 0;
        const float tf = least_reach(gx, gy, gz, cos_capf, sin_capf, static_cast<float>(slack),
                                     ux.data() + j0, uy.data() + j0, uz.data() + j0, nf.data() + j0, which);
        if (!(tf < static_cast<float>(std::min(t_min, 1e30)) * 1.0001f)) continue;
        if (j0 + which >= near.size()) continue;
        const Blocker& b = near[j0 + which];
        const double c = dirs[g].dot(b.dir);
        if (c <= 0.0) continue;
        const double cos_widened = c * cos_cap - std::sqrt(std::max(0.0, 1.0 - c * c)) * sin_cap;
        const double den = 2.0 * (b.n * cos_widened - slack);
        if (den > 0.0) t_min = std::min(t_min, (b.n + slack) * (b.n + slack) / den * (1.0 + 1e-12));
      }
      reach[g] = t_min;
    }
    // The solid: the ball at level l in direction g, shrunk so that it lies inside the ball
    // of every direction of g's cap, and by the margin and slack. Balls of one direction
    // only grow with d (through p), so a direction the solid blocks stays blocked.
    const double shrink = 1.0 - 2.0 * std::sin(0.5 * kCap);
    size_t last_free = dirs.size() + 1;
    for (int l = 0; l < kFreeConeLevels; ++l) {
      const double d = free_cone_radius(l);
      if (solid) {
        const double r = d * shrink - solid_margin - slack - 1e-12;
        if (r > 0.0)
          for (size_t g = 0; g < dirs.size(); ++g)
            if (!(reach[g] < d) && solid(points[i] + d * dirs[g], r, dirs[g])) reach[g] = 0.0;
      }
      free_dirs.clear();
      for (size_t g = 0; g < dirs.size(); ++g)
        if (!(reach[g] < d)) free_dirs.push_back(static_cast<int>(g));
      FreeCone& c = out[i * kFreeConeLevels + l];
      if (free_dirs.empty()) {
        c.half_angle = -1.0f;
        continue;
      }
      if (free_dirs.size() == dirs.size()) continue;  // kAny
      if (l > 0 && free_dirs.size() == last_free) {  // the same set as the level below
        c = out[i * kFreeConeLevels + l - 1];
        continue;
      }
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int g : free_dirs) sum += dirs[g];
      last_free = free_dirs.size();
      if (!(sum.norm() > 1e-6 * static_cast<double>(free_dirs.size()))) continue;  // kAny
      const Eigen::Vector3d axis = sum.normalized();
      double least = 1.0;
      for (int g : free_dirs) least = std::min(least, dirs[g].dot(axis));
      // Every free direction is within kCap of a free g; the float axis is within 1e-6 rad of
      // the double one.
      const double widest = std::acos(std::clamp(least, -1.0, 1.0)) + kCap + 2e-6;
      c.axis = axis.cast<float>().normalized();
      c.half_angle = widest >= M_PI ? FreeCone::kAny : static_cast<float>(widest);
    }
  }
  return out;
}

namespace {

// Median splits along the widest axis into groups of at most `most` samples; each group's
// ball (bounding-box centre, radius to the farthest sample) is appended with its range.
void split_balls(const std::vector<Eigen::Vector3d>& pts, std::vector<int>& order, int b, int e,
                 int most, std::vector<ObjectModel::Ball>& out) {
  Eigen::Vector3d lo = pts[order[b]], hi = lo;
  for (int i = b; i < e; ++i) {
    lo = lo.cwiseMin(pts[order[i]]);
    hi = hi.cwiseMax(pts[order[i]]);
  }
  if (e - b <= most) {
    const Eigen::Vector3d c = 0.5 * (lo + hi);
    double r = 0.0;
    for (int i = b; i < e; ++i) r = std::max(r, (pts[order[i]] - c).norm());
    out.push_back({c, r * (1.0 + 1e-12) + 1e-12, b, e - b});
    return;
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int mid = b + (e - b) / 2;
  std::nth_element(order.begin() + b, order.begin() + mid, order.begin() + e,
                   [&](int x, int y) { return pts[x][axis] < pts[y][axis]; });
  split_balls(pts, order, b, mid, most, out);
  split_balls(pts, order, mid, e, most, out);
}

using Cloud = PointCloud;
using Tree = PointTree;
}  // namespace

struct ObjectModel::Impl {
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> samples;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Cloud cloud;
  std::unique_ptr<Tree> tree;
  std::vector<FreeCone> cones;
  std::vector<Ball> balls, fine;
  std::vector<int> ball_samples;
};

ObjectModel::ObjectModel(TriangleMesh mesh, std::vector<Eigen::Vector3d> samples)
    : impl_(std::make_unique<Impl>()) {
  if (samples.empty()) throw BisectorError("object model needs at least one sample");
  for (const auto& s : samples)
    if (!s.allFinite()) throw BisectorError("object model has a non-finite sample");
  impl_->mesh = std::move(mesh);
  impl_->samples = std::move(samples);
  Eigen::Vector3d lo = impl_->samples[0], hi = lo;
  for (const auto& s : impl_->samples) {
    lo = lo.cwiseMin(s);
    hi = hi.cwiseMax(s);
  }
  impl_->centre = 0.5 * (lo + hi);
  for (const auto& s : impl_->samples)
    impl_->radius = std::max(impl_->radius, (s - impl_->centre).norm());
  impl_->cloud.pts = &impl_->samples;
  impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  impl_->tree->buildIndex();
  impl_->cones = free_cones(impl_->samples, impl_->samples, 0.0);
  std::vector<int>& order = impl_->ball_samples;
  order.resize(impl_->samples.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<Ball> coarse;
  split_balls(impl_->samples, order, 0, static_cast<int>(order.size()), 64, coarse);
  for (Ball& c : coarse) {
    const int fine_first = static_cast<int>(impl_->fine.size());
    split_balls(impl_->samples, order, c.first, c.first + c.count, 8, impl_->fine);
    impl_->balls.push_back({c.centre, c.radius, fine_first, static_cast<int>(impl_->fine.size()) - fine_first});
  }
}

ObjectModel::~ObjectModel() = default;
ObjectModel::ObjectModel(ObjectModel&&) noexcept = default;
ObjectModel& ObjectModel::operator=(ObjectModel&&) noexcept = default;

Result<ObjectModel> ObjectModel::from_rig(const RigConfig& rig, const SamplingConfig& sampling) {
  if (!rig.object) return Error{"the rig has no object", rig.source, {}, {}};
  if (sampling.object_samples < 1)
    return Error{"sampling.object_samples must be at least 1", {}, {}, {}};
  const std::string path = resolve_mesh(rig);
  auto mesh = load_mesh(path, rig.object->mesh_scale);
  if (!mesh) return mesh.error();
  auto samples = sample_mesh(*mesh, sampling.object_samples, sampling.seed);
  if (samples.empty()) return Error{"cannot sample the object mesh", path, {}, {}};
  return ObjectModel(std::move(mesh).value(), std::move(samples));
}

const TriangleMesh& ObjectModel::mesh() const { return impl_->mesh; }
const std::vector<Eigen::Vector3d>& ObjectModel::samples() const { return impl_->samples; }
const Eigen::Vector3d& ObjectModel::centre() const { return impl_->centre; }
double ObjectModel::radius() const { return impl_->radius; }

const FreeCone& ObjectModel::free_cone(size_t i, int level) const {
  return impl_->cones[i * kFreeConeLevels + level];
}
const std::vector<ObjectModel::Ball>& ObjectModel::sample_balls() const { return impl_->balls; }
const std::vector<ObjectModel::Ball>& ObjectModel::fine_balls() const { return impl_->fine; }
const std::vector<int>& ObjectModel::ball_samples() const { return impl_->ball_samples; }

std::pair<size_t, double> ObjectModel::nearest(const Eigen::Vector3d& p) const {
  size_t idx = 0;
  double d2 = 0.0;
  nanoflann::KNNResultSet<double, size_t> rs(1);
  rs.init(&idx, &d2);
  impl_->tree->findNeighbors(rs, p.data(), nanoflann::SearchParams());
  return {idx, std::sqrt(d2)};
}

}  // namespace bisector::pipeline
