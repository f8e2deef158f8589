// PFH pair features and bins against values computed by PCL 1.13 itself, the fast all-pairs
// histogram against the plain per-pair computation and across instruction sets, and the
// stability of the points drawn on the IBS.
#include <bisector/pipeline/ibs.h>
#include <bisector/pipeline/pfh.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <utility>

using namespace bisector::pipeline;

namespace {

// The fixed points of tools/pfh_reference/pfh_reference.cpp (normals normalised there too).
struct P {
  float p[3], n[3];
};
const P kPoints[] = {
    {{0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f}},
    {{0.1f, 0.0f, 0.0f}, {0.0f, 0.3f, 1.0f}},
    {{0.02f, 0.13f, -0.05f}, {0.5f, -0.2f, 0.8f}},
    {{-0.3f, 0.07f, 0.21f}, {-0.6f, 0.1f, 0.3f}},
    {{0.25f, -0.4f, 0.1f}, {0.1f, 0.9f, -0.4f}},
    {{0.0f, 0.0f, 0.5f}, {0.0f, 0.0f, 1.0f}},
    {{0.11f, 0.52f, -0.33f}, {-0.7f, -0.7f, 0.1f}},
    {{0.1f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}},
};

struct Ref {
  int i, j, ok;
  float f1, f2, f3, f4;
  int bin;
};
// Output of /tmp/pfh_reference (tools/pfh_reference/pfh_reference.cpp has the command),
// pcl::computePairFeatures and PFHEstimation's binning, libpcl-dev 1.13.0 (Debian 12).
const Ref kPcl[] = {
    {0, 1, 1, 0.000000000e+00f, -2.873478830e-01f, 0.000000000e+00f, 1.000000015e-01f, 57},
    {0, 2, 1, 1.719026268e-02f, 5.582333803e-01f, 4.126805365e-01f, 1.407124698e-01f, 92},
    {0, 3, 1, -1.085746527e+00f, -3.162277341e-01f, -9.886752963e-01f, 3.728270233e-01f, 6},
    {0, 4, 1, 2.726941347e+00f, -8.972746134e-01f, 7.856095433e-01f, 4.821825624e-01f, 104},
    {0, 5, 0, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, -1},
    {0, 6, 1, 1.427321672e+00f, -7.112811804e-01f, 7.614656687e-01f, 6.256196499e-01f, 103},
    {0, 7, 0, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, -1},
    {1, 0, 1, 0.000000000e+00f, -2.873478830e-01f, 0.000000000e+00f, 1.000000015e-01f, 57},
    {1, 2, 1, -6.844605803e-01f, 3.163036704e-01f, 6.843126416e-01f, 1.606237739e-01f, 116},
    {1, 3, 1, -1.085746527e+00f, -3.028950095e-02f, -9.997919798e-01f, 4.571651816e-01f, 11},
    {1, 4, 1, 1.929806232e+00f, -9.337224960e-01f, 8.864052296e-01f, 4.387482405e-01f, 104},
    {1, 5, 1, 0.000000000e+00f, -2.873478830e-01f, -9.805806875e-01f, 5.099019408e-01f, 7},
    {1, 6, 1, 1.800601602e+00f, -8.853791952e-01f, 6.591967344e-01f, 6.159545779e-01f, 103},
    {1, 7, 0, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, -1},
    {2, 0, 1, 1.719026268e-02f, 5.582333803e-01f, 4.126805365e-01f, 1.407124698e-01f, 92},
    {2, 1, 1, -6.844605803e-01f, 3.163036704e-01f, 6.843126416e-01f, 1.606237739e-01f, 116},
    {2, 3, 1, -1.734821320e+00f, 6.625179052e-01f, -9.342220426e-01f, 4.166533649e-01f, 21},
    {2, 4, 1, -2.476517677e+00f, -8.007201552e-01f, 8.698455691e-01f, 5.969086885e-01f, 100},
    {2, 5, 1, -1.509012431e-01f, 5.439820290e-01f, -9.725757241e-01f, 5.655086637e-01f, 17},
    {2, 6, 1, 1.708662987e+00f, -1.677525342e-01f, 7.489426136e-01f, 4.884669781e-01f, 113},
    {2, 7, 1, 3.622067273e-01f, -8.322169781e-01f, 6.843126416e-01f, 1.606237739e-01f, 102},
    {3, 0, 1, -1.085746527e+00f, -3.162277341e-01f, -9.886752963e-01f, 3.728270233e-01f, 6},
    {3, 1, 1, -1.085746527e+00f, -3.028950095e-02f, -9.997919798e-01f, 4.571651816e-01f, 11},
    {3, 2, 1, -1.734821320e+00f, 6.625179052e-01f, -9.342220426e-01f, 4.166533649e-01f, 21},
    {3, 4, 1, -1.705358744e+00f, -4.081115127e-02f, -8.260858655e-01f, 7.317786813e-01f, 11},
    {3, 5, 1, 1.111790299e+00f, -5.743400753e-02f, -6.854432225e-01f, 4.230839312e-01f, 13},
    {3, 6, 1, 5.480572581e-01f, -7.515056133e-01f, 8.101988435e-01f, 8.137567639e-01f, 102},
    {3, 7, 1, -2.656542778e+00f, 0.000000000e+00f, -9.997919798e-01f, 4.571651816e-01f, 10},
    {4, 0, 1, 2.726941347e+00f, -8.972746134e-01f, 7.856095433e-01f, 4.821825624e-01f, 104},
    {4, 1, 1, 1.929806232e+00f, -9.337224960e-01f, 8.864052296e-01f, 4.387482405e-01f, 104},
    {4, 2, 1, -2.476517677e+00f, -8.007201552e-01f, 8.698455691e-01f, 5.969086885e-01f, 100},
    {4, 3, 1, -1.705358744e+00f, -4.081115127e-02f, -8.260858655e-01f, 7.317786813e-01f, 11},
    {4, 5, 1, -2.083734512e+00f, -5.675026178e-01f, -6.467616558e-01f, 6.184658408e-01f, 5},
    {4, 6, 1, 2.432713985e+00f, 1.431110650e-01f, 9.715903997e-01f, 1.025134087e+00f, 114},
    {4, 7, 1, -1.462829828e+00f, -3.481553197e-01f, 8.864052296e-01f, 4.387482405e-01f, 106},
    {5, 0, 0, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, -1},
    {5, 1, 1, 0.000000000e+00f, -2.873478830e-01f, -9.805806875e-01f, 5.099019408e-01f, 7},
    {5, 2, 1, -1.509012431e-01f, 5.439820290e-01f, -9.725757241e-01f, 5.655086637e-01f, 17},
    {5, 3, 1, 1.111790299e+00f, -5.743400753e-02f, -6.854432225e-01f, 4.230839312e-01f, 13},
    {5, 4, 1, -2.083734512e+00f, -5.675026178e-01f, -6.467616558e-01f, 6.184658408e-01f, 5},
    {5, 6, 1, -1.450851679e+00f, -5.426939726e-01f, -8.421298265e-01f, 9.855962992e-01f, 6},
    {5, 7, 1, 1.570796371e+00f, 0.000000000e+00f, -9.805806875e-01f, 5.099019408e-01f, 13},
    {6, 0, 1, 1.427321672e+00f, -7.112811804e-01f, 7.614656687e-01f, 6.256196499e-01f, 103},
    {6, 1, 1, 1.800601602e+00f, -8.853791952e-01f, 6.591967344e-01f, 6.159545779e-01f, 103},
    {6, 2, 1, 1.708662987e+00f, -1.677525342e-01f, 7.489426136e-01f, 4.884669781e-01f, 113},
    {6, 3, 1, 5.480572581e-01f, -7.515056133e-01f, 8.101988435e-01f, 8.137567639e-01f, 102},
    {6, 4, 1, 2.432713985e+00f, 1.431110650e-01f, 9.715903997e-01f, 1.025134087e+00f, 114},
    {6, 5, 1, -1.450851679e+00f, -5.426939726e-01f, -8.421298265e-01f, 9.855962992e-01f, 6},
    {6, 7, 1, 2.439461708e+00f, 3.884060681e-01f, 6.591967344e-01f, 6.159545779e-01f, 119},
    {7, 0, 0, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, -1},
    {7, 1, 0, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, 0.000000000e+00f, -1},
    {7, 2, 1, 3.622067273e-01f, -8.322169781e-01f, 6.843126416e-01f, 1.606237739e-01f, 102},
    {7, 3, 1, -2.656542778e+00f, 0.000000000e+00f, -9.997919798e-01f, 4.571651816e-01f, 10},
    {7, 4, 1, -1.462829828e+00f, -3.481553197e-01f, 8.864052296e-01f, 4.387482405e-01f, 106},
    {7, 5, 1, 1.570796371e+00f, 0.000000000e+00f, -9.805806875e-01f, 5.099019408e-01f, 13},
    {7, 6, 1, 2.439461708e+00f, 3.884060681e-01f, 6.591967344e-01f, 6.159545779e-01f, 119},
};

Eigen::Vector3f pos(int i) { return {kPoints[i].p[0], kPoints[i].p[1], kPoints[i].p[2]}; }
Eigen::Vector3f nrm(int i) {
  return Eigen::Vector3f(kPoints[i].n[0], kPoints[i].n[1], kPoints[i].n[2]).normalized();
}

}  // namespace

