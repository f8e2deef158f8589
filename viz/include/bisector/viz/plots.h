// The evaluation plots (paper Fig. 13 and Fig. 14) of recognizer/eval.h's results, as PNG.
#pragma once

#include <bisector/recognizer/eval.h>
#include <bisector/result.h>

#include <string>
#include <vector>

namespace bisector::viz {

/// PNG of the PR curves, one panel per class, one line per method (paper Fig. 14); the first
/// method is drawn thicker, on top. Errors name the file (or say the build has no Cairo).
Status write_pr_plot(const std::string& png, const std::vector<recognizer::MethodResult>& results);
/// PNG of the distance matrix with clips sorted by class (paper Fig. 13); brighter = closer,
/// white 0, black from the 95th percentile of the finite off-diagonal distances on.
Status write_matrix_plot(const std::string& png, const std::string& title,
                         const recognizer::DistanceMatrix& d,
                         const std::vector<std::string>& labels);

}  // namespace bisector::viz
