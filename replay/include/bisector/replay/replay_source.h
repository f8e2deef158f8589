// The replay source: a recorded session played back through the Source interface, with its
// original timing scaled by a factor (1 = real time, 0 = as fast as the consumer reads).
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/replay/session.h>

#include <memory>
#include <string>
#include <utility>

namespace bisector::replay {

struct ReplayOptions {
  double factor = 1.0;  ///< playback speed: 1 real time, 2 twice as fast, 0 as fast as possible
  /// s into the recording (after its first sample's host_time) to start at (< 0: the
  /// beginning). Samples with start <= t - first < end are played.
  double start = -1.0;
  double end = -1.0;  ///< s into the recording to stop at (< 0: the end)
  /// Start again at `start` after `end`. host_time and device_time keep increasing (each
  /// pass is shifted by the span end - start, or last - first + one frame period without an
  /// end), and frame_no by the pass's frame count, so downstream sees one continuous stream.
  bool loop = false;
  size_t batch = 64;  ///< at most this many samples per read()
  /// Present the replay as a live device (is_live() true): the pipeline then treats it as
  /// hardware, decimating frames to the feature rate and dropping (and counting) frames its
  /// workers cannot keep up with, instead of making the source wait. For rehearsing a rig's
  /// timing (factor 1) and for bench_live. The source itself still never skips a sample.
  bool live = false;
};

/// Checks options (factor finite and >= 0, start < end when both are set, batch > 0).
Status validate(const ReplayOptions& opts);

class ReplaySource : public drivers::Source {
 public:
  /// Reads `path` (salvaging a damaged tail, which is logged). Throws BisectorError if the
  /// file cannot be read at all.
  ReplaySource(const std::string& path, ReplayOptions opts = {});
  /// Plays a session already in memory; `origin` names it in describe(). Throws
  /// BisectorError for invalid options.
  ReplaySource(std::shared_ptr<const Session> session, ReplayOptions opts = {},
               std::string origin = "memory");
  ~ReplaySource() override;

  std::string describe() const override;
  bool is_live() const override;
  std::optional<RigConfig> rig() const override;
  double nominal_rate() const override;
  /// The session's metadata and its annotations (all of them, whatever start/end play).
  drivers::StreamInfo stream_info() const override;
  drivers::ReadStatus read(drivers::SampleBatch& out, std::chrono::milliseconds timeout) override;
  void stop() override;
  double now() const override;
  drivers::SourceStats stats() const override;

  const Session& session() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Parses "replay:FILE[?factor=F&start=S&end=E&loop=1&batch=N&live=1]" (the "replay:" prefix
/// optional; the query starts at the last '?'). Errors name the spec and the bad key.
Result<std::unique_ptr<ReplaySource>> open_replay(const std::string& spec);
/// Just the parsing half of open_replay: the file name and options of a spec.
Result<std::pair<std::string, ReplayOptions>> parse_replay_spec(const std::string& spec);

}  // namespace bisector::replay
