// The online recognizer: every database clip's key-frames (§4.1) aligned, in order and with
// bounded time stretch, against the feature stream as it arrives (a subsequence form of the
// paper's key-frame DTW, §4.2), matches grouped into one InteractionEvent per interaction.
// Incremental key-frames over the stream (the streaming form of §4.1) are counted and shown.
#pragma once

#include <bisector/pipeline/feature.h>
#include <bisector/pipeline_config.h>

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <tuple>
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
  /// s, when each key-frame happened (any clock; only differences are used). Empty: the
  /// key-frames are taken as evenly spread over [start, end].
  std::vector<double> keyframe_times;
  double start = 0.0, end = 0.0;  ///< s, the labelled segment, on the key-frames' clock
};

/// One recognised interaction.
struct InteractionEvent {
  std::string label;
  std::string object;       ///< the best clip's object
  double start_time = 0.0;  ///< s, stream (recording) time: the segment's estimated start
  double end_time = 0.0;    ///< ... and end (the matched key-frames, extended as in the clip)
  double emitted_at = 0.0;  ///< s, stream time when the recognizer was sure
  double distance = 0.0;    ///< mean frame distance (eq. 5) of the aligned key-frames
  double score = 0.0;       ///< distance / class threshold (< 1; lower is better)
  int64_t best_clip = 0;
  uint64_t start_frame = 0, end_frame = 0;
  std::vector<KeyFrame> keyframes;  ///< key-frames of the stream's frames in the event (§4.1)
};

/// Incremental key-frame selection: a valid frame becomes a key-frame when its d_multi to
/// every key-frame of the last `window` seconds exceeds the threshold. The live pipeline
/// counts them and shows them; events carry the offline selection over their own frames.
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

/// When each of a template's key-frames happened: its keyframe_times, or (without them) the
/// key-frames spread evenly over its segment.
std::vector<double> keyframe_times_of(const Template& t);

/// How far an alignment may stretch a template in time.
struct AlignOptions {
  double min_stretch = 0.5;  ///< stream gap / template gap between consecutive key-frames, at least
  double max_stretch = 2.0;  ///< ... at most
  double slack = 0.3;        ///< s, added to every gap's allowed range either way
  /// Added to an alignment's total cost per gap: this times |ln(stream gap / template gap)|
  /// (a DTW slope penalty). Where frames look alike (holding still) it keeps the template's
  /// pace, so the estimated segment keeps its length. In frame-distance units (eq. 5).
  double stretch_penalty = 0.0;
};

/// Aligns a template's key-frames, in order, with frames of the stream as they arrive: key-frame
/// i is matched to one stream frame t_i, t_0 <= t_1 <= ... , each gap t_i - t_(i-1) within the
/// template's gap stretched by [min_stretch, max_stretch] (+- slack). The cost of an alignment
/// is the mean frame distance of its pairs. Every stream frame is a candidate (not only the
/// stream's key-frames): the template's key-frames find the stream frames most like them, so
/// the stream needs no key-frame selection of its own that agrees with the offline one.
/// Dynamic programming over time, O(m * frames in one gap) per frame.
class KeyframeAligner {
 public:
  struct Alignment {
    double distance = 0.0;               ///< mean frame distance of the m pairs
    double first_time = 0.0, last_time = 0.0;  ///< s, the frames matched to the first and last key-frame
    double start = 0.0, end = 0.0;       ///< s, the segment estimated from the template's margins
  };
  KeyframeAligner(const Template* tpl, const AlignOptions& opts = {});
  /// Feeds the next stream frame at `time` with `cost[i]` its distance to key-frame i. Returns
  /// the best alignment whose last key-frame is matched to this frame, if one is possible.
  std::optional<Alignment> push(double time, const std::vector<double>& cost);
  /// Whether a path still in progress, whose first key-frame was matched at or before
  /// `started_by`, could still end with a mean distance below `distance`.
  bool could_improve(double distance, double started_by) const;
  const Template& tpl() const { return *tpl_; }
  /// The longest the stream may take for the template (s).
  double max_span() const { return max_span_; }

 private:
  struct Column {
    double time;
    std::vector<double> D;      ///< best total cost with key-frame i matched to this frame
    std::vector<double> first;  ///< time of the frame matched to key-frame 0 on that path
  };
  const Template* tpl_;
  AlignOptions opts_;
  double penalty(size_t i, double dt) const;
  std::vector<double> gap_, gap_lo_, gap_hi_;  ///< template gap and allowed stream gap before key-frame i (i >= 1)
  double max_gap_ = 0.0, max_span_ = 0.0;
  double lead_ = 0.0, tail_ = 0.0, span_ = 0.0;  ///< template margins and key-frame span (s)
  std::deque<Column> cols_;
};

