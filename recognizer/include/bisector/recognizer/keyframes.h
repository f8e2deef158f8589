// Key-frame selection (paper §4.1): the two most distant frames, then farthest-point
// insertion while the farthest frame is more than a threshold away from every key-frame.
// Generic over the frame distance so that every feature method (ours and the baselines)
// goes through the same machinery; see docs/methods.md for which distance each uses.
#pragma once

#include <functional>
#include <vector>

namespace bisector::recognizer {

struct KeyframeResult {
  std::vector<int> indices;  ///< selected frames, ascending (temporal order), into the input
  int skipped_invalid = 0;   ///< frames left out because they had no valid feature
  double first_pair_distance = 0.0;  ///< distance of the two initial key-frames
};

/// How the stopping threshold is read.
enum class ThresholdMode {
  absolute,  ///< stop when the farthest distance <= threshold (paper: 0.15 on d_multi)
  relative,  ///< stop when the farthest distance <= threshold * first_pair_distance
};

/// Selects key-frames among `count` frames. `valid[i]` false: frame i is skipped and
/// counted. `dist(i, j)` is the key-frame distance of frames i and j (called only for valid
/// frames, symmetric, dist(i, i) = 0). O(count^2) distance calls for the first pair, then
/// O(count) per added key-frame. One valid frame gives one key-frame; none gives none.
/// Ties go to the earlier frame, so the result is deterministic.
KeyframeResult select_keyframes(int count, const std::vector<bool>& valid,
                                const std::function<double(int, int)>& dist, double threshold,
                                ThresholdMode mode = ThresholdMode::absolute);

}  // namespace bisector::recognizer
