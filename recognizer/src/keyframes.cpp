// Key-frame selection by farthest-point insertion (paper §4.1).
#include <bisector/recognizer/keyframes.h>

#include <algorithm>
#include <limits>

namespace bisector::recognizer {

KeyframeResult select_keyframes(int count, const std::vector<bool>& valid,
                                const std::function<double(int, int)>& dist, double threshold,
                                ThresholdMode mode) {
  KeyframeResult out;
  std::vector<int> frames;
  frames.reserve(count);
  for (int i = 0; i < count; ++i) {
    if (i < static_cast<int>(valid.size()) && valid[i])
      frames.push_back(i);
    else
      ++out.skipped_invalid;
  }
  const int n = static_cast<int>(frames.size());
  if (n == 0) return out;
  if (n == 1) {
    out.indices = {frames[0]};
    return out;
  }
  // The first two key-frames: the pair with the largest distance (paper: "the two frames
  // with the maximum distance"). Kept even if that distance is below the threshold, as in
  // the paper, so that every clip with two valid frames has a start and an end to align.
  int bi = 0, bj = 1;
  double best = -1.0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const double d = dist(frames[a], frames[b]);
      if (d > best) best = d, bi = a, bj = b;
    }
  out.first_pair_distance = best;
  const double stop = mode == ThresholdMode::absolute ? threshold : threshold * best;
  std::vector<char> chosen(n, 0);
  chosen[bi] = chosen[bj] = 1;
  // nearest[k]: distance from frame k to its nearest key-frame, updated per insertion.
  std::vector<double> nearest(n);
  for (int k = 0; k < n; ++k)
    nearest[k] =
        chosen[k] ? 0.0 : std::min(dist(frames[k], frames[bi]), dist(frames[k], frames[bj]));
  for (;;) {
    int far = -1;
    double far_d = -1.0;
    for (int k = 0; k < n; ++k)
      if (!chosen[k] && nearest[k] > far_d) far_d = nearest[k], far = k;
    if (far < 0 || !(far_d > stop)) break;
    chosen[far] = 1;
    for (int k = 0; k < n; ++k)
      if (!chosen[k]) nearest[k] = std::min(nearest[k], dist(frames[k], frames[far]));
  }
  for (int k = 0; k < n; ++k)
    if (chosen[k]) out.indices.push_back(frames[k]);
  return out;
}

}  // namespace bisector::recognizer
