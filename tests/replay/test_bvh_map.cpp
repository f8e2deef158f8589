// BVH mapping tables (built-in == config/bvh/*.toml, --map parsing, errors naming joints),
// --label and --object-track parsing, and the whole import into a session file.
#include <bisector/replay/bvh_import.h>
#include <bisector/replay/session.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::replay;

namespace {

std::string cmu(const std::string& file) {
  return std::string(BISECTOR_SHARED_DATA) + "/cmu/" + file;
}
bool have_cmu() { return std::filesystem::exists(cmu("INDEX.tsv")); }
#define REQUIRE_CMU()                                                                \
  if (!have_cmu()) {                                                                 \
    WARN("SKIPPED: CMU data not found at " << cmu("") << " (BISECTOR_SHARED_DATA)"); \
    return;                                                                          \
  }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string tmp(const std::string& name) {
  std::filesystem::create_directories(BISECTOR_TEST_TMP);
  return std::string(BISECTOR_TEST_TMP) + "/bvh_map_" + name;
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

TEST_CASE("built-in mappings equal config/bvh/*.toml") {
  REQUIRE(builtin_bvh_maps().size() == 2);
  for (const BvhMapping& b : builtin_bvh_maps()) {
    INFO(b.name);
    auto f = load_bvh_map(config_dir() + "/bvh/" + b.name + ".toml");
    INFO((f.ok() ? "" : f.error().to_string()));
    REQUIRE(f.ok());
    CHECK(f->same_table(b));
  }
}

TEST_CASE("mapping TOML errors name the key and line") {
  auto base = read_text(config_dir() + "/bvh/cmu-motionbuilder.toml");
  REQUIRE_FALSE(base.empty());
  SECTION("unknown bone") {
    auto r = parse_bvh_map(base + "\n[bones.tail]\nproximal = \"a\"\ndistal = \"b\"\n", "m.toml");
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("bones.tail") != std::string::npos);
    CHECK(r.error().line.has_value());
  }
  SECTION("missing bone") {
    const size_t p = base.find("[bones.left_foot]");
    const size_t e = base.find("[bones", p + 1);
    auto r = parse_bvh_map(base.substr(0, p) + base.substr(e), "m.toml");
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("bones.left_foot") != std::string::npos);
  }
  SECTION("typo in a key") {
    std::string t = base;
    t.replace(t.find("aim = true"), 10, "aims = true");
    auto r = parse_bvh_map(t, "m.toml");
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("bones.head.aims") != std::string::npos);
    CHECK(r.error().where == "m.toml");
  }
  SECTION("bad anterior axis and syntax error") {
    std::string t = base;
    t.replace(t.find("anterior = \"+z\""), 15, "anterior = \"up\"");
    CHECK_FALSE(parse_bvh_map(t, "m.toml").ok());
    auto r = parse_bvh_map("name = \n", "m.toml");
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().line == 1u);
  }
}

TEST_CASE("mapping errors name the missing joint") {
  REQUIRE_CMU();
  std::string text = read_text(cmu("141_09.bvh"));
  SECTION("auto-detected map") {
    for (size_t p; (p = text.find("LeftHandIndex1")) != std::string::npos;)
      text.replace(p, 14, "LeftIndex");
    auto clip = parse_bvh(text, "renamed.bvh");
    REQUIRE(clip.ok());
    auto im = BvhImporter::create(*clip, {});
    REQUIRE_FALSE(im.ok());
    INFO(im.error().to_string());
    CHECK(im.error().where == "renamed.bvh");
    CHECK(im.error().message.find("'LeftHandIndex1.end'") != std::string::npos);
    CHECK(im.error().message.find("left_hand") != std::string::npos);
  }
  SECTION("no convention matches") {
    for (size_t p; (p = text.find("LeftUpLeg")) != std::string::npos;) text.replace(p, 9, "LThigh");
    auto clip = parse_bvh(text, "odd.bvh");
    REQUIRE(clip.ok());
    auto im = BvhImporter::create(*clip, {});
    REQUIRE_FALSE(im.ok());
    CHECK(im.error().message.find("LeftUpLeg") != std::string::npos);
    CHECK(im.error().message.find("--map") != std::string::npos);
  }
  SECTION("explicit map of the other convention") {
    auto clip = parse_bvh(text, "141_09.bvh");
    REQUIRE(clip.ok());
    BvhImportOptions o;
    o.map = builtin_bvh_maps()[1];  // 3ds Max names
    auto im = BvhImporter::create(*clip, o);
    REQUIRE_FALSE(im.ok());
    CHECK(im.error().message.find("'Chest2'") != std::string::npos);
    CHECK(im.error().message.find("cmu-3dsmax") != std::string::npos);
  }
}

TEST_CASE("label option parsing") {
  auto whole = parse_bvh_label("pick_up", 100);
  REQUIRE(whole.ok());
  CHECK(whole->label == "pick_up");
  CHECK(whole->first == 0);
  CHECK(whole->last == 99);
  auto part = parse_bvh_label("other:wave:10-20", 100);
  REQUIRE(part.ok());
  CHECK(part->label == "other:wave");
  CHECK(part->first == 10);
  CHECK(part->last == 20);
  CHECK_FALSE(parse_bvh_label("hold:20-10", 100).ok());
  CHECK_FALSE(parse_bvh_label("hold:0-100", 100).ok());
  CHECK_FALSE(parse_bvh_label("hold:a-b", 100).ok());
  CHECK_FALSE(parse_bvh_label(":1-2", 100).ok());
}

