// The fourteen objects of the synthetic dataset (the paper's Table 1), built from primitives:
// their meshes (written as OBJ into config/objects/), signed distance, grasps and sensors.
//
// Object frame (every object): origin at the centre of the object's footprint on its support
// (floor or table top), +Z up in the object's resting pose, +X the object's "depth" axis (a
// subject approaching the object stands on its -X side facing +X), +Y to that subject's left.
// Handheld objects (pistol, rifle, book, cup, hat) use the same rule in the pose they rest in
// on a table or the floor (guns lie on their side); their grips are given as grasps.
#pragma once

#include <bisector/rig.h>
#include <bisector/sample.h>

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::synth {

/// One solid primitive, placed in the object frame by `pose` (object-from-primitive).
struct Primitive {
  enum class Kind { box, cylinder, annulus, torus, sphere };
  Kind kind = Kind::box;
  Pose pose;
  /// box: half extents; cylinder: (radius, -, half height); annulus: (outer r, inner r, half
  /// height); torus: (major R, minor r, -); sphere: (radius, -, -). Axes of cylinder, annulus
  /// and torus are the primitive's +Z.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

/// Where a hand holds an object: a point on its surface, the surface's outward normal there,
/// and the direction the fingers point (tangent to the surface). Object coordinates, for the
/// right hand; the left hand uses the mirror image (y -> -y) unless given separately.
struct Grasp {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d fingers = Eigen::Vector3d::UnitX();
};

struct ObjectModel {
  std::string name;
  std::vector<Primitive> parts;
  Eigen::Vector3d half_extent = Eigen::Vector3d::Zero();  ///< of the footprint box (x, y) and
                                                          ///< the full height (z)
  int symmetry = 1;  ///< rotational symmetry about +Z: 1, 2 (boxes), 0 = any angle (round)
  double seat_height = 0.0;     ///< top surface one can sit or lean on (0: none)
  Grasp one_hand;               ///< a single-hand hold (right hand)
  Grasp two_left, two_right;    ///< a two-handed hold
  bool two_handed_only = false; ///< too big or heavy for one hand
  bool one_handed_only = false; ///< too small for two hands
  std::array<Pose, 2> sensors;  ///< object-from-sensor of the two object sensors
  /// Rest-from-use transform for objects designed in the pose they are used in (guns:
  /// barrel +X, grip down); identity for the others.
  Pose use_in_rest;
  /// For objects designed in their use pose: a one-hand hold of the object lying at rest,
  /// from above (rest coordinates, the same for either hand, not mirrored). The guns lie on
  /// their side, so the grip's hold of one hand faces the floor; they are picked up, carried
  /// and put down by this hold and only aimed by the use-frame grasps.
  std::optional<Grasp> lift;
};

/// The mirror image of a grasp (y -> -y): the left hand's version of a right-hand grasp.
Grasp mirror_grasp(const Grasp& g);
/// The grasp of `hand_side` (0 left, 1 right) on `m`: two-handed or the dominant hand's
/// one-handed hold, mirrored for a left-handed subject, turned by the object's `spin` about
/// +Z (for round objects placed at any angle).
Grasp grasp_for(const ObjectModel& m, bool two_hands, int hand_side, bool left_handed,
                double spin = 0.0);

/// The object names, in the order of Table 1.
const std::vector<std::string>& object_names();
/// The model of object `name`; throws BisectorError for an unknown name.
const ObjectModel& object_model(std::string_view name);

/// Signed distance (m) from a point in object coordinates to the object's surface: negative
/// inside. The union of the parts (min over parts).
double object_sdf(const ObjectModel& m, const Eigen::Vector3d& p_object);
double primitive_sdf(const Primitive& p, const Eigen::Vector3d& p_object);

/// A triangle mesh (vertices in object coordinates, triangles as vertex index triples,
/// outward winding).
struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
};
TriMesh object_mesh(const ObjectModel& m);
/// The mesh as Wavefront OBJ text (deterministic: fixed precision, fixed order).
std::string object_obj_text(const ObjectModel& m);
/// Writes <dir>/<name>.obj for every object. Returns the paths written; throws BisectorError
/// if a file cannot be written.
std::vector<std::string> write_object_meshes(const std::string& dir);

/// The rig's object spec for `m`: mesh "<name>.obj" (resolved against config/objects/),
/// sensors with ids `first_id`, `first_id + 1`.
ObjectSpec object_spec(const ObjectModel& m, uint16_t first_id = 14);

}  // namespace bisector::synth
