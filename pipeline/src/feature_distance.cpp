// The frame distances of the paper (eq. 4, 5) and the mirrored feature.
#include <bisector/pipeline/feature.h>

#include <algorithm>
#include <cmath>

namespace bisector::pipeline {

double d_multi(const FrameFeature& a, const FrameFeature& b, const FeatureConfig& cfg) {
  double d = 0.0;
  const int levels = std::clamp(cfg.levels, 0, kLevelCount);
  double alpha = 1.0;
  for (int r = 0; r < levels; ++r) {
    alpha *= 0.5;  // alpha_r = (1/2)^r with r counted from 1
    const auto& va = a.V[r];
    const auto& vb = b.V[r];
    double l1 = 0.0;
    for (int i = 0; i < kLevelSizes[r]; ++i) {
      // A missing vector counts as zeros (an invalid feature carries none).
      const double x = i < static_cast<int>(va.size()) ? va[i] : 0.0;
      const double y = i < static_cast<int>(vb.size()) ? vb[i] : 0.0;
      l1 += std::fabs(x - y);
    }
    d += alpha * l1 / kLevelSizes[r];
  }
  return d;
}

double d_pfh(const FrameFeature& a, const FrameFeature& b) {
  double l1 = 0.0;
  for (int i = 0; i < kPfhBins; ++i) l1 += std::fabs(static_cast<double>(a.pfh[i]) - b.pfh[i]);
  return l1 / kPfhBins;
}

double d_pos(const FrameFeature& a, const FrameFeature& b) {
  if (!a.object_in_body_valid || !b.object_in_body_valid) return 0.0;
  double l1 = 0.0;
  for (int k = 0; k < 3; ++k) l1 += std::fabs(static_cast<double>(a.object_in_body[k]) - b.object_in_body[k]);
  return l1;
}

double paper_frame_distance(const FrameFeature& a, const FrameFeature& b, const FeatureConfig& cfg) {
  return cfg.w1 * d_multi(a, b, cfg) + cfg.w2 * d_pfh(a, b);
}

double frame_distance(const FrameFeature& a, const FrameFeature& b, const FeatureConfig& cfg) {
  const double d = paper_frame_distance(a, b, cfg);
  return cfg.w3 > 0.0 ? d + cfg.w3 * d_pos(a, b) : d;
}

FrameFeature mirror_feature(const FrameFeature& f) {
  FrameFeature m = f;
  for (int r = 0; r < kLevelCount; ++r) {
    if (f.V[r].size() != static_cast<size_t>(kLevelSizes[r])) continue;
    for (int i = 0; i < kLevelSizes[r]; ++i) m.V[r][BodyModel::mirror_label(r, i)] = f.V[r][i];
  }
  // The torso frame's +X is the body's left (Y up, Z anterior, X = Y x Z).
  m.object_in_body[0] = -f.object_in_body[0];
  for (int b = 0; b < kPfhBins; ++b) {
    const int i1 = b % 5, i2 = (b / 5) % 5, i3 = b / 25;
    m.pfh[i1 + 5 * (4 - i2) + 25 * i3] = f.pfh[b];
  }
  return m;
}

}  // namespace bisector::pipeline
