// The online recognizer re-run over kept features: sweeps, per-subject calibration, explain.
#include <bisector/recognizer/online_study.h>

#include <bisector/result.h>

#include <algorithm>
#include <functional>

namespace bisector::recognizer {

const RecognizerSetup& SetupCache::base(const std::string& object) {
  auto it = by_object_.find(object);
  if (it != by_object_.end()) return it->second;
  PipelineConfig unscaled = cfg_;
  unscaled.recognizer.threshold_scale = 1.0;
  auto setup = load_recognizer(db_, unscaled, object);
  if (!setup) throw BisectorError(setup.error());
  return by_object_.emplace(object, std::move(setup).value()).first->second;
}

std::map<std::string, double> SetupCache::thresholds(const std::string& object, std::optional<double> scale) {
  std::map<std::string, double> out = base(object).thresholds;
  for (auto& [label, v] : out) v *= scale.value_or(cfg_.recognizer.threshold_scale);
  return out;
}

std::vector<InteractionEvent> rerun(const ReplayedSession& s, SetupCache& setups,
                                    std::optional<RerunSettings> settings) {
  const RerunSettings use =
      settings.value_or(RerunSettings{setups.cfg().recognizer.threshold_scale, setups.cfg().recognizer.max_wait});
  RecognizerOptions opts = recognizer_options(setups.cfg());
  opts.max_wait = use.max_wait;
  OnlineRecognizer rec(setups.base(s.object).templates, setups.thresholds(s.object, use.threshold_scale),
                       setups.cfg(), opts);
  std::vector<InteractionEvent> out;
  for (const auto& f : s.features)
    for (auto& e : rec.push(f)) out.push_back(std::move(e));
  for (auto& e : rec.finish()) out.push_back(std::move(e));
  return out;
}

std::vector<SweepRow> sweep(const std::vector<ReplayedSession>& sessions, const std::string& db,
                            const PipelineConfig& cfg, const std::vector<double>& scales,
                            std::vector<double> penalties, std::vector<double> waits) {
  if (penalties.empty()) penalties.push_back(cfg.recognizer.stretch_penalty);
  if (waits.empty()) waits.push_back(cfg.recognizer.max_wait);
  std::vector<SweepRow> rows;
  for (double penalty : penalties) {
    PipelineConfig c = cfg;
    c.recognizer.stretch_penalty = penalty;  // enters the thresholds: a cache per penalty
    SetupCache setups(db, c);
    for (double wait : waits)
      for (double scale : scales) {
        SweepRow row{penalty, wait, scale, {}};
        for (const auto& s : sessions) row.score.add(score_events(rerun(s, setups, RerunSettings{scale, wait}), s.truth));
        row.score.finalise();
        rows.push_back(std::move(row));
      }
  }
  return rows;
}

Calibration calibrate_by_subject(const std::vector<ReplayedSession>& sessions, const std::string& db,
                                 const PipelineConfig& cfg, const std::vector<double>& grid) {
  if (grid.empty()) throw BisectorError("per-subject calibration needs the candidate threshold scales (--sweep)");
  std::map<std::string, int> subjects;
  for (const auto& s : sessions) ++subjects[s.subject];
  if (subjects.size() < 2)
    throw BisectorError("per-subject calibration needs sessions of at least two subjects (the sessions' metadata "
                        "names " + std::to_string(subjects.size()) + ")");
  // Each session's score at each scale, computed once.
  std::vector<std::vector<OnlineScore>> score(grid.size());
  SetupCache setups(db, cfg);
  for (size_t g = 0; g < grid.size(); ++g)
    for (const auto& s : sessions)
      score[g].push_back(score_events(rerun(s, setups, RerunSettings{grid[g], cfg.recognizer.max_wait}), s.truth));
  auto pooled = [&](size_t g, const std::function<bool(const ReplayedSession&)>& use) {
    OnlineScore t;
    for (size_t i = 0; i < sessions.size(); ++i)
      if (use(sessions[i])) t.add(score[g][i]);
    t.finalise();
    return t;
  };
  // The grid's scale with the best F1 over the sessions `use` selects (ties: the smaller).
  auto best_of = [&](const std::function<bool(const ReplayedSession&)>& use) {
    std::vector<size_t> order(grid.size());
    for (size_t g = 0; g < grid.size(); ++g) order[g] = g;
    std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return grid[x] < grid[y]; });
    size_t best = order[0];
    double best_f1 = -1.0;
    for (size_t g : order) {
      const double f1 = pooled(g, use).f1;
      if (f1 > best_f1 + 1e-12) best = g, best_f1 = f1;
    }
    return std::make_pair(best, best_f1);
  };
  Calibration out;
  for (const auto& [subject, n] : subjects) {
    const auto [best, best_f1] = best_of([&](const ReplayedSession& s) { return s.subject != subject; });
    SubjectCalibration sc{subject, grid[best], best_f1,
                          pooled(best, [&](const ReplayedSession& s) { return s.subject == subject; })};
    out.pooled.add(sc.held_out);
    out.subjects.push_back(std::move(sc));
  }
  out.pooled.finalise();
  const size_t all = best_of([](const ReplayedSession&) { return true; }).first;
  out.scale_all = grid[all];
  out.all = pooled(all, [](const ReplayedSession&) { return true; });
  return out;
}

std::vector<SegmentExplanation> explain(const std::vector<ReplayedSession>& sessions, SetupCache& setups,
                                        double margin) {
  std::vector<SegmentExplanation> out;
  // The stretch bounds the recognizer and its thresholds use.
  const AlignOptions align = recognizer_options(setups.cfg()).align;
  for (const auto& s : sessions) {
    const RecognizerSetup& setup = setups.base(s.object);
    const std::map<std::string, double> thresholds = setups.thresholds(s.object);
    for (const auto& t : s.truth) {
      std::vector<pipeline::FrameFeature> inside;
      std::vector<double> times;
      for (const auto& f : s.features)
        if (f.valid && f.time >= t.start - margin && f.time <= t.end + margin) {
          inside.push_back(f);
          times.push_back(f.time);
        }
      std::map<std::string, ClassDistance> best;
      for (const auto& tp : setup.templates) {
        const double d = aligned_distance(tp, inside, times, setups.cfg().feature, align);
        auto it = best.find(tp.label);
        if (it == best.end() || d < it->second.distance) best[tp.label] = {tp.label, d, tp.clip_id, std::nullopt};
      }
      SegmentExplanation e{s.file, t, inside.size(), {}};
      for (auto& [label, c] : best) {
        if (auto th = thresholds.find(label); th != thresholds.end()) c.threshold = th->second;
        e.classes.push_back(c);
      }
      out.push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace bisector::recognizer
