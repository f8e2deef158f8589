// Synthetic subjects: the default rig scaled to a standing height and build.
#include <bisector/replay/synth_body.h>

namespace bisector::replay::synth {

RigConfig subject_rig(const SubjectSpec& s, const std::optional<ObjectSpec>& object) {
  RigConfig rig = default_rig();
  const double k = s.height / 1.75;  // the default rig is a 1.75 m subject
  for (auto& b : rig.bones) {
    b.length *= k;
    b.radius *= k * s.build;
    Eigen::Vector3d& p = b.sensor_in_bone.position;
    p = Eigen::Vector3d(p.x() * k * s.build, p.y() * k, p.z() * k * s.build);
  }
  rig.skeleton.shoulder_half_width *= k;
  rig.skeleton.shoulder_drop *= k;
  rig.skeleton.hip_half_width *= k;
  rig.height = s.height;
  rig.subject = s.name;
  rig.name = "synth";
  rig.source = "synthetic (bisector synth)";
  rig.object = object;
  return rig;
}

double ankle_height(const RigConfig& rig) { return rig.bone(Bone::left_foot).radius + 0.004; }

double standing_pelvis_height(const RigConfig& rig) {
  return ankle_height(rig) +
         0.995 * (rig.bone(Bone::left_thigh).length + rig.bone(Bone::left_shin).length);
}

}  // namespace bisector::replay::synth