TEST_CASE("object track CSV: parsed, errors name the line") {
  const std::string head = "frame,x,y,z,qw,qx,qy,qz\n";
  auto ok = parse_object_track(head + "0,1,2,3,1,0,0,0\n\n2, 1, 2, 3, 0, 1, 0, 0\r\n", "t.csv", 5);
  REQUIRE(ok.ok());
  CHECK(ok->poses.size() == 2);
  CHECK(ok->poses.at(2).orientation.x() == 1.0);
  auto line_of = [&](const std::string& body) {
    auto r = parse_object_track(head + body, "t.csv", 5);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().where == "t.csv");
    return r.error().line.value_or(0);
  };
  CHECK(line_of("0,1,2,3,1,0,0,0\n1,1,2,3,1,0,0\n") == 3);    // 7 fields
  CHECK(line_of("0,1,2,3,1,0,0,0\n1,1,y,3,1,0,0,0\n") == 3);  // not a number
  CHECK(line_of("9,1,2,3,1,0,0,0\n") == 2);                   // frame out of range
  CHECK(line_of("0,1,2,3,1,0,0,0\n0,1,2,3,1,0,0,0\n") == 3);  // duplicate
  CHECK(line_of("0,1,2,3,2,0,0,0\n") == 2);                   // not unit
  auto hdr = parse_object_track("frame,x,y,z\n", "t.csv", 5);
  REQUIRE_FALSE(hdr.ok());
  CHECK(hdr.error().line == 1u);
}

TEST_CASE("import_bvh_session writes a readable session with object and label") {
  REQUIRE_CMU();
  auto clip = load_bvh(cmu("115_02.bvh"));
  REQUIRE(clip.ok());
  // An object held 0.4 m in front of the hips (file units, Y up), turning slowly.
  std::string csv = "frame,x,y,z,qw,qx,qy,qz\n";
  for (int f = 0; f < clip->frame_count; f += 2) {
    const auto v = clip->frame(f);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.01 * f, Eigen::Vector3d::UnitY()));
    csv += std::to_string(f) + "," + std::to_string(v[0]) + "," + std::to_string(v[1]) + "," +
           std::to_string(v[2] + 7.0) + "," + std::to_string(q.w()) + "," + std::to_string(q.x()) +
           "," + std::to_string(q.y()) + "," + std::to_string(q.z()) + "\n";
  }
  write_text(tmp("track.csv"), csv);
  write_text(tmp("box.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  BvhImportRequest req;
  req.bvh_path = cmu("115_02.bvh");
  req.output = tmp("115_02.session");
  req.object_track = tmp("track.csv");
  req.object_mesh = tmp("box.obj");
  req.labels = {"pick_up:50-300"};
  auto rep = import_bvh_session(req);
  INFO((rep.ok() ? "" : rep.error().to_string()));
  REQUIRE(rep.ok());
  CHECK(rep->object);
  CHECK(rep->frames == clip->frame_count - rep->first_frame);
  CHECK(rep->samples == static_cast<uint64_t>(rep->frames) * 16);

  auto s = read_session(req.output);
  INFO((s.ok() ? "" : s.error().to_string()));
  REQUIRE(s.ok());
  CHECK_FALSE(s->damage.has_value());
  const Session& ses = s->session;
  CHECK(ses.samples.size() == rep->samples);
  CHECK(ses.metadata.sample_rate == Approx(60.0).epsilon(1e-3));
  CHECK(ses.metadata.extra.at("bvh.map") == "cmu-motionbuilder");
  REQUIRE(ses.rig.object.has_value());
  CHECK(ses.rig.object->sensors.size() == 2);
  CHECK(ses.rig.bone(Bone::left_thigh).length > 0.25);
  CHECK(ses.rig.bone(Bone::left_thigh).length < 0.6);
  REQUIRE(ses.annotations.size() == 1);
  CHECK(ses.annotations[0].label == "pick_up");
  CHECK(ses.annotations[0].start == Approx(50 * clip->frame_time));
  CHECK(ses.annotations[0].end == Approx(300 * clip->frame_time));
  // Odd frames have no track row: their object samples are dropouts, even ones are readings.
  int missing = 0, ok = 0;
  for (const SensorSample& x : ses.samples) {
    if (!ses.rig.object_sensor(x.sensor_id)) continue;
    (x.status == SensorStatus::missing ? missing : ok)++;
    if (x.status == SensorStatus::ok) CHECK(x.frame_no % 2 == 0);
  }
  CHECK(ok > 0);
  CHECK(missing > 0);

  SECTION("without a track there is no object") {
    BvhImportRequest plain;
    plain.bvh_path = cmu("131_01.bvh");
    plain.output = tmp("131_01.session");
    auto r2 = import_bvh_session(plain);
    REQUIRE(r2.ok());
    auto s2 = read_session(plain.output);
    REQUIRE(s2.ok());
    CHECK_FALSE(s2->session.rig.object.has_value());
    CHECK(s2->session.annotations.empty());
    CHECK(s2->session.samples.size() == static_cast<size_t>(r2->frames) * 14);
  }
  SECTION("a track without a mesh is an error") {
    req.object_mesh.clear();
    CHECK_FALSE(import_bvh_session(req).ok());
  }
}
