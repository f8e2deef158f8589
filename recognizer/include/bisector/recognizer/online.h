// The online recognizer: incremental key-frames over the feature stream (the streaming form
// of §4.1) and subsequence DTW against every database clip in the manner of SPRING (Sakurai,
// Faloutsos, Yamamuro 2007), grouped into one InteractionEvent per interaction.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace bisector::recognizer {

/// One stream key-frame: a feature and when it happened.
struct KeyFrame {
  double time = 0.0;
  uint64_t frame_no = 0;
  pipeline::FrameFeature feature;
};

/// A labelled database clip as the online recognizer sees it.
struct Template {
  int64_t clip_id = 0;
  std::string label;
  std::string object;
  std::vector<pipeline::FrameFeature> keyframes;
};

/// One recognised interaction.
struct InteractionEvent {
  std::string label;
  std::string object;       ///< the best clip's object
  double start_time = 0.0;  ///< s, stream (recording) time of the first matched key-frame
  double end_time = 0.0;    ///< s, of the last matched key-frame
  double emitted_at = 0.0;  ///< s, stream time when the recognizer was sure
  double distance = 0.0;    ///< DTW distance per template key-frame
  double score = 0.0;       ///< distance / class threshold (< 1; lower is better)
  int64_t best_clip = 0;
  uint64_t start_frame = 0, end_frame = 0;
  std::vector<KeyFrame> keyframes;  ///< the stream key-frames of the match
};

/// Incremental key-frame selection: a valid frame becomes a key-frame when its d_multi to
/// every key-frame of the last `window` seconds exceeds the threshold. With a window as long
/// as a clip this selects, for a clip, about as many key-frames as the offline farthest-point
/// selection (tests/recognizer/test_online_keyframes.cpp checks it on the dataset).
class OnlineKeyframes {
 public:
  OnlineKeyframes(const KeyframeConfig& kcfg, const FeatureConfig& fcfg, double window = 4.0);
  /// Returns the frame as a key-frame if it is one.
  std::optional<KeyFrame> push(const pipeline::FrameFeature& f);
  uint64_t invalid() const { return invalid_; }
  uint64_t count() const { return count_; }

 private:
  KeyframeConfig kcfg_;
  FeatureConfig fcfg_;
  double window_;
  std::vector<KeyFrame> recent_;
  uint64_t invalid_ = 0, count_ = 0;
};

/// SPRING over one template: one column of the warping matrix per stream key-frame, with the
/// start of every cell's best path carried along. d(t,0) = 0 lets a match start anywhere.
class SpringMatcher {
 public:
  struct Match {
    double distance = 0.0;  ///< accumulated cost / template length
    size_t start = 0, end = 0;  ///< stream key-frame indices (inclusive)
  };
  SpringMatcher(const Template* tpl, double threshold);
  /// Feeds stream key-frame number `t` (0, 1, 2, ...) with its cost to every template frame.
  /// Returns a match that has become final (no extension can improve it), if any.
  std::optional<Match> step(size_t t, const std::vector<double>& cost_column);
  /// Reports the pending best match now (no more key-frames will extend it: the stream went
  /// idle or ended), if there is one under the threshold.
  std::optional<Match> flush();
  const Template& tpl() const { return *tpl_; }
  double threshold() const { return threshold_; }
  /// The best normalised distance of a path ending at the template's end right now.
  double current() const;

 private:
  const Template* tpl_;
  double threshold_;       ///< on the normalised distance
  std::vector<double> d_;  ///< d(t, i), i = 1..m (index i-1)
  std::vector<size_t> s_;
  double dmin_ = std::numeric_limits<double>::infinity();  ///< raw
  size_t ts_ = 0, te_ = 0;
  bool have_t_ = false;
};

/// Subsequence-DTW distance (as SpringMatcher, per template key-frame) of `tpl` against
/// the whole sequence `stream`: the best match anywhere in it. Used for thresholds.
double subsequence_distance(const std::vector<pipeline::FrameFeature>& stream,
                            const std::vector<pipeline::FrameFeature>& tpl,
                            const FeatureConfig& cfg);

/// Per-class thresholds from the database: for each clip, its nearest same-class clip's
/// subsequence distance; a class's threshold is the `quantile` of those, times `scale`.
std::map<std::string, double> class_thresholds(const std::vector<Template>& templates,
                                               const FeatureConfig& cfg, double quantile = 0.9,
                                               double scale = 1.0);

struct RecognizerOptions {
  double idle_close = 0.35;   ///< s without a new key-frame: pending matches become final
  double settle = 0.15;       ///< s after a group's end before it is emitted
  double min_duration = 0.3;  ///< s, shorter matches are ignored
  double keyframe_window = 4.0;
  bool emit_other = false;    ///< emit matches of the "other" class (distractors) as events
};

/// A live snapshot for the console line.
struct Candidate {
  std::string label;
  double score = 0.0;
  int64_t clip = 0;
};

class OnlineRecognizer {
 public:
  /// `thresholds` maps class to its threshold on the normalised distance; classes missing from
  /// it are never emitted.
  OnlineRecognizer(std::vector<Template> templates, std::map<std::string, double> thresholds,
                   const PipelineConfig& cfg, RecognizerOptions opts = {});
  /// Feeds one feature frame (in time order); returns the events that became final.
  std::vector<InteractionEvent> push(const pipeline::FrameFeature& f);
  /// End of stream: everything pending becomes final.
  std::vector<InteractionEvent> finish();
  std::optional<Candidate> best_candidate() const;
  uint64_t keyframes() const { return kf_.count(); }
  uint64_t invalid_frames() const { return kf_.invalid(); }
  const std::map<std::string, double>& thresholds() const { return thresholds_; }

 private:
  struct Pending {
    const SpringMatcher* m;
    SpringMatcher::Match match;
    double start_time, end_time, ratio;
  };
  void collect(const SpringMatcher& m, const SpringMatcher::Match& match);
  void emit_ready(double now, bool all, std::vector<InteractionEvent>& out);
  void trim_history();

  std::vector<Template> templates_;
  std::map<std::string, double> thresholds_;
  PipelineConfig cfg_;
  RecognizerOptions opts_;
  OnlineKeyframes kf_;
  std::vector<SpringMatcher> matchers_;
  std::vector<KeyFrame> history_;  ///< stream key-frames (index = t - history_base_)
  size_t history_base_ = 0;
  size_t t_ = 0;                   ///< next stream key-frame index
  double last_kf_time_ = -1e300, now_ = 0.0;
  bool idle_flushed_ = true;
  std::vector<Pending> pending_;
  double last_emitted_end_ = -1e300;
};

}  // namespace bisector::recognizer
