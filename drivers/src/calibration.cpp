// Known-pose calibration (see calibration.h). Bone origins are linear in the pelvis position
// and the bone lengths for fixed bone orientations, so the position fit is linear least
// squares; its Jacobian is taken by unit steps, exact for a linear map.
#include <bisector/drivers/calibration.h>

#include <Eigen/Dense>

#include <cmath>
#include <map>

namespace bisector::drivers {

namespace {

bool is_left(Bone b) {
  switch (b) {
    case Bone::left_upper_arm:
    case Bone::left_forearm:
    case Bone::left_hand:
    case Bone::left_thigh:
    case Bone::left_shin:
    case Bone::left_foot:
      return true;
    default:
      return false;
  }
}
bool is_arm(Bone b) {
  switch (b) {
    case Bone::left_upper_arm:
    case Bone::left_forearm:
    case Bone::left_hand:
    case Bone::right_upper_arm:
    case Bone::right_forearm:
    case Bone::right_hand:
      return true;
    default:
      return false;
  }
}

Eigen::Quaterniond frame(const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                         const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = z;
  return Eigen::Quaterniond(m).normalized();
}

// Bone world poses with lengths `len` (the rig's, or trial ones in the fit).
std::array<Pose, kBoneCount> place(const RigConfig& rig, const std::array<double, kBoneCount>& len,
                                   CalibrationPose pose, const Eigen::Vector3d& pelvis,
                                   double heading) {
  const Eigen::Matrix3d rz =
      Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d up(0, 0, 1), fwd = rz * Eigen::Vector3d(0, 1, 0),
                                     left = rz * Eigen::Vector3d(-1, 0, 0);
  const Eigen::Vector3d right = -left, down = -up;
  const auto L = [&](Bone b) { return len[static_cast<int>(b)]; };
  std::array<Pose, kBoneCount> out{};
  auto set = [&](Bone b, const Eigen::Vector3d& origin, const Eigen::Quaterniond& q) {
    out[static_cast<int>(b)] = Pose{origin, q};
  };
  const Eigen::Quaterniond trunk = frame(left, up, fwd);
  const Eigen::Quaterniond hanging = frame(right, down, fwd);
  const Eigen::Quaterniond foot = frame(right, fwd, up);
  set(Bone::torso, pelvis, trunk);
  const Eigen::Vector3d neck = pelvis + L(Bone::torso) * up;
  set(Bone::head, neck, trunk);
  const SkeletonSpec& sk = rig.skeleton;
  for (int side = 0; side < 2; ++side) {
    const bool l = side == 0;
    const Eigen::Vector3d lat = l ? left : right;
    const Bone ua = l ? Bone::left_upper_arm : Bone::right_upper_arm;
    const Bone fa = l ? Bone::left_forearm : Bone::right_forearm;
    const Bone ha = l ? Bone::left_hand : Bone::right_hand;
    Eigen::Vector3d dir = down;
    Eigen::Quaterniond q = hanging;
    if (pose == CalibrationPose::t_pose) {
      dir = lat;
      q = l ? frame(down, left, fwd) : frame(up, right, fwd);
    }
    const Eigen::Vector3d shoulder = neck + sk.shoulder_half_width * lat - sk.shoulder_drop * up;
    set(ua, shoulder, q);
    set(fa, shoulder + L(ua) * dir, q);
    set(ha, shoulder + (L(ua) + L(fa)) * dir, q);
    const Bone th = l ? Bone::left_thigh : Bone::right_thigh;
    const Bone sh = l ? Bone::left_shin : Bone::right_shin;
    const Bone ft = l ? Bone::left_foot : Bone::right_foot;
    const Eigen::Vector3d hip = pelvis + sk.hip_half_width * lat;
    set(th, hip, hanging);
    set(sh, hip + L(th) * down, hanging);
    set(ft, hip + (L(th) + L(sh)) * down, foot);
  }
  return out;
}

std::array<double, kBoneCount> rig_lengths(const RigConfig& rig) {
  std::array<double, kBoneCount> l{};
  for (int i = 0; i < kBoneCount; ++i) l[i] = rig.bones[i].length;
  return l;
}

}  // namespace

std::array<Pose, kBoneCount> known_pose_bones(const RigConfig& rig, CalibrationPose pose,
                                              const Eigen::Vector3d& pelvis, double heading) {
  return place(rig, rig_lengths(rig), pose, pelvis, heading);
}

double standing_pelvis_height(const RigConfig& rig) {
  return rig.bone(Bone::left_foot).radius + rig.bone(Bone::left_thigh).length +
         rig.bone(Bone::left_shin).length;
}

Pose object_rest_pose(const Eigen::Vector3d& at, double yaw) {
  return Pose{at, Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()))};
}

