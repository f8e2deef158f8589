// Calibration on sessions generated in the test: a subject with known (perturbed) sensor
// offsets stands in the known pose, sensors read with noise; the offsets must come back
// within 5 mm and 2 degrees.
#include <bisector/drivers/calibration.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace bisector;
using namespace bisector::drivers;

namespace {

// Moves each sensor along its bone and around it (staying on the skin), turns it, and
// returns the perturbed rig: the subject's true offsets.
RigConfig perturbed(const RigConfig& rig, std::mt19937& rng) {
  std::uniform_real_distribution<double> along(-0.03, 0.03), around(-0.25, 0.25),
      radial(-0.002, 0.002), turn(-0.25, 0.25);
  RigConfig t = rig;
  for (auto& b : t.bones) {
    if (!b.sensor) continue;
    Eigen::Vector3d p = b.sensor_in_bone.position;
    const double ang = std::atan2(p.x(), p.z()) + around(rng);
    const double rad = std::hypot(p.x(), p.z()) + radial(rng);
    p = Eigen::Vector3d(rad * std::sin(ang), p.y() + along(rng), rad * std::cos(ang));
    b.sensor_in_bone.position = p;
    b.sensor_in_bone.orientation =
        (b.sensor_in_bone.orientation * Eigen::AngleAxisd(turn(rng), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(turn(rng), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(turn(rng), Eigen::Vector3d::UnitZ()))
            .normalized();
  }
  return t;
}

// What sensor `id` at `sp` reads in frame `f`: 1 mm of position noise, 0.17 degrees of
// orientation noise; `flip` sends the orientation as -q (the same rotation).
SensorSample reading(uint16_t id, int f, const Pose& sp, bool flip, std::mt19937& rng) {
  std::normal_distribution<double> pn(0.0, 0.001), an(0.0, 0.003);
  SensorSample s;
  s.sensor_id = id;
  s.frame_no = static_cast<uint64_t>(f);
  s.host_time = s.device_time = f / 240.0;
  s.position = sp.position + Eigen::Vector3d(pn(rng), pn(rng), pn(rng));
  s.orientation = (sp.orientation * Eigen::AngleAxisd(an(rng), Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(an(rng), Eigen::Vector3d::UnitY()))
                      .normalized();
  if (flip) s.orientation.coeffs() = -s.orientation.coeffs();
  return s;
}

std::vector<SensorSample> record(const RigConfig& truth, CalibrationPose pose, double heading,
                                 const Eigen::Vector2d& at, std::mt19937& rng,
                                 double seconds = 3.0) {
  const auto bones = known_pose_bones(
      truth, pose, Eigen::Vector3d(at.x(), at.y(), standing_pelvis_height(truth)), heading);
  std::vector<SensorSample> out;
  const int frames = static_cast<int>(seconds * 240);
  for (int f = 0; f < frames; ++f) {
    for (int i = 0; i < kBoneCount; ++i) {
      const auto& spec = truth.bones[i];
      if (!spec.sensor) continue;
      const Pose sp = sensor_pose_for(bones[i], spec.sensor_in_bone);
      out.push_back(reading(*spec.sensor, f, sp, f % 2 == 1, rng));
    }
  }
  return out;
}

void check_recovered(const CalibrationResult& r, const RigConfig& truth, double* worst_mm,
                     double* worst_deg) {
  for (const auto& sc : r.sensors) {
    const Pose& t = truth.bone(sc.bone).sensor_in_bone;
    const double mm = (sc.sensor_in_bone.position - t.position).norm() * 1000;
    const double deg = sc.sensor_in_bone.orientation.angularDistance(t.orientation) * 180 / M_PI;
    *worst_mm = std::max(*worst_mm, mm);
    *worst_deg = std::max(*worst_deg, deg);
    INFO(bone_name(sc.bone) << ": " << mm << " mm, " << deg << " deg");
    CHECK(mm < 5.0);
    CHECK(deg < 2.0);
  }
}

}  // namespace

TEST_CASE("calibration recovers perturbed offsets from an N-pose and a T-pose") {
  const RigConfig nominal = default_rig();
  double worst_mm = 0, worst_deg = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::mt19937 rng(100 + trial);
    const RigConfig truth = perturbed(nominal, rng);
    const auto pose = trial % 2 ? CalibrationPose::t_pose : CalibrationPose::n_pose;
    const double heading = -2.0 + trial * 0.9;
    const auto samples = record(truth, pose, heading, {0.5 * trial - 1.0, 0.8}, rng);
    CalibrationOptions o;
    o.pose = pose;
    auto r = calibrate_rig(samples, nominal, o);
    REQUIRE(r.ok());
    CHECK(std::remainder(r->heading - heading, 2 * M_PI) == Approx(0).margin(0.01));
    CHECK(r->sensors.size() == 14);
    CHECK(r->warnings.empty());
    check_recovered(*r, truth, &worst_mm, &worst_deg);
    // The written rig carries the offsets and reads back the same.
    CHECK(r->rig.bone(Bone::left_shin).sensor_in_bone.position ==
          r->sensors[static_cast<int>(Bone::left_shin)].sensor_in_bone.position);
  }
  WARN("worst recovered offset error: " << worst_mm << " mm, " << worst_deg << " degrees");
}

TEST_CASE("calibration can fit the limb lengths the sensors imply") {
  const RigConfig nominal = default_rig();
  std::mt19937 rng(7);
  RigConfig truth = nominal;  // offsets as nominal, a taller subject with longer shins
  truth.bone(Bone::left_shin).length += 0.03;
  truth.bone(Bone::right_shin).length += 0.03;
  truth.bone(Bone::torso).length -= 0.02;
  const auto samples = record(truth, CalibrationPose::n_pose, 0.3, {0, 0}, rng, 1.0);
  CalibrationOptions o;
  o.fit_lengths = true;
  o.length_prior_weight = 0.01;
  auto r = calibrate_rig(samples, nominal, o);
  REQUIRE(r.ok());
  CHECK(r->rig.bone(Bone::left_shin).length ==
        Approx(truth.bone(Bone::left_shin).length).margin(0.005));
  CHECK(r->rig.bone(Bone::torso).length == Approx(truth.bone(Bone::torso).length).margin(0.005));
}

TEST_CASE("calibration names the sensor that has no data, and warns about motion") {
  const RigConfig nominal = default_rig();
  std::mt19937 rng(3);
  auto samples = record(nominal, CalibrationPose::n_pose, 0.0, {0, 0}, rng, 0.5);
  std::vector<SensorSample> without;
  for (const auto& s : samples)
    if (s.sensor_id != 9) without.push_back(s);
  auto r = calibrate_rig(without, nominal, {});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().to_string().find("sensor 9 (left_shin)") != std::string::npos);
  for (auto& s : samples)
    if (s.sensor_id == 4) s.position.x() += 0.1 * std::sin(s.host_time * 20);
  auto moved = calibrate_rig(samples, nominal, {});
  REQUIRE(moved.ok());
  REQUIRE(moved->warnings.size() == 1);
  CHECK(moved->warnings[0].find("sensor 4") != std::string::npos);
}

namespace {

// The object resting at `object_pose` with sensors at `truth`'s (perturbed) offsets, read with
// the same noise as the body sensors.
std::vector<SensorSample> record_object(const RigConfig& truth, const Pose& object_pose,
                                        std::mt19937& rng, double seconds = 3.0) {
  std::vector<SensorSample> out;
  for (int f = 0; f < static_cast<int>(seconds * 240); ++f)
    for (const auto& os : truth.object->sensors)
      out.push_back(reading(os.id, f, object_pose * os.sensor_in_object, f % 3 == 0, rng));
  return out;
}

RigConfig perturbed_object(const RigConfig& rig, std::mt19937& rng) {
  std::uniform_real_distribution<double> shift(-0.05, 0.05), turn(-0.6, 0.6);
  RigConfig t = rig;
  for (auto& os : t.object->sensors) {
    os.sensor_in_object.position += Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
    os.sensor_in_object.orientation =
        (os.sensor_in_object.orientation *
         Eigen::AngleAxisd(turn(rng), Eigen::Vector3d(1, 2, 3).normalized()))
            .normalized();
  }
  return t;
}

}  // namespace

TEST_CASE("calibration recovers the object sensors' offsets from the object at a known pose") {
  const RigConfig nominal = default_rig();
  REQUIRE(nominal.object);
  REQUIRE(nominal.object->sensors.size() == 2);
  double worst_mm = 0, worst_deg = 0;
  for (int trial = 0; trial < 4; ++trial) {
    std::mt19937 rng(500 + trial);
    RigConfig truth = perturbed(nominal, rng);
    truth.object = perturbed_object(nominal, rng).object;
    // The subject stands in the N-pose while the box rests on its floor mark beside them.
    const Pose box = object_rest_pose({0.6 - 0.3 * trial, 1.2, 0.0}, -1.5 + 1.1 * trial);
    auto samples = record(truth, CalibrationPose::n_pose, 0.4 * trial, {0, 0}, rng);
    const auto obj = record_object(truth, box, rng);
    samples.insert(samples.end(), obj.begin(), obj.end());
    CalibrationOptions o;
    o.object_pose = box;
    auto r = calibrate_rig(samples, nominal, o);
    REQUIRE(r.ok());
    CHECK(r->sensors.size() == 14);
    REQUIRE(r->object_sensors.size() == 2);
    check_recovered(*r, truth, &worst_mm, &worst_deg);
    for (size_t k = 0; k < 2; ++k) {
      const auto& got = r->object_sensors[k];
      const auto& want = truth.object->sensors[k];
      REQUIRE(got.sensor == want.id);
      const double mm =
          (got.sensor_in_object.position - want.sensor_in_object.position).norm() * 1e3;
      const double deg =
          got.sensor_in_object.orientation.angularDistance(want.sensor_in_object.orientation) *
          180 / M_PI;
      INFO("object sensor " << got.sensor << ": " << mm << " mm, " << deg << " deg");
      CHECK(mm < 5.0);
      CHECK(deg < 2.0);
      worst_mm = std::max(worst_mm, mm);
      worst_deg = std::max(worst_deg, deg);
      // Written into the rig, and what the rig reads back from TOML.
      const ObjectSensor* in_rig = r->rig.object_sensor(want.id);
      REQUIRE(in_rig != nullptr);
      CHECK(in_rig->sensor_in_object.position == got.sensor_in_object.position);
      auto back = parse_rig(rig_to_toml(r->rig), "calibrated", "");
      REQUIRE(back.ok());
      CHECK(
          (back->object_sensor(want.id)->sensor_in_object.position - got.sensor_in_object.position)
              .norm() < 1e-6);
    }
    // Without the object's pose the object sensors keep the input rig's offsets.
    auto plain = calibrate_rig(samples, nominal, {});
    REQUIRE(plain.ok());
    CHECK(plain->object_sensors.empty());
    CHECK(plain->rig.object_sensor(14)->sensor_in_object.position ==
          nominal.object_sensor(14)->sensor_in_object.position);
  }
  WARN("worst recovered offset error with the object: " << worst_mm << " mm, " << worst_deg
                                                        << " degrees");
}

TEST_CASE("object-only calibration needs no subject, and names a missing object sensor") {
  const RigConfig nominal = default_rig();
  std::mt19937 rng(11);
  RigConfig truth = nominal;
  truth.object = perturbed_object(nominal, rng).object;
  const Pose table = object_rest_pose({-0.4, 0.9, 0.72}, 0.5);  // on a table top
  auto samples = record_object(truth, table, rng, 1.0);
  CalibrationOptions o;
  o.object_pose = table;
  o.object_only = true;
  auto r = calibrate_rig(samples, nominal, o);
  REQUIRE(r.ok());
  CHECK(r->sensors.empty());
  REQUIRE(r->object_sensors.size() == 2);
  CHECK((r->object_sensors[1].sensor_in_object.position -
         truth.object->sensors[1].sensor_in_object.position)
            .norm() < 0.005);
  // The body sensors' offsets are left as they were.
  CHECK(r->rig.bone(Bone::head).sensor_in_bone.position ==
        nominal.bone(Bone::head).sensor_in_bone.position);

  std::vector<SensorSample> without;
  for (const auto& s : samples)
    if (s.sensor_id != 15) without.push_back(s);
  auto missing = calibrate_rig(without, nominal, o);
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().to_string().find("sensor 15 (object box)") != std::string::npos);
  CalibrationOptions no_pose;
  no_pose.object_only = true;
  CHECK_FALSE(calibrate_rig(samples, nominal, no_pose).ok());
  RigConfig no_object = nominal;
  no_object.object.reset();
  auto none = calibrate_rig(samples, no_object, o);
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().to_string().find("no object sensors") != std::string::npos);
}
