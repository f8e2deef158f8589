// BVH parser: hierarchy and motion on tiny hand-written files with known forward kinematics,
// and every kind of bad input giving an error with the right line number.
#include <bisector/replay/bvh.h>

#include <catch2/catch.hpp>

#include <string>

using namespace bisector;
using namespace bisector::replay;

namespace {

// Root with a non-ZYX order (Z X Y), a child with X Y Z, an End Site on each.
const char* kTiny =
    "HIERARCHY\n"                                                                 // 1
    "ROOT root\n"                                                                 // 2
    "{\n"                                                                         // 3
    "  OFFSET 0 0 0\n"                                                            // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"  // 5
    "  JOINT a\n"                                                                 // 6
    "  {\n"                                                                       // 7
    "    OFFSET 0 2 0\n"                                                          // 8
    "    CHANNELS 3 Xrotation Yrotation Zrotation\n"                              // 9
    "    End Site\n"                                                              // 10
    "    {\n"                                                                     // 11
    "      OFFSET 1 0 0\n"                                                        // 12
    "    }\n"                                                                     // 13
    "  }\n"                                                                       // 14
    "}\n"                                                                         // 15
    "MOTION\n"                                                                    // 16
    "Frames: 4\n"                                                                 // 17
    "Frame Time: 0.5\n"                                                           // 18
    "1 2 3 0 0 0 0 0 0\n"                                                         // 19
    "1 2 3 90 0 0 0 0 90\n"                                                       // 20
    "1 2 3 90 90 0 0 0 0\n"                                                       // 21
    "0 0 0 0 0 0 90 90 0\n";                                                      // 22

void require_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  INFO("got " << a.transpose() << " want " << b.transpose());
  REQUIRE((a - b).norm() < 1e-12);
}

// Parses `text`, requires failure at `line` with `what` in the message.
void require_error(const std::string& text, uint64_t line, const std::string& what) {
  auto r = parse_bvh(text, "bad.bvh");
  REQUIRE_FALSE(r.ok());
  INFO(r.error().to_string());
  CHECK(r.error().where == "bad.bvh");
  REQUIRE(r.error().line.has_value());
  CHECK(*r.error().line == line);
  CHECK(r.error().message.find(what) != std::string::npos);
}

std::string replace_line(std::string text, int line, const std::string& with) {
  size_t start = 0;
  for (int l = 1; l < line; ++l) start = text.find('\n', start) + 1;
  const size_t end = text.find('\n', start);
  return text.replace(start, end - start, with);
}

}  // namespace

TEST_CASE("tiny BVH: hierarchy parsed with channels, offsets and End Site") {
  auto r = parse_bvh(kTiny, "tiny.bvh");
  REQUIRE(r.ok());
  const BvhClip& c = *r;
  REQUIRE(c.skeleton.joints.size() == 3);
  CHECK(c.skeleton.joints[0].name == "root");
  CHECK(c.skeleton.joints[1].name == "a");
  CHECK(c.skeleton.joints[2].name == "a.end");
  CHECK(c.skeleton.joints[2].end_site);
  CHECK(c.skeleton.joints[2].parent == 1);
  CHECK(c.skeleton.joints[1].first_channel == 6);
  CHECK(c.skeleton.joints[1].channels == std::vector<BvhChannel>{BvhChannel::x_rotation,
                                                                 BvhChannel::y_rotation,
                                                                 BvhChannel::z_rotation});
  CHECK(c.skeleton.channel_count == 9);
  CHECK(c.frame_count == 4);
  CHECK(c.frame_time == 0.5);
  CHECK(c.first_motion_line == 19);
  CHECK(c.skeleton.find("a.end") == 2);
  CHECK(c.skeleton.find("nope") == -1);
}

TEST_CASE("tiny BVH: forward kinematics matches hand-computed poses") {
  auto r = parse_bvh(kTiny, "tiny.bvh");
  REQUIRE(r.ok());
  std::vector<Pose> g;
  SECTION("rest pose") {
    bvh_forward_kinematics(*r, -1, g);
    require_near(g[1].position, {0, 2, 0});
    require_near(g[2].position, {1, 2, 0});
  }
  SECTION("translation only") {
    bvh_forward_kinematics(*r, 0, g);
    require_near(g[0].position, {1, 2, 3});
    require_near(g[1].position, {1, 4, 3});
    require_near(g[2].position, {2, 4, 3});
  }
  SECTION("rotations compose down the chain") {
    // root Rz(90): a at root + Rz(90)(0,2,0) = (-1,2,3); a's Rz(90) makes Rz(180) globally.
    bvh_forward_kinematics(*r, 1, g);
    require_near(g[1].position, {-1, 2, 3});
    require_near(g[2].position, {-2, 2, 3});
  }
  SECTION("root order Z X Y is Rz * Rx * Ry") {
    // Rz(90) Rx(90) (0,2,0) = Rz(90) (0,0,2) = (0,0,2); the other order would give (-2,0,0).
    bvh_forward_kinematics(*r, 2, g);
    require_near(g[1].position, {1, 2, 5});
  }
  SECTION("joint order X Y Z is Rx * Ry * Rz") {
    // Rx(90) Ry(90) (1,0,0) = Rx(90) (0,0,-1) = (0,1,0); Ry*Rx would give (0,0,-1).
    bvh_forward_kinematics(*r, 3, g);
    require_near(g[1].position, {0, 2, 0});
    require_near(g[2].position, {0, 3, 0});
  }
}

