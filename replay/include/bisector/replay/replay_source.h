// The replay source: a recorded session played back through the Source interface, with its
// original timing scaled by a factor (1 = real time, 0 = as fast as the consumer reads).
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/replay/session.h>

#include <memory>
#include <string>

namespace bisector::replay {

struct ReplayOptions {
  double factor = 1.0;     ///< playback speed: 1 real time, 2 twice as fast, 0 as fast as possible
  double start = -1.0;     ///< s of recording time to start at (< 0: the beginning)
  double end = -1.0;       ///< s to stop at (< 0: the end)
  bool loop = false;       ///< start again at `start` after `end` (host_time keeps increasing)
  size_t batch = 64;       ///< at most this many samples per read()
};

class ReplaySource : public drivers::Source {
 public:
  /// Reads `path` (salvaging a damaged tail, which is logged). Throws BisectorError if the
  /// file cannot be read at all.
  ReplaySource(const std::string& path, ReplayOptions opts = {});
  ReplaySource(std::shared_ptr<const Session> session, ReplayOptions opts = {});
  ~ReplaySource() override;

  std::string describe() const override;
  bool is_live() const override { return false; }
  std::optional<RigConfig> rig() const override;
  double nominal_rate() const override;
  drivers::ReadStatus read(drivers::SampleBatch& out, std::chrono::milliseconds timeout) override;
  void stop() override;
  double now() const override;
  drivers::SourceStats stats() const override;

  const Session& session() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Parses "replay:FILE[?factor=F&start=S&end=E&loop=1]" (the "replay:" prefix optional).
Result<std::unique_ptr<ReplaySource>> open_replay(const std::string& spec);

}  // namespace bisector::replay
