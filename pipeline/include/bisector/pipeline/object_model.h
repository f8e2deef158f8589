// The object of the interaction: its mesh (loaded once, in object coordinates, metres), its
// area-uniform surface samples, and nearest-sample queries for culling.
#pragma once

#include <bisector/pipeline_config.h>
#include <bisector/result.h>
#include <bisector/rig.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <functional>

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

/// Culling support (docs/features.md, "Culling"). A Voronoi ridge between a site p and a site
/// o has its centre c at one distance d from both and no site closer to c than d (c lies in
/// p's cell): the ball of radius d centred at c = p + d e holds no site and touches p. For a
/// point p of a sampled surface, the FreeCone of level l holds every direction e for which
/// that ball, of radius d >= free_cone_radius(l), holds none of the surface's own samples
/// (the "blockers"). Balls only grow with d, so a level bounds every larger radius too.
struct FreeCone {
  static constexpr float kAny = 4.0f;  ///< a half angle above pi: no restriction
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ();  ///< unit
  float half_angle = kAny;  ///< radians; negative: no direction at all (no such ridge)
};
inline constexpr int kFreeConeLevels = 12;
/// The radius of a level: 1 cm * 2^(l/2), l = 0..11 (1 cm to 45 cm; the last level also
/// bounds every larger radius).
double free_cone_radius(int level);
/// The largest level whose radius is at most d; -1 below 1 cm.
int free_cone_level(double d);
/// The angle (radians) every direction is within of one of the tested directions.
double free_cone_cap();
/// The cones of every point at every level (point-major: kFreeConeLevels per point). A
/// blocker within 1e-9 m of the point is the point itself and ignored; each blocker counts as
/// anywhere within `slack` metres of where it is given. Directions are tested on a fixed
/// mirror-symmetric set (fibonacci_shell), each standing for the cap of directions around it,
/// so the cones are conservative; points and blockers mirrored in x -> -x give mirrored cones.
/// With `solid`, a direction g is also blocked from a level on when solid(c, r, g) says so for
/// the ball of that level grown from the point towards g, shrunk (centre c, radius r) so that
/// it lies inside the ball of every direction of g's cap, less `solid_margin` and the slack:
/// the caller's own rule for balls no ridge can have (body_model.h: entering a bone's solid
/// cylinder). The rule must keep blocking as the ball grows along g.
std::vector<FreeCone> free_cones(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<Eigen::Vector3d>& blockers, double slack,
                                 const std::function<bool(const Eigen::Vector3d&, double,
                                                          const Eigen::Vector3d&)>& solid = {},
                                 double solid_margin = 0.0);
/// The points seen from `apex` within `half_angle` (radians) of `axis`, tested against balls.
class Cone {
 public:
  Cone(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double half_angle)
      : apex_(apex), axis_(axis.normalized()), all_(half_angle >= M_PI), none_(half_angle < 0.0),
        cos_(std::cos(half_angle)), sin_(std::sin(half_angle)) {}
  /// Whether some point of the ball is in the cone (never false when one is; may be true
  /// within 1e-12 relative of the boundary).
  bool meets(const Eigen::Vector3d& centre, double radius) const {
    if (all_) return true;
    if (none_) return false;
    const Eigen::Vector3d v = centre - apex_;
    const double l2 = v.squaredNorm();
    if (l2 <= radius * radius) return true;
    // The ball is seen under a half angle phi, sin(phi) = radius / |v|: it meets the cone iff
    // the angle between v and the axis is at most half_angle + phi.
    const double l = std::sqrt(l2);
    const double sp = radius / l, cp = std::sqrt(std::max(0.0, 1.0 - sp * sp));
    if (sin_ * cp + cos_ * sp < 0.0) return true;  // half_angle + phi > pi
    return v.dot(axis_) >= l * (cos_ * cp - sin_ * sp) - 1e-12 * l;
  }

 private:
  Eigen::Vector3d apex_, axis_;
  bool all_, none_;
  double cos_, sin_;
};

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

  /// The free cone of sample i at `level` against the other samples (object coordinates).
  const FreeCone& free_cone(size_t i, int level) const;
  /// Balls (object coordinates) over nearby samples, for culling: coarse balls of up to 64
  /// samples, each holding the fine balls [first, first + count) of up to 8 samples, each
  /// holding the samples ball_samples()[first, first + count).
  struct Ball {
    Eigen::Vector3d centre;
    double radius;
    int first = 0, count = 0;
  };
  const std::vector<Ball>& sample_balls() const;
  const std::vector<Ball>& fine_balls() const;
  const std::vector<int>& ball_samples() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bisector::pipeline
