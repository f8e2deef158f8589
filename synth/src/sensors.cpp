// Sensor realism: what 16 magnetic six-DoF sensors report for the true bone and object poses:
// mounting offsets, noise, dropout bursts and field-distortion episodes.
#include "sensors.h"

#include "rng.h"

#include <algorithm>

namespace bisector::synth {

std::vector<SensorSample> sense(const std::vector<FrameTruth>& truth, const RigConfig& rig,
                                const SensorRealism& re, uint64_t seed, double rate) {
  struct Channel {
    uint16_t id;
    int bone;  // -1: object
    Pose offset;
    Rng rng;
    int dropout_left = 0, distort_left = 0;
    Eigen::Vector3d bias = Eigen::Vector3d::Zero();
    Pose slip = Pose{};  // true sensor-in-nominal-sensor offset
    Eigen::Vector3d range_axis = Eigen::Vector3d::UnitZ();  // axis of the range-grown orientation error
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
  // Calibration offsets and range-distortion axes: their own streams, so the noise, dropout and
  // distortion draws of each sensor are the ones it had without them.
  for (Channel& c : ch) {
    Rng r(mix_seed(seed, 7000 + c.id));
    const Eigen::Vector3d dp(r.normal(), r.normal(), r.normal()), da(r.normal(), r.normal(), r.normal());
    const Eigen::Vector3d ax(r.normal(), r.normal(), r.normal());
    c.slip.position = dp * re.slip_sigma;
    const Eigen::Vector3d rv = da * (re.slip_angle_sigma_deg * M_PI / 180);
    if (rv.norm() > 1e-12) c.slip.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(rv.norm(), rv.normalized()));
    if (ax.norm() > 1e-12) c.range_axis = ax.normalized();
  }
  Rng jitter(mix_seed(seed, 7999));
  const double dt = 1.0 / rate;
  const double p_drop = re.dropout_rate * dt, p_dist = re.distortion_rate * dt;
  const double ang = re.angle_sigma_deg * M_PI / 180;
  std::vector<SensorSample> out;
  out.reserve(truth.size() * ch.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    const FrameTruth& f = truth[i];
    const double host_jitter = std::clamp(jitter.normal(), -4.0, 4.0) * re.time_jitter;
    for (Channel& c : ch) {
      SensorSample s;
      s.sensor_id = c.id;
      s.frame_no = i;
      s.device_time = f.time;
      s.host_time = f.time + host_jitter;
      const Pose base = c.bone >= 0 ? f.bones[c.bone] : f.object;
      Pose p = sensor_pose_for(base, c.offset * c.slip);
      // Distortion growing with range from the transmitter.
      const Eigen::Vector3d radial = p.position - re.source;
      const double excess = std::max(0.0, radial.norm() - re.distortion_free_radius);
      if (excess > 0) {
        p.position += re.distortion_gain * excess * excess * radial.normalized();
        const double a = re.distortion_angle_gain_deg * excess * excess * M_PI / 180;
        p.orientation = (Eigen::Quaterniond(Eigen::AngleAxisd(a, c.range_axis)) * p.orientation).normalized();
      }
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
      s.position = p.position + np * re.position_sigma;  // p already carries slip and range error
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

}  // namespace bisector::synth
