// The synthetic labelled interaction dataset: clip specifications, the generator (procedural
// body motion + object physics + sensor realism -> a Session), the paper's 185-clip dataset
// with its manifest, and long continuous sessions for the online recognizer.
// docs/synthetic-dataset.md describes the motion model, the classes and the (object, class)
// table.
#pragma once

#include <bisector/replay/session.h>
#include <bisector/synth/subject.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::synth {

/// The paper's four classes plus "others".
enum class InteractionClass : uint8_t { pick_up = 0, put_down, hold, step_over, other };
inline constexpr int kClassCount = 5;
/// "pick_up", "put_down", "hold", "step_over", "other" (the annotation labels).
std::string_view class_label(InteractionClass c);
/// The class of a label; throws BisectorError for an unknown one.
InteractionClass class_from_label(std::string_view label);

/// How the sensors misbehave (magnetic trackers: noise, dropouts, distortion flags).
struct SensorRealism {
  double position_sigma = 0.0006;   ///< m, per axis (about 1 mm of 3-D error)
  double angle_sigma_deg = 0.12;    ///< per axis (about 0.2 deg of 3-D error)
  double dropout_rate = 0.03;       ///< dropout bursts per sensor per second
  double dropout_frames = 3.0;      ///< mean burst length, frames
  double distortion_rate = 0.015;   ///< distortion episodes per sensor per second
  double distortion_seconds = 0.3;  ///< mean episode length
  double distortion_bias = 0.004;   ///< m, extra position error while distorted
  /// Calibration offsets: each sensor sits off where the rig's sensor-to-bone offset says (it
  /// slipped on the strap, or was calibrated in a slightly different pose), by N(0, sigma) per
  /// axis, drawn once per sensor and clip. The recorded rig keeps the nominal offsets, as a
  /// real calibration file would.
  double slip_sigma = 0.008;        ///< m, per axis
  double slip_angle_sigma_deg = 2.0;  ///< per axis
  /// Field distortion growing with the distance r from the transmitter (at `source`): beyond
  /// `distortion_free_radius`, a position error of distortion_gain * (r - r0)^2 along the radial
  /// direction and an orientation error of distortion_angle_gain_deg * (r - r0)^2 about a fixed
  /// axis per sensor (magnetic trackers degrade with the 4th power of range; near metal,
  /// sooner).
  Eigen::Vector3d source{0.0, 0.0, 1.0};
  double distortion_free_radius = 1.0;     ///< m
  double distortion_gain = 0.004;          ///< m per m^2 beyond the free radius
  double distortion_angle_gain_deg = 0.5;  ///< degrees per m^2 beyond the free radius
  double time_jitter = 0.0005;             ///< s, host-time jitter of a device frame (sigma, clamped to 4 sigma)
};

/// Between-subject variation of the default dataset's bodies (SubjectSpec::proportions, girth).
inline constexpr double kProportionSigma = 0.04;
inline constexpr double kGirthSigma = 0.08;

/// What the default dataset varies beyond the paper's make-up, so that the synthetic database
/// spans what real rigs vary (docs/real-motion.md). Both on by default.
struct Variation {
  bool shape = true;    ///< per-subject segment proportions and girth
  bool sensors = true;  ///< sensor slip, distortion growing with range, timing jitter
  /// Bins also carried at the side in one hand (pick_side, carry_side, put_side, cycled with
  /// the front carry). Off by default: on the real-motion benchmark it did not bring the real
  /// side carry's clips to the top and it made the synthetic evaluation harder
  /// (docs/real-motion.md).
  bool side_carry = false;
};
/// SensorRealism with the `Variation::sensors` terms off (the generator before issue 13).
SensorRealism without_sensor_variation(SensorRealism r);

