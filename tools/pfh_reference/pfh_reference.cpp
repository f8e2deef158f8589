// Reference PFH pair features and bins from PCL itself, for tests/pipeline/test_pfh.cpp.
// PCL is not a dependency of bisector (libpcl-dev pulls ~480 packages): this program was
// built and run once by hand on a machine with libpcl-dev 1.13 installed, and its output
// pasted into the test:
//
//   g++ -std=c++17 -O1 -I/usr/include/pcl-1.13 -I/usr/include/eigen3 \
//       tools/pfh_reference/pfh_reference.cpp -lpcl_features -lpcl_common -o /tmp/pfh_reference
//   /tmp/pfh_reference
//
// The points and normals are fixed (written below); pairs cover the swap branch, both
// signs of every feature, and the two degenerate cases PCL rejects.
#include <pcl/features/pfh.h>
#include <pcl/features/pfh_tools.h>

#include <cmath>
#include <cstdio>

int main() {
  struct P {
    float p[3], n[3];
  };
  // Normals are written unnormalised and normalised here, as the test does.
  const P pts[] = {
      {{0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f}},
      {{0.1f, 0.0f, 0.0f}, {0.0f, 0.3f, 1.0f}},
      {{0.02f, 0.13f, -0.05f}, {0.5f, -0.2f, 0.8f}},
      {{-0.3f, 0.07f, 0.21f}, {-0.6f, 0.1f, 0.3f}},
      {{0.25f, -0.4f, 0.1f}, {0.1f, 0.9f, -0.4f}},
      {{0.0f, 0.0f, 0.5f}, {0.0f, 0.0f, 1.0f}},   // dp parallel to the source normal
      {{0.11f, 0.52f, -0.33f}, {-0.7f, -0.7f, 0.1f}},
      {{0.1f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}},   // same position as point 1
  };
  const int n = sizeof pts / sizeof pts[0];
  std::printf("// i, j, ok, f1, f2, f3, f4, bin\n");
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      Eigen::Vector4f p1(pts[i].p[0], pts[i].p[1], pts[i].p[2], 0.0f);
      Eigen::Vector4f p2(pts[j].p[0], pts[j].p[1], pts[j].p[2], 0.0f);
      Eigen::Vector4f n1(pts[i].n[0], pts[i].n[1], pts[i].n[2], 0.0f);
      Eigen::Vector4f n2(pts[j].n[0], pts[j].n[1], pts[j].n[2], 0.0f);
      n1.normalize();
      n2.normalize();
      float f1, f2, f3, f4;
      const bool ok = pcl::computePairFeatures(p1, n1, p2, n2, f1, f2, f3, f4);
      // Binning exactly as pcl::PFHEstimation::computePointPFHSignature (nr_split = 5).
      const int nr_split = 5;
      const double d_pi = 1.0 / (2.0 * M_PI);
      int idx[3];
      const float tup[3] = {f1, f2, f3};
      idx[0] = static_cast<int>(std::floor(nr_split * ((tup[0] + M_PI) * d_pi)));
      idx[1] = static_cast<int>(std::floor(nr_split * ((tup[1] + 1.0) * 0.5)));
      idx[2] = static_cast<int>(std::floor(nr_split * ((tup[2] + 1.0) * 0.5)));
      int bin = 0, mul = 1;
      for (int d = 0; d < 3; ++d) {
        if (idx[d] < 0) idx[d] = 0;
        if (idx[d] >= nr_split) idx[d] = nr_split - 1;
        bin += mul * idx[d];
        mul *= nr_split;
      }
      std::printf("    {%d, %d, %d, %.9ef, %.9ef, %.9ef, %.9ef, %d},\n", i, j, ok ? 1 : 0, f1, f2,
                  f3, f4, ok ? bin : -1);
    }
  return 0;
}
