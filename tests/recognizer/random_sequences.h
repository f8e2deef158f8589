// Random key-frame sequences for the retrieval and index tests.
#pragma once

#include <bisector/recognizer/retrieval.h>

#include <algorithm>
#include <random>
#include <vector>

namespace bisector::recognizer::test {

// Clustered random sequences: `clusters` centres, each clip a noisy walk near one centre, of
// min_frames to min_frames + 6 key-frames.
inline std::vector<Sequence> clustered(std::mt19937& rng, int count, int dim, int clusters,
                                       float spread, int min_frames = 2) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, spread);
  std::vector<std::vector<float>> centres(clusters, std::vector<float>(dim));
  for (auto& c : centres)
    for (auto& x : c) x = u(rng);
  std::vector<Sequence> out;
  for (int i = 0; i < count; ++i) {
    const auto& c = centres[i % clusters];
    const int frames = min_frames + static_cast<int>(u(rng) * 7);
    std::vector<std::vector<float>> f(frames, std::vector<float>(dim));
    for (auto& fr : f)
      for (int k = 0; k < dim; ++k) fr[k] = std::max(0.0f, c[k] + g(rng));
    out.push_back(Sequence::from(f));
  }
  return out;
}

}  // namespace bisector::recognizer::test
