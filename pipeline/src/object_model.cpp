// Object sampling and nearest-sample queries (nanoflann k-d tree over the object samples,
// built once in object coordinates).
#include <bisector/pipeline/object_model.h>

#include "random.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>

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
struct Cloud {
  const std::vector<Eigen::Vector3d>* pts = nullptr;
  size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return (*pts)[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>,
                                                 Cloud, 3>;
}  // namespace

struct ObjectModel::Impl {
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> samples;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Cloud cloud;
  std::unique_ptr<Tree> tree;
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

std::pair<size_t, double> ObjectModel::nearest(const Eigen::Vector3d& p) const {
  size_t idx = 0;
  double d2 = 0.0;
  nanoflann::KNNResultSet<double, size_t> rs(1);
  rs.init(&idx, &d2);
  impl_->tree->findNeighbors(rs, p.data(), nanoflann::SearchParams());
  return {idx, std::sqrt(d2)};
}

}  // namespace bisector::pipeline
