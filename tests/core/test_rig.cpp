// The rig config: the bundled default loads, round-trips, and every kind of mistake is named.
#include <bisector/rig.h>

#include <catch2/catch.hpp>

using namespace bisector;

namespace {
std::string default_text() { return rig_to_toml(default_rig()); }

std::string replace(std::string s, const std::string& from, const std::string& to) {
  auto pos = s.find(from);
  REQUIRE(pos != std::string::npos);
  return s.replace(pos, from.size(), to);
}
}  // namespace

TEST_CASE("default rig loads with 16 sensors and positive sizes") {
  RigConfig rig = default_rig();
  REQUIRE(rig.sensor_ids().size() == 16);
  for (const auto& b : rig.bones) {
    CHECK(b.length > 0.05);
    CHECK(b.radius > 0.01);
    CHECK(b.sensor.has_value());
  }
  REQUIRE(rig.object);
  CHECK(rig.object->sensors.size() == 2);
  CHECK(rig.bone_for_sensor(2) == Bone::left_upper_arm);
  CHECK(rig.object_sensor(15) != nullptr);
  CHECK(rig.object_sensor(3) == nullptr);
}

TEST_CASE("rig_to_toml round-trips exactly") {
  RigConfig a = default_rig();
  a.bone(Bone::left_hand).sensor_in_bone.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  auto b = parse_rig(rig_to_toml(a), "roundtrip", ".");
  REQUIRE(b.ok());
  for (int i = 0; i < kBoneCount; ++i) {
    CHECK(a.bones[i].length == b->bones[i].length);
    CHECK(a.bones[i].radius == b->bones[i].radius);
    CHECK(a.bones[i].sensor == b->bones[i].sensor);
    CHECK(a.bones[i].sensor_in_bone.position == b->bones[i].sensor_in_bone.position);
    CHECK(a.bones[i].sensor_in_bone.orientation.coeffs() ==
          b->bones[i].sensor_in_bone.orientation.coeffs());
  }
  CHECK(b->object->name == a.object->name);
}

TEST_CASE("units scale every length") {
  std::string t = replace(default_text(), "units = \"m\"", "units = \"cm\"");
  auto r = parse_rig(t, "cm.toml", ".");
  REQUIRE(r.ok());
  CHECK(r->bone(Bone::torso).length == Approx(default_rig().bone(Bone::torso).length * 0.01));
}

TEST_CASE("rig errors name the file and the key") {
  const std::string base = default_text();
  struct Case {
    std::string text;
    std::string expect;
  };
  std::vector<Case> cases = {
      {replace(base, "[bones.head]", "[bones.nose]"), "bones.nose"},
      {replace(base, "sensor = 1\n", "sensor = 0\n"), "duplicate sensor id 0"},
      {replace(base, "radius = 0.14999999999999999\n", ""), "bones.torso.radius"},
      {replace(base, "sensor_orientation = [1.0, 0.0, 0.0, 0.0]", "sensor_orientation = [1.0, 0.5, 0.0, 0.0]"),
       "not unit length"},
      {replace(base, "units = \"m\"", "units = \"furlong\""), "rig.units"},
      {replace(base, "[skeleton]", "[skeleton]\nshoulder_widht = 1.0"), "skeleton.shoulder_widht"},
      {base + "\n[extra]\n", "key 'extra'"},
      {"[rig\n", "rig.toml"},
  };
  for (const auto& c : cases) {
    auto r = parse_rig(c.text, "rig.toml", ".");
    REQUIRE_FALSE(r.ok());
    INFO(r.error().to_string());
    CHECK(r.error().to_string().find(c.expect) != std::string::npos);
    CHECK(r.error().where == "rig.toml");
  }
}

TEST_CASE("a missing bone is named") {
  std::string t = default_text();
  auto a = t.find("[bones.left_shin]");
  auto b = t.find("[bones.left_foot]");
  t.erase(a, b - a);
  auto r = parse_rig(t, "x.toml", ".");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message.find("bones.left_shin") != std::string::npos);
}

TEST_CASE("load_rig names a file it cannot open") {
  auto r = load_rig("/nonexistent/rig.toml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().to_string().find("/nonexistent/rig.toml") != std::string::npos);
}
