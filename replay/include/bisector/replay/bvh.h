// BVH motion capture files: the parser (hierarchy + motion) and forward kinematics.
// Everything here is in the file's own units and axes; bvh_import.h maps it onto our rig.
#pragma once

#include <bisector/result.h>
#include <bisector/sample.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::replay {

/// One motion channel of a joint, as named in its CHANNELS line.
enum class BvhChannel : uint8_t {
  x_position,
  y_position,
  z_position,
  x_rotation,
  y_rotation,
  z_rotation
};
std::string_view bvh_channel_name(BvhChannel c);

/// A node of the hierarchy: a ROOT, a JOINT, or an End Site (no channels, no children).
/// End Sites are named "<parent>.end" so a mapping can refer to them.
struct BvhJoint {
  std::string name;
  int parent = -1;  ///< index into BvhSkeleton::joints, -1 for a root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< in the parent's frame, file units
  std::vector<BvhChannel> channels;  ///< in file order (rotation order = this order)
  int first_channel = 0;             ///< index of the first of them in a motion line
  bool end_site = false;
  std::vector<int> children;
  uint64_t line = 0;  ///< line of its ROOT/JOINT/End Site keyword
};

/// The hierarchy. Parents always come before their children in `joints`.
struct BvhSkeleton {
  std::vector<BvhJoint> joints;
  int channel_count = 0;  ///< values per motion line
  /// Index of the joint called `name`, or -1.
  int find(std::string_view name) const;
};

/// A whole parsed file.
struct BvhClip {
  std::string source;  ///< file name for messages
  BvhSkeleton skeleton;
  int frame_count = 0;
  double frame_time = 0.0;         ///< s
  uint64_t first_motion_line = 0;  ///< line number of frame 0 (frame f is on line this + f)
  std::vector<double> motion;      ///< frame_count x channel_count, row-major, as in the file

  std::span<const double> frame(int f) const {
    const auto n = static_cast<size_t>(skeleton.channel_count);
    return {motion.data() + static_cast<size_t>(f) * n, n};
  }
};

/// Parses BVH text. `source` names the file in errors; every error carries the line number.
/// Accepts any number (0..6) and order of position/rotation channels per joint, several
/// ROOTs, End Sites; requires one frame per motion line, `Frames:` equal to the number of
/// motion lines, a positive Frame Time, finite numbers.
Result<BvhClip> parse_bvh(std::string_view text, const std::string& source);
/// Reads and parses a BVH file.
Result<BvhClip> load_bvh(const std::string& path);

/// The local transform of joint `j` (parent-from-joint) for one frame's channel values:
/// translation = offset + position channels, rotation = product of the rotation channels in
/// file order (the usual BVH convention: "Zrotation Xrotation Yrotation" is Rz * Rx * Ry).
/// Angles in the file are degrees.
Pose bvh_local_pose(const BvhJoint& j, std::span<const double> values);

/// Global (world-from-node) poses of every node for one frame, file units and axes.
/// `out` is resized to the node count. `frame` < 0 gives the rest pose (all channels zero).
void bvh_forward_kinematics(const BvhClip& clip, int frame, std::vector<Pose>& out);

}  // namespace bisector::replay
