// import_bvh_session: BVH (+ optional object track) -> a recorded session (SessionWriter).
#include <bisector/replay/bvh_import.h>
#include <bisector/replay/session.h>

#include <filesystem>

namespace bisector::replay {

Result<BvhImportReport> import_bvh_session(const BvhImportRequest& req) {
  namespace fs = std::filesystem;
  auto clip = load_bvh(req.bvh_path);
  if (!clip) return clip.error();
  BvhImportOptions opt = req.options;
  if (!req.map_path.empty()) {
    auto m = load_bvh_map(req.map_path);
    if (!m) return m.error();
    opt.map = *m;
  }
  auto im = BvhImporter::create(*clip, opt);
  if (!im) return im.error();
  BvhImporter& imp = *im;
  RigConfig& rig = imp.rig();
  if (!req.subject.empty()) rig.subject = req.subject;

  BvhImportReport rep;
  // The object: both a track and a mesh, or neither.
  std::optional<BvhObjectTrack> track;
  if (req.object_track.empty() != req.object_mesh.empty())
    return Error{"--object-track and --object-mesh go together (give both or neither)", {}, {}, {}};
  if (!req.object_track.empty()) {
    auto t = load_object_track(req.object_track, clip->frame_count);
    if (!t) return t.error();
    track = std::move(*t);
    std::error_code ec;
    if (!fs::is_regular_file(req.object_mesh, ec))
      return Error{"object mesh not found", req.object_mesh, {}, {}};
    const RigConfig def = default_rig();
    ObjectSpec obj;
    rep.mesh_scale_reason = req.mesh_scale ? "given" : "the BVH's scale: the mesh in the track's units";
    obj.name = req.object_name.empty() ? fs::path(req.object_mesh).stem().string() : req.object_name;
    obj.mesh = fs::absolute(req.object_mesh).lexically_normal().string();
    obj.mesh_scale = req.mesh_scale ? *req.mesh_scale : imp.scale();
    if (!(obj.mesh_scale > 0.0)) return Error{"mesh scale must be positive", {}, {}, {}};
    if (def.object && !def.object->sensors.empty()) {
      obj.sensors = def.object->sensors;
    } else {
      obj.sensors = {ObjectSensor{14, {}}, ObjectSensor{15, {}}};
    }
    rig.object = obj;
  }

  std::vector<BvhLabel> labels;
  for (const std::string& spec : req.labels) {
    auto l = parse_bvh_label(spec, clip->frame_count);
    if (!l) return l.error();
    if (!req.options.keep_first && spec.find(':') == std::string::npos) l->first = imp.first_frame();
    labels.push_back(*l);
  }

  SessionMetadata meta;
  meta.subject = rig.subject;
  meta.object = rig.object ? rig.object->name : "";
  meta.sample_rate = 1.0 / clip->frame_time;
  meta.notes = "imported from BVH " + fs::path(req.bvh_path).filename().string();
  meta.extra["bvh.source"] = req.bvh_path;
  meta.extra["bvh.map"] = imp.mapping().name;
  meta.extra["bvh.scale"] = std::to_string(imp.scale());
  meta.extra["bvh.scale_reason"] = imp.scale_reason();
  meta.extra["bvh.up"] = std::string(1, opt.up);
  meta.extra["bvh.floor_units"] = std::to_string(imp.floor());
  meta.extra["bvh.floor_reason"] = imp.floor_reason();
  meta.extra["bvh.first_frame"] = std::to_string(imp.first_frame());
  if (track) meta.extra["bvh.object_track"] = req.object_track;

  rep.map_name = imp.mapping().name;
  rep.scale = imp.scale();
  rep.scale_reason = imp.scale_reason();
  rep.floor = imp.floor();
  rep.height = imp.height();
  rep.first_frame = imp.first_frame();
  rep.object = track.has_value();
  if (track) rep.mesh_scale = rig.object->mesh_scale;

  try {
    SessionWriter w(req.output, meta, rig);
    std::array<Pose, kBoneCount> bones;
    std::vector<Pose> scratch;
    std::vector<SensorSample> batch;
    for (int f = imp.first_frame(); f < clip->frame_count; ++f) {
      batch.clear();
      imp.bone_poses(f, bones, scratch);
      imp.body_samples(f, bones, batch);
      if (track) {
        const auto it = track->poses.find(f);
        for (const ObjectSensor& os : rig.object->sensors) {
          SensorSample s;
          s.sensor_id = os.id;
          s.frame_no = static_cast<uint64_t>(f);
          s.device_time = s.host_time = imp.time_of(f);
          if (it == track->poses.end()) {
            // No track row for this frame: the object sensors read nothing (a dropout).
            s.status = SensorStatus::missing;
            s.quality = 0.0f;
          } else {
            const Pose p = sensor_pose_for(imp.to_world(it->second), os.sensor_in_object);
            s.position = p.position;
            s.orientation = p.orientation;
          }
          batch.push_back(s);
        }
      }
      w.write(batch);
      rep.samples += batch.size();
      ++rep.frames;
    }
    for (const BvhLabel& l : labels) {
      Annotation a;
      a.start = imp.time_of(l.first);
      a.end = imp.time_of(l.last);
      a.label = l.label;
      a.object = meta.object;
      rep.annotations.push_back(w.annotate(a));
    }
    w.close();
  } catch (const BisectorError& e) {
    return e.error();
  }
  return rep;
}

}  // namespace bisector::replay