namespace {

// The readings of one sensor while it is held still.
struct Acc {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector4d qsum = Eigen::Vector4d::Zero();
  std::vector<Eigen::Vector3d> pos;
  std::optional<Eigen::Quaterniond> ref;
};

std::map<uint16_t, Acc> accumulate(const std::vector<SensorSample>& samples) {
  std::map<uint16_t, Acc> acc;
  for (const auto& s : samples) {
    if (s.status != SensorStatus::ok || !s.position.allFinite()) continue;
    Acc& a = acc[s.sensor_id];
    Eigen::Quaterniond q = s.orientation.normalized();
    if (!a.ref) a.ref = q;
    if (a.ref->dot(q) < 0) q.coeffs() = -q.coeffs();  // q and -q are the same rotation
    a.qsum += q.coeffs();
    a.sum += s.position;
    a.pos.push_back(s.position);
  }
  return acc;
}

struct Mean {
  Pose pose;
  size_t n = 0;
  double spread = 0.0;
};

// The mean reading of sensor `id` (`name` in messages); an error if it has too few samples,
// a warning in `warnings` if it moved.
Result<Mean> mean_reading(const std::map<uint16_t, Acc>& acc, uint16_t id, const std::string& name,
                          const CalibrationOptions& opts, std::vector<std::string>& warnings) {
  auto it = acc.find(id);
  const size_t n = it == acc.end() ? 0 : it->second.pos.size();
  if (n == 0 || n < opts.min_samples)
    return Error{"only " + std::to_string(n) + " good samples (need " +
                     std::to_string(opts.min_samples) + "): is it connected and in range?",
                 name,
                 {},
                 {}};
  const Acc& a = it->second;
  Mean m;
  m.n = n;
  m.pose.position = a.sum / static_cast<double>(n);
  Eigen::Quaterniond q;
  q.coeffs() = a.qsum;
  m.pose.orientation = q.normalized();
  double ss = 0;
  for (const auto& p : a.pos) ss += (p - m.pose.position).squaredNorm();
  m.spread = std::sqrt(ss / static_cast<double>(n));
  if (m.spread > opts.max_spread)
    warnings.push_back(name + " moved during calibration (RMS " +
                       std::to_string(m.spread * 1000).substr(0, 5) + " mm): hold still");
  return m;
}

// Object sensors: object-from-sensor = (world-from-object)^-1 * world-from-sensor.
Status calibrate_object(const std::map<uint16_t, Acc>& acc, const Pose& object_pose,
                        const CalibrationOptions& opts, CalibrationResult& res) {
  if (!res.rig.object || res.rig.object->sensors.empty())
    return Error{
        "the rig has no object sensors to calibrate ([[object.sensors]])", res.rig.source, {}, {}};
  const Pose world_to_object = object_pose.inverse();
  for (auto& os : res.rig.object->sensors) {
    const std::string name =
        "sensor " + std::to_string(os.id) + " (object " + res.rig.object->name + ")";
    auto m = mean_reading(acc, os.id, name, opts, res.warnings);
    if (!m) return m.error();
    os.sensor_in_object = world_to_object * m->pose;
    os.sensor_in_object.orientation.normalize();
    res.object_sensors.push_back({os.id, os.sensor_in_object, m->n, m->spread});
  }
  return {};
}

}  // namespace

