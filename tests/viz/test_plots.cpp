// The evaluation plots: PNGs of the expected size, not blank, errors naming the file.
#include <bisector/viz/canvas.h>
#include <bisector/viz/plots.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include "test_tmp.h"

using namespace bisector;
using namespace bisector::recognizer;
using namespace bisector::viz;

TEST_CASE("PR curves and distance matrix plots", "[viz][eval]") {
  // Two hold clips close together, a pick_up clip far from both.
  const DistanceMatrix d = {{0.0, 0.1, 3.0}, {0.1, 0.0, 2.8}, {3.0, 2.8, 0.0}};
  const std::vector<std::string> labels = {"hold", "hold", "pick_up"};
  const auto r = evaluate_distances("pos", d, labels);
  const std::string dir = std::string(BISECTOR_TEST_TMP) + "/viz_plots";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  if (!drawing_available().ok()) {
    const Status st = write_pr_plot(dir + "/pr.png", {r});
    REQUIRE_FALSE(st.ok());
    CHECK_THAT(st.error().message, Catch::Contains("Cairo"));
    return;
  }
  REQUIRE(write_pr_plot(dir + "/pr.png", {r, r}).ok());
  REQUIRE(write_matrix_plot(dir + "/m.png", "pos", d, labels).ok());
  for (const char* f : {"/pr.png", "/m.png"}) CHECK(std::filesystem::file_size(dir + f) > 100);
  auto pr = read_png(dir + "/pr.png");
  REQUIRE(pr.ok());
  CHECK(pr->width == 880);
  auto mat = read_png(dir + "/m.png");
  REQUIRE(mat.ok());
  CHECK(mat->width == 710);
  CHECK(mat->height == 680);
  // The matrix's first cell is a diagonal one: distance 0, white; the cell of clips 0 and 2
  // (hold against pick_up, the farthest) is dark.
  CHECK(mat->at(90 + 10, 60 + 10).r == 255);
  CHECK(mat->at(90 + 500, 60 + 10).r < 100);
  CHECK_FALSE(write_pr_plot("/nonexistent-dir/x.png", {r}).ok());
}
