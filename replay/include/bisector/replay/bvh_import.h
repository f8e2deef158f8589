// BVH import: maps a parsed BVH skeleton onto our 14 bones (through a mapping table), turns
// its motion into bone poses under the frame contract (sample.h) and into what each sensor
// of the rig would read, and writes that as a session.
#pragma once

#include <bisector/replay/bvh.h>
#include <bisector/result.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace bisector::replay {

/// Which BVH nodes make one of our bones.
struct BvhBoneMap {
  std::string proximal;  ///< joint at the bone's origin
  std::string distal;    ///< joint (or "<joint>.end" End Site) at its far end; sets the length
  std::string orient;    ///< joint whose rotation the bone follows; empty = proximal
  /// true: +Y is re-aimed every frame at the distal joint (for bones spanning several BVH
  /// joints, e.g. the torso over the spine); false: the bone is rigid on `orient`.
  bool aim = false;
  bool operator==(const BvhBoneMap&) const = default;
};

/// A mapping table (config/bvh/*.toml documents the format).
struct BvhMapping {
  std::string name;
  std::vector<std::string> detect;  ///< joints that all exist in skeletons of this convention
  std::string anterior = "+z";      ///< the BVH axis the subject faces in the rest pose
  std::array<BvhBoneMap, kBoneCount> bones{};
  std::string source;  ///< file it came from, or "built-in"
  /// Same table (source ignored).
  bool same_table(const BvhMapping& o) const {
    return name == o.name && detect == o.detect && anterior == o.anterior && bones == o.bones;
  }
};

/// Parses a mapping table; errors name the source, key and line.
Result<BvhMapping> parse_bvh_map(const std::string& toml_text, const std::string& source);
Result<BvhMapping> load_bvh_map(const std::string& path);
/// The built-in tables: "cmu-motionbuilder" and "cmu-3dsmax" (equal to config/bvh/*.toml).
const std::vector<BvhMapping>& builtin_bvh_maps();
/// The built-in table whose `detect` joints all exist in `skel`; error (naming the file and the
/// joints looked for) if none does.
Result<BvhMapping> detect_bvh_map(const BvhSkeleton& skel, const std::string& source);

/// How to read the file.
struct BvhImportOptions {
  std::optional<BvhMapping> map;  ///< nullopt: detect_bvh_map
  std::optional<double> scale;    ///< metres per file unit; nullopt: infer from height
  char up = 'y';                  ///< the file's up axis, 'y' or 'z'
  /// Floor height in file units along the up axis; nullopt: calibrate from the feet (where
  /// planted feet rest, see BvhImporter::create in bvh_import.cpp).
  std::optional<double> floor;
  /// Keep frame 0 even if it is a rest/T-pose frame discontinuous with the motion.
  bool keep_first = false;
};

/// The object carried in the clip, from --object-track/--object-mesh.
struct BvhObjectTrack {
  std::map<int, Pose> poses;  ///< BVH frame -> object pose in file units and axes
};
/// Parses the CSV (header `frame,x,y,z,qw,qx,qy,qz`); errors name the file and line.
/// Frames must be in 0..frame_count-1, unique; quaternions unit within 1e-3 (normalised).
Result<BvhObjectTrack> parse_object_track(const std::string& text, const std::string& source,
                                          int frame_count);
Result<BvhObjectTrack> load_object_track(const std::string& path, int frame_count);

/// A clip resolved against a mapping: the rig of the subject and per-frame poses.
class BvhImporter {
 public:
  /// Resolves the mapping (errors name the missing joint and the map), scale, floor and the
  /// subject's rig (default_rig() with this skeleton's lengths, radii, widths and height).
  /// The importer keeps a pointer to `clip`: the clip must outlive it (and not move).
  static Result<BvhImporter> create(const BvhClip& clip, const BvhImportOptions& opt);

