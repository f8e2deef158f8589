// DTW against brute force over every warping path, the banded and early-abandoned variants
// against the plain reference, and the lower bound against the exact distance.
#include <bisector/recognizer/dtw.h>

#include <catch2/catch.hpp>

#include <functional>
#include <random>
#include <vector>

using namespace bisector::recognizer;

namespace {
using Matrix = std::vector<std::vector<double>>;

Matrix random_costs(std::mt19937& rng, int n, int m) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Matrix c(n, std::vector<double>(m));
  for (auto& row : c)
    for (auto& x : row) x = u(rng);
  return c;
}

// Minimum over every monotone, continuous path from (0,0) to (n-1,m-1) whose cells satisfy
// `allowed`, by exhaustive recursion (small sizes only).
double brute_force(const Matrix& c, const std::function<bool(int, int)>& allowed) {
  const int n = static_cast<int>(c.size()), m = static_cast<int>(c[0].size());
  double best = kDtwInfinity;
  std::function<void(int, int, double)> walk = [&](int i, int j, double sum) {
    if (!allowed(i, j)) return;
    sum += c[i][j];
    if (i == n - 1 && j == m - 1) {
      best = std::min(best, sum);
      return;
    }
    if (i + 1 < n) walk(i + 1, j, sum);
    if (j + 1 < m) walk(i, j + 1, sum);
    if (i + 1 < n && j + 1 < m) walk(i + 1, j + 1, sum);
  };
  walk(0, 0, 0.0);
  return best / (n + m);
}
}  // namespace

TEST_CASE("dtw equals the minimum over every warping path", "[dtw]") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 5, m = 1 + (trial / 5) % 6;
    const Matrix c = random_costs(rng, n, m);
    auto cost = [&](int i, int j) { return c[i][j]; };
    const double expected = brute_force(c, [](int, int) { return true; });
    CHECK(dtw(n, m, cost) == Approx(expected).epsilon(1e-12));
    CHECK(dtw_reference(n, m, cost) == Approx(expected).epsilon(1e-12));
  }
}

TEST_CASE("banded dtw equals brute force restricted to the band", "[dtw]") {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 5, m = 2 + (trial / 5) % 5, radius = trial % 3;
    const Matrix c = random_costs(rng, n, m);
    std::vector<std::pair<int, int>> rows(n);
    int prev_hi = -1;
    for (int i = 0; i < n; ++i) {
      dtw_band_row(i, n, m, radius, prev_hi, rows[i].first, rows[i].second);
      prev_hi = rows[i].second;
    }
    auto in_band = [&](int i, int j) { return j >= rows[i].first && j <= rows[i].second; };
    const double expected = brute_force(c, in_band);
    REQUIRE(expected < kDtwInfinity);  // the band always leaves a path
    const double got = dtw(
        n, m, [&](int i, int j) { return c[i][j]; }, radius);
    CHECK(got == Approx(expected).epsilon(1e-12));
    CHECK(got >= dtw_reference(n, m, [&](int i, int j) { return c[i][j]; }) - 1e-12);
  }
}

TEST_CASE("a band as wide as the grid changes nothing", "[dtw]") {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + trial % 9, m = 1 + (trial * 7) % 11;
    const Matrix c = random_costs(rng, n, m);
    auto cost = [&](int i, int j) { return c[i][j]; };
    CHECK(dtw(n, m, cost, std::max(n, m)) == Approx(dtw_reference(n, m, cost)).epsilon(1e-12));
  }
}

TEST_CASE("early abandoning never changes a distance within the bound", "[dtw]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int abandoned = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 1 + trial % 12, m = 1 + (trial / 12) % 12;
    const Matrix c = random_costs(rng, n, m);
    auto cost = [&](int i, int j) { return c[i][j]; };
    const double exact = dtw_reference(n, m, cost);
    const double bound = exact * (0.5 + u(rng));
    const double got = dtw(n, m, cost, -1, bound);
    if (exact <= bound) {
      CHECK(got == exact);
    } else {
      CHECK((got == kDtwInfinity || got == exact));
      abandoned += got == kDtwInfinity;
    }
  }
  CHECK(abandoned > 50);  // the bound does abandon
}

TEST_CASE("the lower bound never exceeds the distance", "[dtw]") {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 8, m = 1 + (trial / 8) % 8;
    const Matrix c = random_costs(rng, n, m);
    auto cost = [&](int i, int j) { return c[i][j]; };
    auto row_min = [&](int i) { return *std::min_element(c[i].begin(), c[i].end()); };
    const double exact = dtw_reference(n, m, cost);
    CHECK(dtw_lower_bound(n, m, cost, row_min) <= exact + 1e-12);
    CHECK(dtw_lower_bound(n, m, cost, [](int) { return 0.0; }) <= exact + 1e-12);
  }
}

TEST_CASE("empty sequences have infinite distance", "[dtw]") {
  auto cost = [](int, int) { return 1.0; };
  CHECK(dtw(0, 3, cost) == kDtwInfinity);
  CHECK(dtw(3, 0, cost) == kDtwInfinity);
  CHECK(dtw(1, 1, cost) == Approx(0.5));
}
