// Features and templates with a known geometry, for the online recognizer's tests: feat(x)
// puts every level's and the histogram's mass at position x in [0, 1), so frame distances grow
// with |x - x'|; tpl_of makes a template of such key-frames.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/recognizer/online.h>

#include <string>
#include <vector>

namespace bisector::test {

/// A valid feature whose every level and histogram puts its mass at a position given by `x`
/// in [0, 1): distances grow with |x - x'| (until the bins stop overlapping).
inline pipeline::FrameFeature feat(double x, double time = 0.0) {
  pipeline::FrameFeature f;
  f.valid = true;
  f.time = time;
  for (int r = 0; r < pipeline::kLevelCount; ++r) {
    const int n = pipeline::kLevelSizes[r];
    f.V[r].assign(n, 0.0f);
    const double p = x * (n - 1);
    const int i = static_cast<int>(p);
    const double w = p - i;
    f.V[r][i] += static_cast<float>(1 - w);
    if (i + 1 < n) f.V[r][i + 1] += static_cast<float>(w);
  }
  f.pfh.fill(0.0f);
  const double p = x * (pipeline::kPfhBins - 1);
  const int i = static_cast<int>(p);
  f.pfh[i] += static_cast<float>(1 - (p - i));
  if (i + 1 < pipeline::kPfhBins) f.pfh[i + 1] += static_cast<float>(p - i);
  return f;
}

/// A template of key-frames feat(xs[i]) every `dt` s from `t0`, with margins 0.2 s before and
/// 0.3 s after.
inline recognizer::Template tpl_of(int64_t id, std::string label, std::vector<double> xs, double t0 = 0.0, double dt = 0.5) {
  recognizer::Template t;
  t.clip_id = id;
  t.label = std::move(label);
  t.object = "box";
  for (size_t i = 0; i < xs.size(); ++i) {
    t.keyframes.push_back(feat(xs[i]));
    t.keyframe_times.push_back(t0 + dt * static_cast<double>(i));
  }
  t.start = t0 - 0.2;
  t.end = t0 + dt * static_cast<double>(xs.size() - 1) + 0.3;
  return t;
}

}  // namespace bisector::test