/// Everything that determines one clip (the same spec gives the same bytes).
struct ClipSpec {
  std::string id = "clip_000";
  InteractionClass cls = InteractionClass::pick_up;
  std::string object = "box";
  std::string variant;             ///< motion variant ("floor", "carry_front", "sit", ...)
  SubjectSpec subject;
  double speed = 1.0;              ///< 0.7..1.4: durations are divided by it
  double amplitude = 1.0;          ///< 0.8..1.2: how far, high or wide the motion goes
  double start_yaw_deg = 0.0;      ///< initial heading in the world
  double approach_deg = 0.0;       ///< bearing of the interaction stance from that heading
  double approach_dist = 0.0;      ///< m walked to the stance (0: already there)
  double object_offset = 0.0;      ///< m, sideways offset of the object from straight ahead
  double object_spin_deg = 0.0;    ///< extra yaw of a round or two-fold symmetric object
  bool two_hands = true;           ///< two-handed grasp (forced by the object where needed)
  bool squat = false;              ///< squat (knees) instead of bending (back)
  bool on_table = false;           ///< the object rests on a table top (small objects)
  double rate = 120.0;             ///< Hz
  uint64_t seed = 1;               ///< sensor noise and small motion variations
  SensorRealism realism;
};

/// A generated clip: the session (header, samples, annotations) and the true per-frame state.
struct SynthClip {
  ClipSpec spec;
  replay::Session session;
  std::vector<FrameTruth> truth;   ///< one per device frame
  double max_penetration = 0.0;    ///< m, the generator's own check (bone axes vs object)
  int attempts = 1;                ///< plans tried until the motion was collision-free
  double max_grip_miss = 0.0;      ///< m, the worst FrameTruth::grip_miss
};

/// Generates one clip in memory. Throws BisectorError for an unknown object or variant.
SynthClip simulate_clip(const ClipSpec& spec);
/// Just the session of simulate_clip().
replay::Session generate_clip(const ClipSpec& spec);
/// Writes a session with SessionWriter (header, samples, annotations).
void write_session(const std::string& path, const replay::Session& s);

/// One (object, class) cell of the default dataset's assignment table.
struct TableCell {
  std::string object;
  InteractionClass cls;
  int count;
};
/// The table: its rows sum to Table 1's per-object counts, its columns to the paper's
/// per-class counts (39 / 33 / 34 / 18 / 61), 185 in all.
const std::vector<TableCell>& dataset_table();
/// The motion variants a class offers for an object (cycled through by the dataset).
std::vector<std::string> variants_for(const std::string& object, InteractionClass cls, bool side_carry = false);

/// The clips of the default dataset: n = 185 gives exactly the table; fewer takes an evenly
/// spread subset, more repeats the table with fresh parameters.
std::vector<ClipSpec> default_dataset_specs(uint64_t seed = 1, int n = 185, double rate = 120.0,
                                           Variation variation = {});

struct DatasetOptions {
  uint64_t seed = 1;
  int clips = 185;
  double rate = 120.0;
  int threads = 2;  ///< worker threads (the output does not depend on it)
  Variation variation;
};

/// One manifest row.
struct ManifestRow {
  ClipSpec spec;
  std::string file;     ///< session file name, relative to the dataset directory
  double duration = 0;  ///< s
  double segment_start = 0, segment_end = 0;
  size_t samples = 0;
  double max_penetration = 0;  ///< m, the generator's own check (SynthClip::max_penetration)
  double max_grip_miss = 0;    ///< m, SynthClip::max_grip_miss
  int attempts = 1;            ///< plans tried (SynthClip::attempts)
};
struct DatasetReport {
  std::vector<ManifestRow> rows;
  double session_seconds = 0;  ///< recorded time generated
  uint64_t bytes = 0;
};
/// Writes dir/<id>.bsn for every clip, dir/manifest.tsv and dir/manifest.json.
/// `progress(done, total)` is called from the calling thread.
DatasetReport generate_dataset(const std::string& dir, const DatasetOptions& opts,
                               const std::function<void(int, int)>& progress = {});
std::string manifest_tsv(const std::vector<ManifestRow>& rows);
std::string manifest_json(const std::vector<ManifestRow>& rows);

/// Long sessions: several interactions with one object, with idle standing and walking
/// between them; the object stays where it was put. Annotations hold the true segments.
struct ContinuousOptions {
  uint64_t seed = 1;
  int sessions = 1;
  int interactions = 6;  ///< per session
  double rate = 120.0;
  std::string object;    ///< empty: a different object per session
  Variation variation;
};
SynthClip simulate_continuous(const ContinuousOptions& opts, int session_index);
/// Writes dir/continuous_<k>.bsn and dir/continuous.tsv (the segments). Returns the paths.
std::vector<std::string> generate_continuous(const std::string& dir, const ContinuousOptions& opts);

}  // namespace bisector::synth
