// Object plausibility checks: see plausibility.h.
#include <bisector/pipeline/frame_assembly.h>
#include <bisector/pipeline/object_model.h>
#include <bisector/pipeline/plausibility.h>

#include <fmt/format.h>

#include <Eigen/Geometry>

namespace bisector::pipeline {

Result<ObjectPlausibility> check_object_plausibility(const RigConfig& rig,
                                                     const std::vector<SensorSample>& samples) {
  if (!rig.object) return Error{"the session has no object", rig.source, {}, {}};
  const std::string path = resolve_mesh(rig);
  auto mesh = load_mesh(path, rig.object->mesh_scale);
  if (!mesh) return mesh.error();
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh->vertices) box.extend(v);
  ObjectPlausibility out;
  out.size = box.sizes().maxCoeff();
  int inside = 0;
  for (const RigFrame& f : assemble_frames(samples, rig)) {
    if (!f.object_valid || !f.body_valid()) continue;
    ++out.frames;
    if (box.contains(f.object.inverse().apply(f.bone(Bone::torso).position))) ++inside;
  }
  out.body_inside = out.frames > 0 ? static_cast<double>(inside) / out.frames : 0.0;
  const std::string scale = fmt::format("{:g} m per mesh unit", rig.object->mesh_scale);
  if (out.size > kMaxObjectSize)
    out.warnings.push_back(fmt::format(
        "the object is {:.2f} m across at {} (larger than {:g} m): is --mesh-scale right? A mesh "
        "in metres needs --mesh-scale 1",
        out.size, scale, kMaxObjectSize));
  if (out.size < kMinObjectSize)
    out.warnings.push_back(fmt::format("the object is {:.4f} m across at {} (smaller than {:g} m): "
                                       "is --mesh-scale right?",
                                       out.size, scale, kMinObjectSize));
  if (out.body_inside > kMaxInsideFraction)
    out.warnings.push_back(fmt::format(
        "the body's pelvis is inside the object's bounding box in {:.0f}% of {} frames: is the "
        "mesh's scale ({}) or the track's units right?",
        100.0 * out.body_inside, out.frames, scale));
  return out;
}

}  // namespace bisector::pipeline