  const BvhClip& clip() const { return *clip_; }
  const RigConfig& rig() const { return rig_; }
  RigConfig& rig() { return rig_; }
  const BvhMapping& mapping() const { return map_; }
  double scale() const { return scale_; }  ///< m per file unit
  std::string scale_reason() const { return scale_reason_; }
  double floor() const { return floor_; }  ///< file units along up
  const std::string& floor_reason() const { return floor_reason_; }
  int first_frame() const { return first_frame_; }  ///< 1 if a leading T-pose was dropped
  double height() const { return rig_.height; }     ///< m, rest-pose standing height

  /// A file-frame pose (units, axes) in world metres with the floor at z = 0.
  Pose to_world(const Pose& file_pose) const;
  /// The inverse of to_world: a world pose (metres, +Z up, floor at 0) in file units and axes.
  Pose to_file(const Pose& world_pose) const;
  /// The 14 bone poses (world-from-bone) of BVH frame `frame`; `scratch` holds FK results.
  void bone_poses(int frame, std::array<Pose, kBoneCount>& out, std::vector<Pose>& scratch) const;
  /// Appends, for frame `frame`, one sample per body sensor of the rig: what it reads.
  void body_samples(int frame, const std::array<Pose, kBoneCount>& bones,
                    std::vector<SensorSample>& out) const;
  /// Node indices of bone b: proximal, distal, orient.
  std::array<int, 3> bone_nodes(Bone b) const { return nodes_[static_cast<int>(b)]; }
  /// The frame's time (s): frame * frame_time.
  double time_of(int frame) const { return frame * clip_->frame_time; }

 private:
  const BvhClip* clip_ = nullptr;
  BvhMapping map_;
  RigConfig rig_;
  double scale_ = 1.0;
  std::string scale_reason_;
  double floor_ = 0.0;
  std::string floor_reason_;
  int first_frame_ = 0;
  int up_ = 1;  // index of the up axis in the file
  Eigen::Quaterniond to_z_up_ = Eigen::Quaterniond::Identity();
  std::array<std::array<int, 3>, kBoneCount> nodes_{};
  std::array<Eigen::Quaterniond, kBoneCount> align_{};  // orient-joint-from-bone at rest
  std::array<bool, kBoneCount> aim_{};
};

/// Everything `bisector import bvh` does, as a library call.
struct BvhImportRequest {
  std::string bvh_path;
  std::string output;
  BvhImportOptions options;
  std::string map_path;      ///< if set, overrides options.map
  std::string object_track;  ///< CSV, optional; requires object_mesh
  std::string object_mesh;
  /// m per mesh unit. Default: the BVH's own scale, i.e. the mesh is in the same units as the
  /// object track (what `bisector prop` writes); a mesh in metres needs 1.
  std::optional<double> mesh_scale;
  /// The object's name in the session and rig (what the recognizer matches templates by);
  /// default: the mesh file's stem.
  std::string object_name;
  std::string subject;  ///< the subject's name in the session (default: the file's stem)
  /// Segments to store: CLASS (the whole clip) or CLASS:FIRST-LAST (BVH frame numbers).
  std::vector<std::string> labels;
};
struct BvhImportReport {
  std::string map_name;
  double scale = 0.0;
  std::string scale_reason;
  double floor = 0.0;
  double height = 0.0;
  int frames = 0;  ///< frames written
  int first_frame = 0;
  uint64_t samples = 0;
  bool object = false;
  double mesh_scale = 0.0;  ///< m per mesh unit used (with an object)
  std::string mesh_scale_reason;
  std::vector<uint32_t> annotations;  ///< ids of the segments stored, in --label order
};
/// Parses a --label value against a clip of `frame_count` frames: class, first, last frame.
struct BvhLabel {
  std::string label;
  int first = 0;
  int last = 0;
};
Result<BvhLabel> parse_bvh_label(const std::string& spec, int frame_count);
/// Reads, converts and writes the session (SessionWriter). Errors name file and line.
Result<BvhImportReport> import_bvh_session(const BvhImportRequest& req);

}  // namespace bisector::replay
