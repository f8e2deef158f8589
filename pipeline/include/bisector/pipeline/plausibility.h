// Is a session's object plausible for its body? Checks an importer runs on what it wrote, so a
// mesh in the wrong units (a 5 m box with the body inside it) is said, not silently used.
#pragma once

#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <string>
#include <vector>

namespace bisector::pipeline {

struct ObjectPlausibility {
  double size = 0.0;             ///< m, the largest side of the mesh's bounding box (scaled)
  int frames = 0;                ///< frames with a valid body and object
  double body_inside = 0.0;      ///< fraction of them with the pelvis inside the object's box
  std::vector<std::string> warnings;  ///< empty when plausible
};

/// Object sizes outside this range (m) are implausible for a handled or stepped-over object.
inline constexpr double kMaxObjectSize = 3.0;
inline constexpr double kMinObjectSize = 0.03;
/// The body counts as "inside the object" when its pelvis is in the mesh's bounding box in more
/// than this fraction of the frames.
inline constexpr double kMaxInsideFraction = 0.5;

/// Loads the rig's object mesh (at its mesh_scale) and checks it against the frames of
/// `samples`. Errors: no object in the rig, or its mesh cannot be read.
Result<ObjectPlausibility> check_object_plausibility(const RigConfig& rig,
                                                     const std::vector<SensorSample>& samples);

}  // namespace bisector::pipeline