TEST_CASE("pair features equal PCL's computePairFeatures on fixed points", "[pfh]") {
  int swapped = 0, rejected = 0;
  for (const Ref& r : kPcl) {
    float f1, f2, f3, f4;
    const bool ok = pair_features(pos(r.i), nrm(r.i), pos(r.j), nrm(r.j), f1, f2, f3, f4);
    INFO("pair " << r.i << ", " << r.j);
    REQUIRE(ok == (r.ok != 0));
    CHECK(f1 == Approx(r.f1).margin(2e-6));
    CHECK(f2 == Approx(r.f2).margin(2e-6));
    CHECK(f3 == Approx(r.f3).margin(2e-6));
    CHECK(f4 == Approx(r.f4).margin(2e-6));
    if (ok) {
      CHECK(pfh_bin(f1, f2, f3) == r.bin);
    } else {
      ++rejected;
    }
    // The swap makes the features independent of the pair's order.
    float g1, g2, g3, g4;
    pair_features(pos(r.j), nrm(r.j), pos(r.i), nrm(r.i), g1, g2, g3, g4);
    CHECK(g1 == Approx(f1).margin(2e-6));
    if (std::fabs(nrm(r.i).dot(pos(r.j) - pos(r.i))) < std::fabs(nrm(r.j).dot(pos(r.j) - pos(r.i))))
      ++swapped;
  }
  CHECK(rejected >= 4);  // coincident points and dp parallel to the normal are in the set
  CHECK(swapped > 5);    // and the swap branch is exercised
}

