// Synthetic subjects: the default rig scaled to a standing height and build.
#include <bisector/synth/subject.h>

namespace bisector::synth {

RigConfig subject_rig(const SubjectSpec& s, const std::optional<ObjectSpec>& object) {
  RigConfig rig = default_rig();
  const double k = s.height / 1.75;  // the default rig is a 1.75 m subject
  // Per bone: which proportion (torso, upper arm, forearm, thigh, shin; -1 none) and girth
  // group (torso and head, arms, legs).
  auto prop_of = [](Bone b) -> int {
    switch (b) {
      case Bone::torso: return 0;
      case Bone::left_upper_arm: case Bone::right_upper_arm: return 1;
      case Bone::left_forearm: case Bone::right_forearm: return 2;
      case Bone::left_thigh: case Bone::right_thigh: return 3;
      case Bone::left_shin: case Bone::right_shin: return 4;
      default: return -1;
    }
  };
  auto girth_of = [](Bone b) -> int {
    if (b == Bone::torso || b == Bone::head) return 0;
    if (b == Bone::left_thigh || b == Bone::right_thigh || b == Bone::left_shin || b == Bone::right_shin ||
        b == Bone::left_foot || b == Bone::right_foot)
      return 2;
    return 1;
  };
  // The standing height (torso + thigh + shin lengths) is kept.
  const auto& P = s.proportions;
  const double L0 = rig.bone(Bone::torso).length + rig.bone(Bone::left_thigh).length + rig.bone(Bone::left_shin).length;
  const double L1 = P[0] * rig.bone(Bone::torso).length + P[3] * rig.bone(Bone::left_thigh).length +
                    P[4] * rig.bone(Bone::left_shin).length;
  const double keep = L1 > 0 ? L0 / L1 : 1.0;
  for (int i = 0; i < kBoneCount; ++i) {
    BoneSpec& b = rig.bones[i];
    const int pi = prop_of(static_cast<Bone>(i));
    const double lk = k * (pi < 0 ? 1.0 : P[pi] * (pi == 0 || pi >= 3 ? keep : 1.0));
    const double rk = k * s.build * s.girth[girth_of(static_cast<Bone>(i))];
    b.length *= lk;
    b.radius *= rk;
    Eigen::Vector3d& p = b.sensor_in_bone.position;
    p = Eigen::Vector3d(p.x() * rk, p.y() * lk, p.z() * rk);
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

}  // namespace bisector::synth
