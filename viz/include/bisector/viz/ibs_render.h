// A picture of one frame's IBS from a fixed camera (as the paper's Fig. 4): the bone cylinders,
// the object mesh and the weighted IBS faces coloured by body region, painter's algorithm.
#pragma once

#include <bisector/pipeline/body_model.h>
#include <bisector/pipeline/feature.h>
#include <bisector/pipeline/object_model.h>
#include <bisector/result.h>
#include <bisector/sample.h>

#include <Eigen/Core>

#include <string>

namespace bisector::viz {

/// A pinhole camera looking at the scene centre from the front-right, above (world +Z up).
struct Camera {
  Eigen::Vector3d eye, centre, right, up, fwd;
  double scale = 1.0;  ///< pixels per unit of (lateral offset / depth)
  int w = 0, h = 0;    ///< image size in pixels
  /// The camera framing a scene box of `w` x `h` pixels (the box of an analysed frame).
  static Camera framing(const Eigen::Vector3d& scene_min, const Eigen::Vector3d& scene_max, int w,
                        int h);
  /// x, y in pixels, z the depth along fwd (positive in front of the eye).
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
};

/// The 1000 x 1000 PNG of `a` (analysed from `frame`): body from `body`'s samples, the object
/// mesh of `object` (null: none), IBS faces of positive weight coloured at hierarchy `level`
/// (0-based). Errors name the file, or say the build cannot draw (no Cairo).
Status write_ibs_png(const std::string& path, const pipeline::FrameIbs& a,
                     const pipeline::BodyModel& body, const pipeline::ObjectModel* object,
                     const RigFrame& frame, int level);

}  // namespace bisector::viz