TEST_CASE("the fast histogram bins every pair as PCL does and sums to 1", "[pfh]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  OrientedPoints pts;
  for (int i = 0; i < 300; ++i) {
    pts.points.emplace_back(u(rng), u(rng), 0.3f * u(rng));
    Eigen::Vector3f n(0.2f * u(rng), 0.2f * u(rng), 1.0f);
    pts.normals.push_back(n.normalized());
  }
  pts.points.push_back(pts.points[3]);  // a coincident pair: not counted, as in PCL
  pts.normals.push_back(pts.normals[5]);
  std::array<double, 125> slow{};
  long counted = 0;
  const int n = static_cast<int>(pts.points.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      float f1, f2, f3, f4;
      if (!pair_features(pts.points[i], pts.normals[i], pts.points[j], pts.normals[j], f1, f2, f3,
                         f4))
        continue;
      slow[pfh_bin(f1, f2, f3)] += 1.0;
      ++counted;
    }
  REQUIRE(counted == static_cast<long>(n) * (n - 1) / 2 - 1);
  const auto fast = pfh_histogram(pts);
  double sum = 0.0, l1 = 0.0;
  for (int b = 0; b < 125; ++b) {
    sum += fast[b];
    l1 += std::fabs(fast[b] - slow[b] / counted);
  }
  CHECK(sum == Approx(1.0).margin(1e-5));
  // Only pairs within float rounding of a bin edge may land in the neighbouring bin.
  CHECK(l1 < 20.0 / counted);
}

