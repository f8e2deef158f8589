// The nanoflann k-d tree over a vector of Eigen points, shared by the pipeline's sources.
#pragma once

#include <Eigen/Core>
#include <nanoflann.hpp>

#include <vector>

namespace bisector::pipeline {

/// nanoflann's dataset adaptor for points held elsewhere (the vector must outlive the tree).
struct PointCloud {
  const std::vector<Eigen::Vector3d>* pts = nullptr;
  size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return (*pts)[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using PointTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, 3>;

}  // namespace bisector::pipeline
