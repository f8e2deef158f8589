// Every tunable constant of the pipeline, from config/pipeline/default.toml. Each stage reads
// its own section; defaults are the paper's values where it gives one.
#pragma once

#include <bisector/result.h>

#include <string>

namespace bisector {

struct SamplingConfig {
  double body_samples_per_m2 = 1000.0;  ///< uniform density on the bone cylinders
  int object_samples = 1000;            ///< area-uniform samples on the object mesh
  uint64_t seed = 1;                    ///< sampling is deterministic for a given seed
};

struct IbsConfig {
  double shell_radius_factor = 2.0;    ///< shell sphere radius / scene bounding-box diagonal
  double shell_sites_fraction = 0.1;   ///< shell sites = fraction * (body + object samples, culled or not)
  int shell_sites_min = 200;
  bool cull = true;                    ///< leave out body and object samples that cannot weigh
  double cull_weight = 1e-4;           ///< ... whose best w_distance is below this times the frame's best
  double jitter = 1e-6;                ///< m, breaks perfectly regular sample grids
};

struct FeatureConfig {
  double distance_exponent = 20.0;  ///< n in w_distance = (1 - d/D)^n  (paper eq. 3)
  double angle_limit_deg = 45.0;    ///< w_angle = 1 - theta/limit, 0 beyond (paper eq. 2)
  int levels = 4;                   ///< N, levels used by d_multi (paper eq. 4)
  std::string normalisation = "sum";  ///< "sum": each V^r divided by its sum; "none"
  double w1 = 0.05;                 ///< weight of d_multi in d (paper eq. 5)
  double w2 = 0.95;                 ///< weight of d_PFH in d
  /// Weight of d_pos, the L1 distance of the object's body-relative positions (in body sizes),
  /// in the live recognizer's frame distance: d = w1 d_multi + w2 d_PFH + w3 d_pos. Not in the
  /// paper: 0 (the default) is its eq. 5; recognizer::kPositionWeight (0.02) runs the live
  /// recognizer on the extended method's distance (multi_pfh_rel), which retrieves real motion
  /// better but recognised it worse online (docs/real-motion.md).
  double w3 = 0.0;
  int pfh_samples = 1000;           ///< points sampled on the IBS for its PFH
};

struct KeyframeConfig {
  double threshold = 0.05;  ///< on d_multi, farthest-point insertion stops below it (§4.1; the paper: 0.15)
};

struct DtwConfig {
  double window_fraction = 0.0;  ///< Sakoe-Chiba band as a fraction of the longer side; 0 = none
};

struct RecognizerConfig {
  double threshold_scale = 0.85;   ///< multiplies each class's threshold from the database (default.toml says why 0.85)
  double override_threshold = 0.0; ///< > 0: one threshold for every class, ignoring the database
  double min_duration = 0.3;       ///< s, shorter matches are not emitted
  double min_stretch = 0.5;        ///< stream gap / clip gap between key-frames, at least
  double max_stretch = 2.0;        ///< ... at most
  double stretch_slack = 0.3;      ///< s, added to each gap's allowed range either way
  double stretch_penalty = 0.002;  ///< per |ln(stream gap / clip gap)|, in frame-distance units
  double settle = 0.3;             ///< s without a better match before it is final
  double max_wait = 10.0;          ///< s after settling: final even if a longer match might still beat it
};

struct LiveConfig {
  double feature_rate = 30.0;   ///< Hz, frames per second given to the feature stage live
  int feature_threads = 0;      ///< 0 = hardware concurrency
  int queue_frames = 64;        ///< bound of each queue between stages
  int hold_frames = 6;          ///< a missing sensor holds its last pose this many frames
  double volume_half_extent = 5.0;  ///< m, poses farther from the origin are out of volume
};

struct PipelineConfig {
  SamplingConfig sampling;
  IbsConfig ibs;
  FeatureConfig feature;
  KeyframeConfig keyframes;
  DtwConfig dtw;
  RecognizerConfig recognizer;
  LiveConfig live;
  std::string source;
};

/// Parses a pipeline config; unknown keys and out-of-range values are errors naming the key.
Result<PipelineConfig> parse_pipeline_config(const std::string& toml_text, const std::string& source);
Result<PipelineConfig> load_pipeline_config(const std::string& path);
/// `toml_text` (a pipeline config; empty: none) with `[table] key = value` set, as TOML text,
/// checked to parse as a pipeline config (an unknown key or a value out of range is an error
/// naming it). The other keys are kept, their comments are not. A calibration's result goes to
/// a config this way (`bisector eval-online --calibrate-by-subject --write-config`).
Result<std::string> with_config_value(const std::string& toml_text, const std::string& source,
                                      const std::string& table, const std::string& key, double value);
/// The bundled config/pipeline/default.toml (throws BisectorError if broken).
PipelineConfig default_pipeline_config();

}  // namespace bisector
