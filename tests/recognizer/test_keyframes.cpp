// Key-frame selection (§4.1) on hand-made distance matrices.
#include <bisector/recognizer/keyframes.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

using namespace bisector::recognizer;

namespace {
// Frames as points on a line: d(i, j) = |x_i - x_j|.
const std::vector<double> kX = {0.0, 0.1, 0.5, 0.52, 0.9, 1.0};
double line_dist(int i, int j) { return std::fabs(kX[i] - kX[j]); }
const std::vector<bool> kAllValid(6, true);
}  // namespace

TEST_CASE("farthest pair first, then farthest-point insertion above the threshold", "[keyframes]") {
  // First pair (0, 5) at 1.0; frame 2 is 0.5 from both (> 0.15): added; then the farthest is
  // frame 1 at 0.1 (frame 4 ties, later): below 0.15, stop.
  const auto r = select_keyframes(6, kAllValid, line_dist, 0.15);
  CHECK(r.indices == std::vector<int>{0, 2, 5});
  CHECK(r.skipped_invalid == 0);
  CHECK(r.first_pair_distance == Approx(1.0));
}

TEST_CASE("a lower threshold adds frames in farthest order", "[keyframes]") {
  // After {0, 2, 5}: frames 1 and 4 at 0.1 (> 0.05) are added, frame 3 at 0.02 is not.
  const auto r = select_keyframes(6, kAllValid, line_dist, 0.05);
  CHECK(r.indices == std::vector<int>{0, 1, 2, 4, 5});
}

TEST_CASE("frames without a valid feature are skipped and counted", "[keyframes]") {
  std::vector<bool> valid = kAllValid;
  valid[5] = false;
  int calls_with_invalid = 0;
  const auto r = select_keyframes(
      6, valid,
      [&](int i, int j) {
        calls_with_invalid += (i == 5 || j == 5);
        return line_dist(i, j);
      },
      0.15);
  // First pair (0, 4) at 0.9; frame 2 is 0.4 away: added; frame 1 at 0.1: stop.
  CHECK(r.indices == std::vector<int>{0, 2, 4});
  CHECK(r.skipped_invalid == 1);
  CHECK(calls_with_invalid == 0);
}

TEST_CASE("relative threshold scales with the first pair", "[keyframes]") {
  // 0.45 x 1.0: frame 2 (0.5) is added, nothing else.
  auto r = select_keyframes(6, kAllValid, line_dist, 0.45, ThresholdMode::relative);
  CHECK(r.indices == std::vector<int>{0, 2, 5});
  r = select_keyframes(6, kAllValid, line_dist, 0.55, ThresholdMode::relative);
  CHECK(r.indices == std::vector<int>{0, 5});
}

TEST_CASE("a general (non-metric) matrix", "[keyframes]") {
  // Hand-made symmetric matrix; largest entry d(1,3) = 0.9.
  const double d[4][4] = {
      {0, 0.3, 0.2, 0.4}, {0.3, 0, 0.5, 0.9}, {0.2, 0.5, 0, 0.6}, {0.4, 0.9, 0.6, 0}};
  auto dist = [&](int i, int j) { return d[i][j]; };
  // Nearest key-frame distances after {1, 3}: frame 0 -> 0.3, frame 2 -> 0.5; 2 is added
  // (0.5 > 0.15), then frame 0 -> min(0.3, 0.2) = 0.2 > 0.15: added too.
  auto r = select_keyframes(4, std::vector<bool>(4, true), dist, 0.15);
  CHECK(r.indices == std::vector<int>{0, 1, 2, 3});
  // With 0.25: after frame 2, frame 0's distance is 0.2: stop.
  r = select_keyframes(4, std::vector<bool>(4, true), dist, 0.25);
  CHECK(r.indices == std::vector<int>{1, 2, 3});
}

TEST_CASE("degenerate inputs", "[keyframes]") {
  CHECK(select_keyframes(0, {}, line_dist, 0.15).indices.empty());
  auto r = select_keyframes(3, {false, true, false}, line_dist, 0.15);
  CHECK(r.indices == std::vector<int>{1});
  CHECK(r.skipped_invalid == 2);
  r = select_keyframes(2, {false, false}, line_dist, 0.15);
  CHECK(r.indices.empty());
  CHECK(r.skipped_invalid == 2);
}
