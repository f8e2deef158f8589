// The global Point Feature Histogram of the IBS (Rusu et al., as used by Zhao et al.): pair
// features exactly as PCL's pcl::computePairFeatures, 5 bins per feature as PCL's PFH
// estimation, histogrammed over all pairs of points sampled on the IBS.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace bisector::pipeline {

struct Ibs;

/// The four PFH pair features of (p1, n1), (p2, n2), computed as PCL 1.13 computes them (in
/// float): f4 = |p2 - p1|, f3 = the cosine of the chosen source normal with the pair
/// direction, f2 = v . n2, f1 = atan2(w . n2, u . n2) in the Darboux frame u = n1,
/// v = dp x u / |dp x u|, w = u x v, where source and target swap when the angle of n1 with
/// dp exceeds that of n2. Returns false (features 0) when the points coincide or dp is
/// parallel to the source normal, as PCL does.
bool pair_features(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                   const Eigen::Vector3f& n2, float& f1, float& f2, float& f3, float& f4);

/// PCL's bin of a pair: i1 + 5 i2 + 25 i3 with i1 = floor(5 (f1 + pi) / (2 pi)),
/// i2 = floor(5 (f2 + 1) / 2), i3 = floor(5 (f3 + 1) / 2), each clamped to 0..4.
int pfh_bin(float f1, float f2, float f3);

/// Points with unit normals on a surface.
struct OrientedPoints {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
};

/// `count` points on the IBS, each ridge receiving points in proportion to its weight
/// (weights[k] for ridge k: area x w_distance x w_angle). Systematic sampling along the
/// ridges in their (body, object) order decides how many points each ridge gets; where a
/// ridge's j-th point lies (fan triangle by area, then uniform in it) is drawn from a stream
/// seeded by (seed, keys[k], j), keys[k] naming the ridge independently of the diagram (the
/// engine uses its body and object sample numbers; no keys: k). So the result is deterministic,
/// and a ridge keeps its points when other ridges come or go or change weight a little
/// (culling, a neighbouring frame), instead of every later point moving. Normals are the
/// ridges' (towards the object). All weights zero -> empty.
OrientedPoints sample_ibs(const Ibs& ibs, const std::vector<double>& weights, int count,
                          uint64_t seed, const std::vector<uint64_t>* keys = nullptr);

/// The histogram of the bins of every pair (i < j) of points, divided by the number of
/// pairs counted so that it sums to 1 (all zero if no pair counts). Vectorised (AVX2, AVX-512
/// or SSE2, chosen at run time; the same bins on each): the bins are decided from PCL's
/// features rewritten without divisions, so they equal
/// pfh_bin(pair_features(...)) except for pairs within float rounding of a bin edge.
std::array<float, 125> pfh_histogram(const OrientedPoints& pts);

/// The instruction sets pfh_histogram can run on; `best` (what it uses) is AVX2 if the CPU has
/// it, else AVX-512, else SSE2.
enum class PfhIsa { best, sse2, avx2, avx512 };
/// pfh_histogram on a given instruction set (for tests and the benchmark): false, and `out`
/// untouched, if the CPU does not have it.
bool pfh_histogram_with(const OrientedPoints& pts, PfhIsa isa, std::array<float, 125>& out);

}  // namespace bisector::pipeline