TEST_CASE("BVH: several roots, no channels, CRLF, '+' signs, trailing blank lines") {
  const std::string text =
      "HIERARCHY\r\nROOT r1\r\n{\r\n OFFSET +1 0 0\r\n CHANNELS 1 Yrotation\r\n End Site\r\n"
      " {\r\n  OFFSET 0 1 0\r\n }\r\n}\r\nROOT r2\r\n{\r\n OFFSET 0 0 0\r\n CHANNELS 0\r\n"
      " End Site\r\n {\r\n  OFFSET 0 0 1\r\n }\r\n}\r\nMOTION\r\nFrames: 1\r\n"
      "Frame Time: .0083333\r\n+45\r\n\r\n\r\n";
  auto r = parse_bvh(text, "multi.bvh");
  REQUIRE(r.ok());
  CHECK(r->skeleton.joints.size() == 4);
  CHECK(r->skeleton.channel_count == 1);
  CHECK(r->frame_time == Approx(0.0083333));
  std::vector<Pose> g;
  bvh_forward_kinematics(*r, 0, g);
  require_near(g[1].position, {1, 1, 0});
  require_near(g[3].position, {0, 0, 1});
}

TEST_CASE("BVH errors name the file and the line") {
  const std::string tiny = kTiny;
  SECTION("wrong channel count on a motion line") {
    require_error(replace_line(tiny, 21, "1 2 3 90 90 0 0 0"), 21, "has 8 values");
    require_error(replace_line(tiny, 20, "1 2 3 90 0 0 0 0 90 7"), 20, "has 10 values");
  }
  SECTION("non-numeric value") {
    require_error(replace_line(tiny, 22, "0 0 0 0 0 0 90 x90 0"), 22, "not a number");
    require_error(replace_line(tiny, 19, "1 2 3 0 nan 0 0 0 0"), 19, "not a number");
    require_error(replace_line(tiny, 12, "      OFFSET 1 zero 0"), 12, "expected a number");
  }
  SECTION("frame count mismatch") {
    // Fewer lines than Frames: says -> the line after the data; more -> the extra line.
    require_error(replace_line(tiny, 17, "Frames: 5"), 23, "Frames:");
    require_error(replace_line(tiny, 17, "Frames: 3"), 22, "more motion lines");
    require_error(replace_line(tiny, 17, "Frames: many"), 17, "frame count");
  }
  SECTION("blank line inside the motion") {
    require_error(replace_line(tiny, 20, ""), 20, "blank line");
  }
  SECTION("unexpected tokens") {
    require_error(replace_line(tiny, 9, "    CHANNELS 3 Xrotation Wrotation Zrotation"), 9,
                  "channel name");
    require_error(replace_line(tiny, 9, "    CHANNELS 7 Xrotation"), 9, "channel count");
    require_error(replace_line(tiny, 9, "    CHANNELS 2 Xrotation Xrotation"), 9, "repeated");
    require_error(replace_line(tiny, 7, "  ["), 7, "expected '{'");
    require_error(replace_line(tiny, 6, "  JOINT root"), 6, "duplicate joint");
    require_error(replace_line(tiny, 13, "    CHANNELS 1 Xrotation"), 13,
                  "End Site has no CHANNELS");
    require_error(replace_line(tiny, 16, "MOTIONS"), 16, "expected 'MOTION'");
    require_error(replace_line(tiny, 18, "Frame Time: 0"), 18, "positive");
    require_error(replace_line(tiny, 1, "HIERARCH"), 1, "HIERARCHY");
    require_error(replace_line(tiny, 8, "    SCALE 0 2 0"), 8, "unexpected 'SCALE'");
  }
  SECTION("unexpected end of file") {
    require_error(tiny.substr(0, tiny.find("  }\n}")), 14, "end of file");
    require_error(tiny.substr(0, tiny.find("Frame Time")), 18, "end of file");
    require_error("", 1, "HIERARCHY");
  }
}

TEST_CASE("load_bvh names a missing file") {
  auto r = load_bvh("/nonexistent/x.bvh");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().where == "/nonexistent/x.bvh");
}
