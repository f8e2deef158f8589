// The object of the interaction: its mesh (loaded once, in object coordinates, metres), its
// area-uniform surface samples, and nearest-sample queries for culling.
#pragma once

#include <bisector/pipeline_config.h>
#include <bisector/result.h>
#include <bisector/rig.h>

#include <Eigen/Core>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace bisector::pipeline {

/// A triangle mesh: #V vertices (metres, object coordinates) and #F index triples.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  double area() const;
};

/// Loads every mesh of a model file (OBJ, PLY, STL, OFF, glTF... whatever assimp reads),
/// node transforms applied, triangulated, scaled by `scale` (metres per file unit).
/// Errors name the file and carry assimp's message; a file without triangles is an error.
/// (Implemented in object_mesh_assimp.cpp, the only file that includes assimp.)
Result<TriangleMesh> load_mesh(const std::string& path, double scale);

/// `count` points uniformly distributed over the mesh's area (triangle chosen by area,
/// then a uniform barycentric point), deterministic for a seed. Empty mesh -> empty.
std::vector<Eigen::Vector3d> sample_mesh(const TriangleMesh& mesh, int count, uint64_t seed);

class ObjectModel {
 public:
  /// An object from a mesh and its samples (object coordinates). The samples must be
  /// finite and non-empty (throws BisectorError otherwise); the mesh is only drawn.
  ObjectModel(TriangleMesh mesh, std::vector<Eigen::Vector3d> samples);
  ~ObjectModel();
  ObjectModel(ObjectModel&&) noexcept;
  ObjectModel& operator=(ObjectModel&&) noexcept;

  /// The rig's object: resolve_mesh(rig), scaled by mesh_scale, sampled with
  /// `sampling.object_samples` points. Errors name the mesh file.
  static Result<ObjectModel> from_rig(const RigConfig& rig, const SamplingConfig& sampling);

  const TriangleMesh& mesh() const;
  const std::vector<Eigen::Vector3d>& samples() const;
  /// The centre and radius of a sphere holding every sample (object coordinates).
  const Eigen::Vector3d& centre() const;
  double radius() const;
  /// The sample nearest to `p` (object coordinates): index and distance. Thread-safe.
  std::pair<size_t, double> nearest(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::pipeline
