// Scoring the online recognizer against annotated sessions: segment precision, recall, F1
// (a detection matches a true segment of the same class with IoU >= 0.5) and detection latency.
#pragma once

#include <bisector/recognizer/online.h>

#include <map>
#include <string>
#include <vector>

namespace bisector::recognizer {

struct TruthSegment {
  std::string label;
  double start = 0.0, end = 0.0;
};

struct ClassScore {
  int tp = 0, fp = 0, fn = 0;
};

struct OnlineScore {
  int tp = 0, fp = 0, fn = 0;
  double precision = 0.0, recall = 0.0, f1 = 0.0;
  std::vector<double> latencies;  ///< s, event emitted_at - true segment end, per true positive
  double median_latency = 0.0;
  std::map<std::string, ClassScore> per_class;
  /// For each event, the index of the truth segment it matched, or -1.
  std::vector<int> event_match;
  /// Accumulates another session's score.
  void add(const OnlineScore& o);
  void finalise();
};

/// One-to-one matching, best IoU first, same class only. Truth segments whose label is not
/// in `classes` (for example "other") are ignored, and so are events of such labels.
OnlineScore score_events(const std::vector<InteractionEvent>& events,
                         const std::vector<TruthSegment>& truth,
                         const std::vector<std::string>& classes = {"pick_up", "put_down", "hold", "step_over"},
                         double iou_min = 0.5);

/// Early recognition: for each true segment (of `classes`), the provisional label in force at
/// `fraction` of its way through (the last change at or before that time) against its class.
struct EarlyScore {
  int segments = 0, right = 0;
  std::map<std::string, ClassScore> per_class;  ///< tp = right, fn = wrong or none
  double rate() const { return segments ? static_cast<double>(right) / segments : 0.0; }
  void add(const EarlyScore& o);
};
EarlyScore score_early(const std::vector<ProvisionalLabel>& provisional,
                       const std::vector<TruthSegment>& truth, double fraction = 0.5,
                       const std::vector<std::string>& classes = {"pick_up", "put_down", "hold", "step_over"});

double interval_iou(double a0, double a1, double b0, double b1);

}  // namespace bisector::recognizer
