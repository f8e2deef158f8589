// The IBS writers: the PLY's header counts match its body and the frame's IBS; the feature
// JSON parses back (nlohmann) to the feature's values; the IBS picture is not blank.
#include <bisector/viz/canvas.h>
#include <bisector/viz/ibs_export.h>
#include <bisector/viz/ibs_render.h>

#include "../pipeline/feature_test_support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::pipeline;

namespace {

struct Analysed {
  RigConfig rig = test::test_rig();
  RigFrame frame;
  FeatureEngine engine;
  FrameIbs ibs;
  Analysed() : engine(rig, PipelineConfig{}, test::box_object({0.2, 0.15, 0.15}, 1000)) {
    frame = test::rest_frame(rig);
    frame.object.position =
        test::bone_tip(rig, frame, Bone::right_hand) + Eigen::Vector3d(0.04, -0.25, 0.03);
    ibs = engine.analyse(frame);
  }
};

std::string dir() {
  const std::string d = std::string(BISECTOR_TEST_TMP) + "/viz_ibs";
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("the IBS PLY's counts match the frame", "[viz][ibs]") {
  const Analysed a;
  REQUIRE(a.ibs.feature.valid);
  REQUIRE_FALSE(a.ibs.ibs.ridges.empty());
  const std::string path = dir() + "/ibs.ply";
  REQUIRE(viz::write_ibs_ply(path, a.ibs, a.engine.body(), 2).ok());
  std::ifstream in(path);
  std::string line;
  size_t vertices = 0, faces = 0, body_lines = 0;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      std::istringstream ls(line);
      std::string w1, w2;
      size_t n = 0;
      ls >> w1 >> w2 >> n;
      if (w1 == "element" && w2 == "vertex") vertices = n;
      if (w1 == "element" && w2 == "face") faces = n;
      if (line == "end_header") header = false;
      continue;
    }
    ++body_lines;
  }
  CHECK(vertices ==
        a.ibs.body_world.size() + a.ibs.object_world.size() + a.ibs.ibs.vertices.size());
  CHECK(faces == a.ibs.ibs.ridges.size());
  CHECK(body_lines == vertices + faces);
  CHECK_FALSE(viz::write_ibs_ply("/nonexistent-dir/x.ply", a.ibs, a.engine.body(), 2).ok());
}

TEST_CASE("the feature JSON parses back to the feature", "[viz][ibs]") {
  const Analysed a;
  const FrameFeature& f = a.ibs.feature;
  const std::string path = dir() + "/feature.json";
  REQUIRE(viz::write_feature_json(path, f).ok());
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["valid"] == f.valid);
  CHECK(j["frame_no"] == f.frame_no);
  CHECK(j["time"].get<double>() == f.time);
  REQUIRE(j["levels"].size() == size_t(kLevelCount));
  for (int r = 0; r < kLevelCount; ++r) {
    CHECK(j["levels"][r]["regions"] == kLevelSizes[r]);
    REQUIRE(j["levels"][r]["V"].size() == size_t(kLevelSizes[r]));
    for (int i = 0; i < kLevelSizes[r]; ++i)
      CHECK(j["levels"][r]["V"][BodyModel::label_name(r, i)].get<float>() == f.V[r][i]);
  }
  REQUIRE(j["pfh"].size() == size_t(kPfhBins));
  for (int b = 0; b < kPfhBins; ++b) CHECK(j["pfh"][b].get<float>() == f.pfh[b]);
  CHECK(j["ibs"]["ridges"] == f.ibs.ridges);
  CHECK(j["ibs"]["body_sites"] == f.ibs.body_sites);
  CHECK(j["ibs"]["area"].get<double>() == f.ibs.area);
  // The keys in the order they were always written in.
  CHECK(viz::feature_json(f).find("\"valid\"") < viz::feature_json(f).find("\"pfh\""));
  CHECK_FALSE(viz::write_feature_json("/nonexistent-dir/x.json", f).ok());
}

TEST_CASE("region colours are distinct", "[viz][ibs]") {
  for (int a = 0; a < 38; ++a)
    for (int b = a + 1; b < 38; ++b) CHECK(viz::region_colour(a) != viz::region_colour(b));
}

TEST_CASE("the IBS picture is drawn", "[viz][ibs]") {
  const Analysed a;
  const std::string path = dir() + "/ibs.png";
  const Status st = viz::write_ibs_png(path, a.ibs, a.engine.body(), a.engine.object(), a.frame, 2);
  if (!viz::drawing_available().ok()) {
    CHECK_FALSE(st.ok());
    return;
  }
  REQUIRE(st.ok());
  auto img = viz::read_png(path);
  REQUIRE(img.ok());
  CHECK(img->width == 1000);
  CHECK(img->height == 1000);
  size_t coloured = 0;
  for (const auto& p : img->pixels) coloured += !(p.r == 255 && p.g == 255 && p.b == 255);
  CHECK(coloured > 10000);
}
