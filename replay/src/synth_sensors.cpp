// Sensor realism: what 16 magnetic six-DoF sensors report for the true bone and object poses:
// mounting offsets, noise, dropout bursts and field-distortion episodes.
#include "synth_sensors.h"

#include "synth_rng.h"

namespace bisector::replay::synth {

std::vector<SensorSample> sense(const std::vector<FrameTruth>& truth, const RigConfig& rig,
                                const SensorRealism& re, uint64_t seed, double rate) {
  struct Channel {
    uint16_t id;
    int bone;  // -1: object
    Pose offset;
    Rng rng;
    int dropout_left = 0, distort_left = 0;
    Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  };
  std::vector<Channel> ch;
  for (int b = 0; b < kBoneCount; ++b) {
    const BoneSpec& bs = rig.bones[b];
    if (!bs.sensor) continue;
    ch.push_back({*bs.sensor, b, bs.sensor_in_bone, Rng(mix_seed(seed, *bs.sensor + 1))});
  }
  if (rig.object)
    for (const auto& s : rig.object->sensors)
      ch.push_back({s.id, -1, s.sensor_in_object, Rng(mix_seed(seed, s.id + 1))});
  std::sort(ch.begin(), ch.end(), [](const Channel& a, const Channel& b) { return a.id < b.id; });
  const double dt = 1.0 / rate;
  const double p_drop = re.dropout_rate * dt, p_dist = re.distortion_rate * dt;
  const double ang = re.angle_sigma_deg * M_PI / 180;
  std::vector<SensorSample> out;
  out.reserve(truth.size() * ch.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    const FrameTruth& f = truth[i];
    for (Channel& c : ch) {
      SensorSample s;
      s.sensor_id = c.id;
      s.frame_no = i;
      s.device_time = s.host_time = f.time;
      const Pose base = c.bone >= 0 ? f.bones[c.bone] : f.object;
      const Pose p = sensor_pose_for(base, c.offset);
      // Every channel draws the same numbers every frame, so one sensor's events do not
      // shift another's.
      const double u_drop = c.rng.uniform(), u_dist = c.rng.uniform();
      const double len_drop = c.rng.uniform(), len_dist = c.rng.uniform();
      const Eigen::Vector3d np(c.rng.normal(), c.rng.normal(), c.rng.normal());
      const Eigen::Vector3d nr(c.rng.normal(), c.rng.normal(), c.rng.normal());
      const Eigen::Vector3d nb(c.rng.normal(), c.rng.normal(), c.rng.normal());
      if (c.dropout_left == 0 && u_drop < p_drop)
        c.dropout_left = 1 + static_cast<int>(-std::log(1 - len_drop) * re.dropout_frames);
      if (c.distort_left == 0 && u_dist < p_dist) {
        c.distort_left = 1 + static_cast<int>(-std::log(1 - len_dist) * re.distortion_seconds * rate);
        c.bias = nb.normalized() * re.distortion_bias;
      }
      if (c.dropout_left > 0) {
        --c.dropout_left;
        s.status = SensorStatus::missing;
        s.quality = 0.0f;
        out.push_back(s);
        continue;
      }
      s.position = p.position + np * re.position_sigma;
      const Eigen::Vector3d rv = nr * ang;
      const double th = rv.norm();
      const Eigen::Quaterniond dq =
          th > 1e-12 ? Eigen::Quaterniond(Eigen::AngleAxisd(th, rv / th)) : Eigen::Quaterniond::Identity();
      s.orientation = (p.orientation * dq).normalized();
      if (c.distort_left > 0) {
        --c.distort_left;
        s.status = SensorStatus::distorted;
        s.quality = 0.5f;
        s.position += c.bias;
      }
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace bisector::replay::synth