Result<CalibrationResult> calibrate_rig(const std::vector<SensorSample>& samples,
                                        const RigConfig& rig, const CalibrationOptions& opts) {
  CalibrationResult res;
  res.rig = rig;
  // 1. The mean reading of every sensor.
  const std::map<uint16_t, Acc> acc = accumulate(samples);
  if (opts.object_pose) {
    if (Status s = calibrate_object(acc, *opts.object_pose, opts, res); !s) return s.error();
  } else if (opts.object_only) {
    return Error{"object-only calibration needs the object's rest pose", rig.source, {}, {}};
  }
  if (opts.object_only) return res;
  struct BoneMean {
    Bone bone;
    uint16_t id;
    Pose pose;
    size_t n;
    double spread;
  };
  std::vector<BoneMean> means;
  for (int i = 0; i < kBoneCount; ++i) {
    const auto& spec = rig.bones[i];
    if (!spec.sensor) continue;
    const std::string name =
        "sensor " + std::to_string(*spec.sensor) + " (" + std::string(kBoneNames[i]) + ")";
    auto m = mean_reading(acc, *spec.sensor, name, opts, res.warnings);
    if (!m) return m.error();
    means.push_back(BoneMean{static_cast<Bone>(i), *spec.sensor, m->pose, m->n, m->spread});
  }
  // 2. Heading: the subject's left is where the left-side sensors are.
  Eigen::Vector3d lsum = Eigen::Vector3d::Zero(), rsum = Eigen::Vector3d::Zero();
  int nl = 0, nr = 0;
  for (const auto& m : means) {
    if (m.bone == Bone::head || m.bone == Bone::torso) continue;
    if (is_left(m.bone))
      lsum += m.pose.position, ++nl;
    else
      rsum += m.pose.position, ++nr;
  }
  if (nl == 0 || nr == 0)
    return Error{"calibration needs sensors on both sides of the body to find the heading",
                 rig.source,
                 {},
                 {}};
  Eigen::Vector3d left = lsum / nl - rsum / nr;
  left.z() = 0;
  if (left.norm() < 0.05)
    return Error{"left and right sensors are not apart sideways: is the subject in the pose?",
                 rig.source,
                 {},
                 {}};
  left.normalize();
  res.heading = std::atan2(-left.y(), -left.x());

  // 3. Positions: pelvis (and optionally lengths) by linear least squares.
  const std::array<double, kBoneCount> len0 = rig_lengths(rig);
  const std::vector<Bone> fit_bones = {
      Bone::torso,        Bone::left_upper_arm, Bone::right_upper_arm,
      Bone::left_forearm, Bone::right_forearm,  Bone::left_thigh,
      Bone::right_thigh,  Bone::left_shin,      Bone::right_shin};
  const int nlen = opts.fit_lengths ? static_cast<int>(fit_bones.size()) : 0;
  const int nx = 3 + nlen;
  double heading = res.heading;  // refined below with the pelvis
  auto origins = [&](const Eigen::VectorXd& x) {
    std::array<double, kBoneCount> len = len0;
    for (int j = 0; j < nlen; ++j) len[static_cast<int>(fit_bones[j])] = x[3 + j];
    return place(rig, len, opts.pose, x.head<3>(), heading);
  };
  Eigen::VectorXd x0(nx);
  x0.head<3>().setZero();
  for (int j = 0; j < nlen; ++j) x0[3 + j] = len0[static_cast<int>(fit_bones[j])];
  const auto base = origins(Eigen::VectorXd::Zero(nx));
  std::vector<std::array<Pose, kBoneCount>> unit(nx);
  for (int k = 0; k < nx; ++k) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(nx);
    e[k] = 1.0;
    unit[k] = origins(e);
  }
  // Rows: for each sensor, o_b(x) = s_b - R_b t_nominal_b (3 rows); the floor (both ankles at
  // the foot radius, weighted strongly); the length prior.
  const int rows = 3 * static_cast<int>(means.size()) + 2 + nlen;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, nx);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  int r = 0;
  const Pose& any = base[0];
  (void)any;
  for (const auto& m : means) {
    const int bi = static_cast<int>(m.bone);
    const Eigen::Vector3d target =
        m.pose.position - base[bi].orientation * rig.bones[bi].sensor_in_bone.position;
    for (int k = 0; k < nx; ++k) A.block(r, k, 3, 1) = unit[k][bi].position - base[bi].position;
    b.segment(r, 3) = target - base[bi].position;
    r += 3;
  }
  const double floor_w = 100.0;
  for (Bone f : {Bone::left_foot, Bone::right_foot}) {
    const int fi = static_cast<int>(f);
    for (int k = 0; k < nx; ++k)
      A(r, k) = floor_w * (unit[k][fi].position.z() - base[fi].position.z());
    b[r] = floor_w * (rig.bones[fi].radius - base[fi].position.z());
    ++r;
  }
  for (int j = 0; j < nlen; ++j) {
    A(r, 3 + j) = opts.length_prior_weight;
    b[r] = opts.length_prior_weight * x0[3 + j];
    ++r;
  }
  Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  // 3b. Refine the pelvis with the surface constraint: a sensor is strapped on the skin, at
  // the bone's radius from its axis, wherever along and around the bone it sits. That pins
  // the pelvis where the input offsets only suggest it (Gauss-Newton, numeric Jacobian).
  const double w_surface = 1.0, w_prior = 0.3, w_floor = 100.0;
  auto residuals = [&](const Eigen::VectorXd& xx) {
    const auto bb = origins(xx);
    Eigen::VectorXd res_v(4 * static_cast<int>(means.size()) + 2);
    int k = 0;
    for (const auto& m : means) {
      const int bi = static_cast<int>(m.bone);
      const Eigen::Vector3d local =
          bb[bi].orientation.conjugate() * (m.pose.position - bb[bi].position);
      res_v[k++] = w_surface * (std::hypot(local.x(), local.z()) - rig.bones[bi].radius);
      res_v.segment(k, 3) = w_prior * (local - rig.bones[bi].sensor_in_bone.position);
      k += 3;
    }
    for (Bone f : {Bone::left_foot, Bone::right_foot})
      res_v[k++] =
          w_floor * (bb[static_cast<int>(f)].position.z() - rig.bones[static_cast<int>(f)].radius);
    return res_v;
  };
  // Parameters: pelvis x, y, z and the heading (the left-right estimate is off by the
  // sensors' fore-aft placement, which matters at the end of the arms).
  for (int it = 0; it < 20; ++it) {
    const Eigen::VectorXd r0 = residuals(x);
    Eigen::MatrixXd J(r0.size(), 4);
    for (int k = 0; k < 4; ++k) {
      Eigen::VectorXd xp = x;
      const double h0 = heading;
      if (k < 3)
        xp[k] += 1e-6;
      else
        heading += 1e-6;
      J.col(k) = (residuals(xp) - r0) / 1e-6;
      heading = h0;
    }
    const Eigen::Vector4d step = J.colPivHouseholderQr().solve(-r0);
    x.head<3>() += step.head<3>();
    heading += step[3];
    if (step.norm() < 1e-8) break;
  }
  res.heading = std::remainder(heading, 2 * M_PI);
  res.pelvis = x.head<3>();
  const auto bones = origins(x);
  if (opts.fit_lengths)
    for (int j = 0; j < nlen; ++j) res.rig.bones[static_cast<int>(fit_bones[j])].length = x[3 + j];

  // 4. Offsets: bone-from-sensor = bone^-1 * sensor.
  for (const auto& m : means) {
    const int bi = static_cast<int>(m.bone);
    const Pose off = bones[bi].inverse() * m.pose;
    res.rig.bones[bi].sensor_in_bone = off;
    res.sensors.push_back(SensorCalibration{m.id, m.bone, off, m.n, m.spread});
  }
  (void)is_arm;
  return res;
}

}  // namespace bisector::drivers
