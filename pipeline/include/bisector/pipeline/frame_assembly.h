// Frame assembly: groups the sensors of one device frame into a RigFrame through the rig's
// calibration (sensor-to-bone offsets), holds a briefly missing sensor's last pose, and
// rejects NaN and out-of-volume poses, counting everything it does.
#pragma once

#include <bisector/pipeline_config.h>
#include <bisector/rig.h>
#include <bisector/sample.h>

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

namespace bisector::pipeline {

struct AssemblyStats {
  uint64_t samples = 0;
  uint64_t frames = 0;          ///< frames emitted
  uint64_t invalid_frames = 0;  ///< emitted with some bone or the object not valid
  uint64_t held = 0;            ///< sensor readings filled in from the last pose
  uint64_t rejected = 0;        ///< NaN / non-unit / out-of-volume poses
  uint64_t unknown_sensor = 0;  ///< samples from sensor ids the rig does not know
  uint64_t late = 0;            ///< samples for a frame already emitted
};

class FrameAssembler {
 public:
  FrameAssembler(const RigConfig& rig, const LiveConfig& cfg);
  /// Feeds one sample; frames completed by it are appended to `out` in frame order.
  void push(const SensorSample& s, std::vector<RigFrame>& out);
  /// Emits the frame still being assembled.
  void finish(std::vector<RigFrame>& out);
  const AssemblyStats& stats() const { return stats_; }

 private:
  struct SensorState {
    Pose last;
    bool have = false;
    int missing_run = 0;
  };
  void emit(std::vector<RigFrame>& out);
  bool accept(const SensorSample& s) const;

  RigConfig rig_;
  LiveConfig cfg_;
  std::vector<uint16_t> ids_;
  std::map<uint16_t, SensorState> state_;
  std::map<uint16_t, SensorSample> current_;  // readings of the frame being assembled
  std::optional<uint64_t> current_frame_;
  double current_time_ = 0.0;
  AssemblyStats stats_;
};

/// All frames of a sample stream (a session's samples), assembled as above.
std::vector<RigFrame> assemble_frames(const std::vector<SensorSample>& samples,
                                      const RigConfig& rig, const LiveConfig& cfg = {});

}  // namespace bisector::pipeline
