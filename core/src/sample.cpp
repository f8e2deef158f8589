// Names of bones and statuses.
#include <bisector/sample.h>

namespace bisector {

std::optional<Bone> bone_from_name(std::string_view name) {
  for (int i = 0; i < kBoneCount; ++i)
    if (kBoneNames[i] == name) return static_cast<Bone>(i);
  return std::nullopt;
}

Bone mirror_bone(Bone b) {
  switch (b) {
    case Bone::left_upper_arm: return Bone::right_upper_arm;
    case Bone::left_forearm: return Bone::right_forearm;
    case Bone::left_hand: return Bone::right_hand;
    case Bone::right_upper_arm: return Bone::left_upper_arm;
    case Bone::right_forearm: return Bone::left_forearm;
    case Bone::right_hand: return Bone::left_hand;
    case Bone::left_thigh: return Bone::right_thigh;
    case Bone::left_shin: return Bone::right_shin;
    case Bone::left_foot: return Bone::right_foot;
    case Bone::right_thigh: return Bone::left_thigh;
    case Bone::right_shin: return Bone::left_shin;
    case Bone::right_foot: return Bone::left_foot;
    default: return b;
  }
}

std::string_view status_name(SensorStatus s) {
  switch (s) {
    case SensorStatus::ok: return "ok";
    case SensorStatus::missing: return "missing";
    case SensorStatus::out_of_range: return "out_of_range";
    case SensorStatus::distorted: return "distorted";
    case SensorStatus::invalid: return "invalid";
  }
  return "unknown";
}

SensorStatus worse_status(SensorStatus a, SensorStatus b) {
  auto severity = [](SensorStatus s) {
    switch (s) {
      case SensorStatus::ok: return 0;
      case SensorStatus::distorted: return 1;
      case SensorStatus::out_of_range: return 2;
      case SensorStatus::invalid: return 3;
      case SensorStatus::missing: return 4;
    }
    return 4;
  };
  return severity(b) > severity(a) ? b : a;
}

}  // namespace bisector
