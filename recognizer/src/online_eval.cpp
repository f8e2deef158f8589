// Segment-level scoring of recognised interactions.
#include <bisector/recognizer/online_eval.h>

#include <algorithm>
#include <tuple>

namespace bisector::recognizer {

double interval_iou(double a0, double a1, double b0, double b1) {
  const double inter = std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
  const double uni = std::max(a1, b1) - std::min(a0, b0);
  return uni > 0 ? inter / uni : 0.0;
}

void OnlineScore::add(const OnlineScore& o) {
  tp += o.tp;
  fp += o.fp;
  fn += o.fn;
  latencies.insert(latencies.end(), o.latencies.begin(), o.latencies.end());
  for (const auto& [k, v] : o.per_class) {
    per_class[k].tp += v.tp;
    per_class[k].fp += v.fp;
    per_class[k].fn += v.fn;
  }
  finalise();
}

void OnlineScore::finalise() {
  precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0.0;
  recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0.0;
  f1 = precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0.0;
  if (!latencies.empty()) {
    std::vector<double> v = latencies;
    std::sort(v.begin(), v.end());
    median_latency = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
}

OnlineScore score_events(const std::vector<InteractionEvent>& events,
                         const std::vector<TruthSegment>& truth,
                         const std::vector<std::string>& classes, double iou_min) {
  auto counted = [&](const std::string& l) {
    return std::find(classes.begin(), classes.end(), l) != classes.end();
  };
  OnlineScore s;
  s.event_match.assign(events.size(), -1);
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t e = 0; e < events.size(); ++e)
    for (size_t t = 0; t < truth.size(); ++t) {
      if (events[e].label != truth[t].label || !counted(truth[t].label)) continue;
      const double iou = interval_iou(events[e].start_time, events[e].end_time, truth[t].start, truth[t].end);
      if (iou >= iou_min) pairs.emplace_back(iou, e, t);
    }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return std::get<0>(a) > std::get<0>(b); });
  std::vector<bool> truth_used(truth.size(), false);
  for (const auto& [iou, e, t] : pairs) {
    if (s.event_match[e] >= 0 || truth_used[t]) continue;
    s.event_match[e] = static_cast<int>(t);
    truth_used[t] = true;
    ++s.tp;
    ++s.per_class[truth[t].label].tp;
    s.latencies.push_back(events[e].emitted_at - truth[t].end);
  }
  for (size_t e = 0; e < events.size(); ++e)
    if (s.event_match[e] < 0 && counted(events[e].label)) {
      ++s.fp;
      ++s.per_class[events[e].label].fp;
    }
  for (size_t t = 0; t < truth.size(); ++t)
    if (!truth_used[t] && counted(truth[t].label)) {
      ++s.fn;
      ++s.per_class[truth[t].label].fn;
    }
  s.finalise();
  return s;
}

void EarlyScore::add(const EarlyScore& o) {
  segments += o.segments;
  right += o.right;
  for (const auto& [k, v] : o.per_class) {
    per_class[k].tp += v.tp;
    per_class[k].fn += v.fn;
  }
}

EarlyScore score_early(const std::vector<ProvisionalLabel>& provisional,
                       const std::vector<TruthSegment>& truth, double fraction,
                       const std::vector<std::string>& classes) {
  EarlyScore s;
  for (const TruthSegment& t : truth) {
    if (std::find(classes.begin(), classes.end(), t.label) == classes.end()) continue;
    const double at = t.start + fraction * (t.end - t.start);
    const ProvisionalLabel* in_force = nullptr;
    for (const ProvisionalLabel& p : provisional) {
      if (p.time > at) break;
      in_force = &p;
    }
    const bool ok = in_force && in_force->label == t.label;
    ++s.segments;
    s.right += ok;
    (ok ? s.per_class[t.label].tp : s.per_class[t.label].fn)++;
  }
  return s;
}

}  // namespace bisector::recognizer
