// The Interaction Bisector Surface of one frame (paper §3.1): the Voronoi ridges between a
// body site and an object site, bounded by a shell of sites around the scene. compute_ibs is
// implemented in ibs_qhull.cpp, the only file that includes qhull (libqhull_r, reentrant:
// every call has its own qhull state, so calls may run in parallel).
#pragma once

#include <bisector/result.h>

#include <Eigen/Core>

#include <vector>

namespace bisector::pipeline {

/// The sites of one Voronoi diagram: `body` sites first, then `object` sites, then shell
/// sites (the rest). Sites must be finite.
struct IbsSites {
  std::vector<Eigen::Vector3d> points;
  int body = 0;
  int object = 0;
  /// Sites of the scene left out of the diagram (culled). Every ridge is cut back to where
  /// none of them is nearer than its own two sites, which makes it the ridge of the diagram
  /// with them (without them, cells only grow); ridges then touch the shell only if their cut
  /// polygon does. Only ridges of left-out sites themselves are missing.
  std::vector<Eigen::Vector3d> left_out;
  int shell() const { return static_cast<int>(points.size()) - body - object; }
};

/// One body-object Voronoi ridge: a convex planar polygon on the bisector plane of its sites.
struct IbsRidge {
  int body_site = 0;    ///< index into IbsSites::points, in [0, body)
  int object_site = 0;  ///< index into IbsSites::points, in [body, body + object)
  int first = 0;        ///< polygon: Ibs::polygon[first, first + count), cyclic order
  int count = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< area centroid of the polygon
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit, from the body site to the object site
  double area = 0.0;      ///< m^2
  double distance = 0.0;  ///< m, from the centre to either site
};

struct Ibs {
  std::vector<Eigen::Vector3d> vertices;  ///< Voronoi vertices used by the ridges
  std::vector<int> polygon;               ///< ridge polygons as indices into `vertices`
  std::vector<IbsRidge> ridges;           ///< sorted by (body_site, object_site)
  int dropped_open = 0;   ///< body-object ridges dropped: touching the shell or infinity
  int clipped = 0;        ///< ridges cut back by left-out sites
  int dropped_clipped = 0;  ///< ridges that left-out sites cut away entirely
  double qhull_seconds = 0.0;  ///< the Delaunay triangulation
  double walk_seconds = 0.0;   ///< extracting the ridges
};

/// The body-object ridges of the Voronoi diagram of `sites`. Ridges with a vertex at
/// infinity or shared with a shell site's region are dropped. Fewer than 5 sites, or sites
/// that are all coplanar, give qhull's error (e.g. QH6154, "initial simplex is flat") as an
/// Error whose message carries qhull's text; non-finite sites are an Error without calling
/// qhull. Near-coincident sites are merged by qhull (the duplicate gets no ridge).
Result<Ibs> compute_ibs(const IbsSites& sites);

/// Only qhull's Delaunay triangulation of the same sites with the same options: the
/// baseline the benchmark compares a whole frame against. Returns the facet count.
Result<int> delaunay_only(const std::vector<Eigen::Vector3d>& points);

/// `count` sites on a sphere (a Fibonacci spiral, which has no pole clusters), symmetric
/// under x -> -x about the centre so that a mirrored scene gets a mirrored shell: a spiral
/// over x > 0, its mirror image, and a ring on the plane x = 0. No two sites are much closer
/// than the mean spacing (0.8 of it). Each site's distance from the centre differs from
/// `radius` by at most 1e-9 of it (deterministically; mirror images alike), so that qhull
/// never sees exactly cospherical sites.
std::vector<Eigen::Vector3d> fibonacci_shell(const Eigen::Vector3d& centre, double radius,
                                             int count);

}  // namespace bisector::pipeline
