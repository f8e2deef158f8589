// The rig: which sensor sits on which bone or on the object, where, and the subject's body.
// Loaded from TOML (config/rig/default.toml documents every key); every error names the file
// and the key.
#pragma once

#include <bisector/result.h>
#include <bisector/sample.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace bisector {

/// One bone of the subject: cylinder size and the sensor strapped to it.
struct BoneSpec {
  double length = 0.0;  ///< m, proximal to distal joint
  double radius = 0.0;  ///< m, of the cylinder that models it
  std::optional<uint16_t> sensor;  ///< sensor id, if a sensor is on this bone
  Pose sensor_in_bone;  ///< the sensor's pose in bone coordinates (bone-from-sensor)
};

/// One sensor on the object.
struct ObjectSensor {
  uint16_t id = 0;
  Pose sensor_in_object;  ///< the sensor's pose in object coordinates (object-from-sensor)
};

/// The object tracked beside the body.
struct ObjectSpec {
  std::string name;
  std::string mesh;   ///< as written in the file (relative paths resolve, see resolve_mesh)
  double mesh_scale = 1.0;  ///< metres per mesh unit
  std::vector<ObjectSensor> sensors;
};

/// Skeleton attachment of the limbs to the torso, for generators, importers, calibration.
struct SkeletonSpec {
  double shoulder_half_width = 0.18;  ///< m, torso axis to shoulder joint, sideways
  double shoulder_drop = 0.06;        ///< m, below the neck along the torso axis
  double hip_half_width = 0.09;       ///< m, pelvis to hip joint, sideways
};

struct RigConfig {
  std::string name = "default";
  std::string subject;
  double height = 1.75;  ///< m, the subject's standing height (informative)
  std::array<BoneSpec, kBoneCount> bones{};
  SkeletonSpec skeleton;
  std::optional<ObjectSpec> object;
  std::string source;    ///< file the config came from (for messages); may be a description
  std::string base_dir;  ///< directory relative mesh paths resolve against

  const BoneSpec& bone(Bone b) const { return bones[static_cast<int>(b)]; }
  BoneSpec& bone(Bone b) { return bones[static_cast<int>(b)]; }
  /// The bone carrying sensor `id`, if any.
  std::optional<Bone> bone_for_sensor(uint16_t id) const;
  /// The object sensor `id`, if it is one.
  const ObjectSensor* object_sensor(uint16_t id) const;
  /// Every sensor id of the rig, body sensors first in bone order, then the object's.
  std::vector<uint16_t> sensor_ids() const;
};

/// Parses a rig from TOML text. `source` names it in errors; `base_dir` resolves meshes.
/// Validates: every bone present with positive length and radius, known bone names, unique
/// sensor ids, unit quaternions (within 1e-3), known units.
Result<RigConfig> parse_rig(const std::string& toml_text, const std::string& source,
                            const std::string& base_dir);
/// Loads and validates a rig file.
Result<RigConfig> load_rig(const std::string& path);
/// The bundled default rig (config/rig/default.toml); throws BisectorError if it is broken.
RigConfig default_rig();
/// Writes a rig as TOML that parse_rig reads back to an equal rig (lengths in metres).
std::string rig_to_toml(const RigConfig& rig);
/// The object mesh's path: absolute as is; else relative to base_dir, then to the bundled
/// config/objects/. Returns the first that exists (or the base_dir candidate if none does).
std::string resolve_mesh(const RigConfig& rig);

/// What a sensor at `sensor_in_bone` reads when its bone is at `bone_pose` (world-from-sensor).
inline Pose sensor_pose_for(const Pose& bone_pose, const Pose& sensor_in_bone) {
  return bone_pose * sensor_in_bone;
}
/// The bone's pose from its sensor's reading: the calibration applied (world-from-bone).
inline Pose bone_pose_from(const Pose& sensor_pose, const Pose& sensor_in_bone) {
  return sensor_pose * sensor_in_bone.inverse();
}

/// The bundled data directory: find_data_dir().path (data_dir.h says where it looks).
std::string config_dir();

}  // namespace bisector
