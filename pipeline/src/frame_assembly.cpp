// Frame assembly: sensor samples to RigFrames through the rig calibration.
#include <bisector/pipeline/frame_assembly.h>

#include <cmath>

namespace bisector::pipeline {
namespace {

/// Averages unit quaternions (sign-aligned to the first), good for the nearby estimates of
/// one rigid object's orientation from its two sensors.
Eigen::Quaterniond average(const std::vector<Eigen::Quaterniond>& qs) {
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  for (const auto& q : qs) {
    Eigen::Vector4d c = q.coeffs();
    if (c.dot(qs.front().coeffs()) < 0) c = -c;
    acc += c;
  }
  Eigen::Quaterniond q;
  q.coeffs() = acc.normalized();
  return q;
}

}  // namespace

FrameAssembler::FrameAssembler(const RigConfig& rig, const LiveConfig& cfg)
    : rig_(rig), cfg_(cfg), ids_(rig.sensor_ids()) {
  for (uint16_t id : ids_) state_[id] = {};
}

bool FrameAssembler::accept(const SensorSample& s) const {
  if (!s.position.allFinite() || !s.orientation.coeffs().allFinite()) return false;
  if (std::abs(s.orientation.norm() - 1.0) > 1e-2) return false;
  return s.position.cwiseAbs().maxCoeff() <= cfg_.volume_half_extent;
}

void FrameAssembler::push(const SensorSample& s, std::vector<RigFrame>& out) {
  ++stats_.samples;
  if (!state_.count(s.sensor_id)) {
    ++stats_.unknown_sensor;
    return;
  }
  if (current_frame_) {
    if (s.frame_no < *current_frame_ && s.frame_no != 0) {
      ++stats_.late;
      return;
    }
    // A new device frame starts with a new frame number, or (for devices without frame
    // numbers) when a sensor reports a second time.
    if (s.frame_no != *current_frame_ || current_.count(s.sensor_id)) emit(out);
  }
  if (!current_frame_) {
    current_frame_ = s.frame_no;
    current_time_ = s.host_time;
  }
  current_time_ = std::min(current_time_, s.host_time);
  current_[s.sensor_id] = s;
}

void FrameAssembler::finish(std::vector<RigFrame>& out) {
  if (current_frame_) emit(out);
}

void FrameAssembler::emit(std::vector<RigFrame>& out) {
  RigFrame f;
  f.time = current_time_;
  f.frame_no = *current_frame_;

  // The usable reading of sensor `id` this frame, holding its last pose for a few frames;
  // `reported` gets what the sensor said (invalid: a pose this assembler rejected).
  auto reading = [&](uint16_t id, SensorStatus& reported) -> std::optional<Pose> {
    SensorState& st = state_[id];
    auto it = current_.find(id);
    reported = SensorStatus::missing;
    if (it != current_.end()) {
      const SensorSample& s = it->second;
      const bool usable = s.status == SensorStatus::ok || s.status == SensorStatus::distorted;
      reported = s.status;
      if (usable && accept(s)) {
        st.last = {s.position, s.orientation.normalized()};
        st.have = true;
        st.missing_run = 0;
        return st.last;
      }
      if (usable || s.status == SensorStatus::invalid) {
        ++stats_.rejected;
        reported = SensorStatus::invalid;
      }
    }
    if (st.have && st.missing_run < cfg_.hold_frames) {
      ++st.missing_run;
      ++stats_.held;
      return st.last;
    }
    ++st.missing_run;
    return std::nullopt;
  };

  bool all_valid = true;
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& spec = rig_.bones[b];
    f.part_status[b] = SensorStatus::missing;
    if (!spec.sensor) {
      all_valid = false;
      continue;
    }
    if (auto p = reading(*spec.sensor, f.part_status[b])) {
      f.bones[b] = bone_pose_from(*p, spec.sensor_in_bone);
      f.bone_valid[b] = true;
    } else {
      all_valid = false;
    }
  }
  f.part_status[kBoneCount] = SensorStatus::missing;
  if (rig_.object) {
    std::vector<Eigen::Vector3d> ps;
    std::vector<Eigen::Quaterniond> qs;
    SensorStatus& worst = f.part_status[kBoneCount];
    worst = SensorStatus::ok;
    for (const auto& os : rig_.object->sensors) {
      SensorStatus reported = SensorStatus::missing;
      const auto p = reading(os.id, reported);
      worst = worse_status(worst, reported);
      if (p) {
        Pose o = bone_pose_from(*p, os.sensor_in_object);
        ps.push_back(o.position);
        qs.push_back(o.orientation);
      }
    }
    if (!ps.empty()) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (const auto& p : ps) c += p;
      f.object = {c / static_cast<double>(ps.size()), average(qs)};
      f.object_valid = true;
    }
  }
  if (!all_valid || (rig_.object && !f.object_valid)) ++stats_.invalid_frames;
  ++stats_.frames;
  out.push_back(f);
  current_.clear();
  current_frame_.reset();
}

std::vector<RigFrame> assemble_frames(const std::vector<SensorSample>& samples,
                                      const RigConfig& rig, const LiveConfig& cfg) {
  FrameAssembler a(rig, cfg);
  std::vector<RigFrame> out;
  for (const auto& s : samples) a.push(s, out);
  a.finish(out);
  return out;
}

}  // namespace bisector::pipeline