/// The best alignment cost of `tpl` anywhere in a sequence of frames with times (offline, the
/// same rules as KeyframeAligner). Infinity when no alignment fits.
double aligned_distance(const Template& tpl, const std::vector<pipeline::FrameFeature>& frames,
                        const std::vector<double>& times, const FeatureConfig& cfg,
                        const AlignOptions& opts = {});

/// Per-class thresholds from the database. For each clip, the aligned distance (another
/// clip's key-frames as the stream) to its nearest same-class clip, W, and to its nearest
/// clip of another class, B. A class's threshold lies between its spread and its neighbours:
/// sqrt(W_q * B_(1-q)) with W_q the `quantile` of its W and B_(1-q) the 1-quantile of its B
/// (W_q alone when the classes overlap), times `scale`. Classes with one clip get none (never
/// emitted).
std::map<std::string, double> class_thresholds(const std::vector<Template>& templates,
                                               const FeatureConfig& cfg, double quantile = 0.9,
                                               double scale = 1.0, const AlignOptions& opts = {});

struct RecognizerOptions {
  double settle = 0.3;        ///< s without a better alignment before a match is final
  double max_wait = 1e9;      ///< s after settling, final even if a path in progress might still beat it
  double min_duration = 0.3;  ///< s, shorter matches are ignored
  double keyframe_window = 4.0;
  double history = 120.0;     ///< s of feature frames kept for the events' key-frames
  bool emit_other = false;    ///< emit matches of the "other" class (distractors) as events
  /// A candidate is the provisional label while its score (distance / threshold) is below this.
  double provisional_limit = 2.0;
  AlignOptions align;
};

/// A live snapshot for the console line and the monitor: the best alignment of a class's
/// templates ending at the newest frame.
struct Candidate {
  std::string label;
  double score = 0.0;      ///< distance / threshold (+inf: no alignment yet)
  int64_t clip = 0;        ///< the template's clip
  double threshold = 0.0;  ///< the class's threshold on the aligned distance
  double distance() const { return score * threshold; }
};

/// The label of the ongoing interaction before any event is final: from `time` on, the best
/// alignment ending at the newest frame is of `label` (empty: none within the provisional
/// limit). Reported when it changes.
struct ProvisionalLabel {
  double time = 0.0;   ///< s, stream time of the frame it changed at
  std::string label;   ///< empty: nothing under the limit
  double score = 0.0;  ///< distance / class threshold of that alignment
  int64_t clip = 0;
};

class OnlineRecognizer {
 public:
  /// `thresholds` maps class to its threshold on the aligned distance; classes missing from
  /// it are never emitted.
  OnlineRecognizer(std::vector<Template> templates, std::map<std::string, double> thresholds,
                   const PipelineConfig& cfg, RecognizerOptions opts = {});
  /// Feeds one feature frame (in time order); returns the events that became final.
  std::vector<InteractionEvent> push(const pipeline::FrameFeature& f);
  /// End of stream: everything pending becomes final.
  std::vector<InteractionEvent> finish();
  std::optional<Candidate> best_candidate() const;
  /// Per class with a threshold, its best candidate now (score +inf while none of its templates
  /// aligns), in label order.
  std::vector<Candidate> class_candidates() const;
  /// Changes of the provisional label since the last call (in time order), then cleared.
  std::vector<ProvisionalLabel> take_provisional();
  /// The provisional label now (empty label: none).
  const ProvisionalLabel& provisional() const { return provisional_; }
  uint64_t keyframes() const { return kf_.count(); }
  uint64_t invalid_frames() const { return kf_.invalid(); }
  const std::map<std::string, double>& thresholds() const { return thresholds_; }

 private:
  struct Track {
    KeyframeAligner aligner;
    double threshold;
    std::optional<KeyframeAligner::Alignment> active;  ///< best under threshold, not yet final
    double last_ratio = std::numeric_limits<double>::infinity();
  };
  struct Pending {
    const Track* track;
    KeyframeAligner::Alignment a;
    double ratio;
  };
  void finalise(Track& tr);
  void emit_ready(double now, bool all, std::vector<InteractionEvent>& out);
  InteractionEvent make_event(const Pending& p, double now) const;

  std::vector<Template> templates_;
  std::map<std::string, double> thresholds_;
  PipelineConfig cfg_;
  RecognizerOptions opts_;
  OnlineKeyframes kf_;
  std::vector<Track> tracks_;
  std::deque<pipeline::FrameFeature> history_;  ///< valid feature frames of the last opts.history s
  double now_ = 0.0;
  std::vector<Pending> pending_;
  double max_span_ = 0.0;  ///< s, the longest any template's alignment may take
  std::vector<std::tuple<std::string, double, double>> emitted_;  ///< label, start, end of emitted matches
  ProvisionalLabel provisional_;
  std::vector<ProvisionalLabel> provisional_changes_;
  void update_provisional();
};

}  // namespace bisector::recognizer