TEST_CASE("pfh of fewer than two points is empty", "[pfh]") {
  OrientedPoints one;
  one.points.emplace_back(0, 0, 0);
  one.normals.emplace_back(0, 0, 1);
  const auto h = pfh_histogram(one);
  for (float v : h) CHECK(v == 0.0f);
}

TEST_CASE("every instruction set gives the same histogram", "[pfh]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  OrientedPoints pts;
  for (int i = 0; i < 437; ++i) {  // not a multiple of the vector width
    pts.points.emplace_back(u(rng), u(rng), u(rng));
    // Runs of equal normals, as points drawn on one ridge have.
    if (i % 4 != 0 && !pts.normals.empty()) {
      pts.normals.push_back(pts.normals.back());
    } else {
      pts.normals.push_back(Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized());
    }
  }
  std::array<float, 125> sse{}, other{};
  REQUIRE(pfh_histogram_with(pts, PfhIsa::sse2, sse));
  CHECK(pfh_histogram(pts) == sse);
  int ran = 0;
  for (PfhIsa isa : {PfhIsa::avx2, PfhIsa::avx512}) {
    if (!pfh_histogram_with(pts, isa, other)) continue;  // the CPU lacks it
    ++ran;
    CHECK(other == sse);
  }
  WARN("instruction sets compared with SSE2: " << ran);
}

TEST_CASE("a ridge keeps its PFH points when other ridges change", "[pfh]") {
  // Ten square ridges side by side; the middle one's weight changes a little.
  Ibs ibs;
  for (int k = 0; k < 10; ++k) {
    const int v0 = static_cast<int>(ibs.vertices.size());
    for (auto [x, y] : {std::pair{0.0, 0.0}, {0.1, 0.0}, {0.1, 0.1}, {0.0, 0.1}})
      ibs.vertices.emplace_back(x + 0.2 * k, y, 0.0);
    IbsRidge r;
    r.first = static_cast<int>(ibs.polygon.size());
    r.count = 4;
    r.normal = Eigen::Vector3d::UnitZ();
    r.area = 0.01;
    for (int i = 0; i < 4; ++i) ibs.polygon.push_back(v0 + i);
    ibs.ridges.push_back(r);
  }
  std::vector<double> w(10, 1.0), w2 = w;
  w2[5] = 1.002;
  std::vector<uint64_t> keys{10, 11, 12, 13, 14, 15, 16, 17, 18, 19};
  const OrientedPoints a = sample_ibs(ibs, w, 1000, 1, &keys);
  const OrientedPoints b = sample_ibs(ibs, w2, 1000, 1, &keys);
  REQUIRE(a.points.size() == 1000);
  REQUIRE(b.points.size() == 1000);
  // Points are found again by position: all but the few near a shifted count.
  int same = 0;
  for (const auto& p : a.points)
    for (const auto& q : b.points)
      if ((p - q).norm() < 1e-7f) {
        ++same;
        break;
      }
  CHECK(same >= 995);
  // The same ridges under other names are drawn elsewhere inside them.
  std::vector<uint64_t> renamed{20, 21, 22, 23, 24, 25, 26, 27, 28, 29};
  const OrientedPoints c = sample_ibs(ibs, w, 1000, 1, &renamed);
  int moved = 0;
  for (size_t i = 0; i < a.points.size(); ++i) moved += (a.points[i] - c.points[i]).norm() > 1e-7f;
  CHECK(moved > 900);
  // Without keys, ridges are named by their index: the same as keys 0..9.
  std::vector<uint64_t> index{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  CHECK(sample_ibs(ibs, w, 1000, 1).points == sample_ibs(ibs, w, 1000, 1, &index).points);
}
