// Studies of the online recognizer over replayed sessions, beyond one live run: a sweep of its
// settings, per-subject threshold calibration scored on held-out subjects, and why a true
// segment was missed (`bisector eval-online --sweep / --calibrate-by-subject / --explain`).
// Features are computed once per session (the live pipeline's keep_features) and the
// recognizer is re-run on them under each setting.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>
#include <bisector/recognizer/online.h>
#include <bisector/recognizer/online_eval.h>
#include <bisector/recognizer/online_setup.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace bisector::recognizer {

/// One session's replay, kept for re-running the recognizer.
struct ReplayedSession {
  std::string file;
  std::string subject;  ///< from the session's metadata: the unit of calibrate_by_subject
  std::string object;   ///< the templates' object ("": every clip)
  std::vector<pipeline::FrameFeature> features;  ///< in time order
  std::vector<TruthSegment> truth;
};

/// The database's templates and class thresholds under one configuration, loaded once per
/// object. The thresholds are kept at scale 1: a threshold scale is applied per rerun, so a
/// sweep over scales reads the database once.
class SetupCache {
 public:
  /// `cfg`'s threshold scale and max wait are the defaults of rerun() and thresholds().
  SetupCache(std::string db, PipelineConfig cfg) : db_(std::move(db)), cfg_(std::move(cfg)) {}
  /// The templates, with the thresholds at scale 1. Throws BisectorError when the database has
  /// no usable templates.
  const RecognizerSetup& base(const std::string& object);
  /// The class thresholds at `scale` (the configuration's when not given).
  std::map<std::string, double> thresholds(const std::string& object, std::optional<double> scale = {});
  const PipelineConfig& cfg() const { return cfg_; }

 private:
  std::string db_;
  PipelineConfig cfg_;
  std::map<std::string, RecognizerSetup> by_object_;
};

/// What a rerun may change without reloading the templates or recomputing the thresholds
/// (the stretch bounds and penalty enter the thresholds: they need a cache of their own).
struct RerunSettings {
  double threshold_scale = 0.0;
  double max_wait = 0.0;
};

/// The online recognizer over the session's features, under the cache's configuration, or
/// with `settings` in place of its threshold scale and max wait.
std::vector<InteractionEvent> rerun(const ReplayedSession& s, SetupCache& setups,
                                    std::optional<RerunSettings> settings = {});

struct SweepRow {
  double stretch_penalty = 0.0, max_wait = 0.0, threshold_scale = 0.0;
  OnlineScore score;  ///< pooled over the sessions, finalised
};

/// Every (stretch penalty, max wait, threshold scale) scored over the sessions, nested in that
/// order. Empty `penalties` or `waits`: the configuration's own value.
std::vector<SweepRow> sweep(const std::vector<ReplayedSession>& sessions, const std::string& db,
                            const PipelineConfig& cfg, const std::vector<double>& scales,
                            std::vector<double> penalties = {}, std::vector<double> waits = {});

struct SubjectCalibration {
  std::string subject;
  double scale = 0.0;      ///< the grid's scale with the best F1 on the other subjects
  double f1_others = 0.0;  ///< that F1
  OnlineScore held_out;    ///< this subject's sessions at that scale
};

struct Calibration {
  std::vector<SubjectCalibration> subjects;  ///< by subject name
  OnlineScore pooled;                        ///< the held-out scores pooled, finalised
  /// The grid's scale with the best F1 over every subject's sessions (ties: the smaller): what
  /// a lab puts in its config; `pooled` estimates how well it carries to a new subject.
  double scale_all = 0.0;
  OnlineScore all;  ///< every session at scale_all, finalised
};

/// Per-lab threshold calibration, measured honestly: for each subject the threshold scale of
/// `grid` with the best F1 on the other subjects' sessions is applied to its own (ties: the
/// smaller scale). Throws BisectorError with fewer than two subjects or an empty grid.
Calibration calibrate_by_subject(const std::vector<ReplayedSession>& sessions, const std::string& db,
                                 const PipelineConfig& cfg, const std::vector<double>& grid);

/// A class's best template alignment over a true segment's frames.
struct ClassDistance {
  std::string label;
  double distance = 0.0;            ///< +inf when no template aligns within the stretch bounds
  int64_t clip = 0;                 ///< the template's clip
  std::optional<double> threshold;  ///< the class's threshold, if it has one
};

struct SegmentExplanation {
  std::string file;
  TruthSegment segment;
  size_t frames = 0;                   ///< valid feature frames inside it (with the margin)
  std::vector<ClassDistance> classes;  ///< by label
};

/// For every true segment: each class's best aligned distance over the valid frames inside it
/// (+- `margin` s) against its threshold: why a segment was missed or confused.
std::vector<SegmentExplanation> explain(const std::vector<ReplayedSession>& sessions, SetupCache& setups,
                                        double margin = 0.5);

}  // namespace bisector::recognizer
