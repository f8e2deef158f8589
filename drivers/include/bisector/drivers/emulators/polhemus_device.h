// An emulated Polhemus Liberty-class tracker: the device side of the protocol (commands in,
// replies and binary records out), independent of how bytes travel. The pty runner
// (pty_device.h) and the umockdev USB test harness put it behind real transports. It can
// inject garbage, stall its output, drop frames, and wedge until a given reset level.
#pragma once

#include <bisector/drivers/polhemus/records.h>
#include <bisector/result.h>
#include <bisector/sample.h>

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace bisector::drivers::emulators {

/// The pose of station `station` (1-based) at device frame `frame`, metres and
/// world-from-sensor; nullopt reports the sensor out of range.
using Motion = std::function<std::optional<Pose>(int station, uint64_t frame)>;
/// A smooth synthetic motion: each station on its own slow circle, turning about +Z.
Motion default_motion();

/// Recorded samples (a session's: replay/session_playback.h) as what an emulated device
/// streams: the recording's distinct frame numbers, in order, become the device frames,
/// looping (device frame f shows recorded frame f mod `frames`); station s (CAN index s - 1)
/// streams sensor s - 1. A sample that is not ok, or a sensor absent from a frame, reads as
/// out of range; a NaN pose is an error.
struct Playback {
  Motion motion;
  uint64_t frames = 0;        ///< distinct recorded frames
  uint32_t station_mask = 0;  ///< bit s - 1 set for every sensor s - 1 in the recording
  int sensors = 0;            ///< highest sensor id + 1
  double rate = 240.0;        ///< Hz, frame rate to stream at
};
/// Errors (naming `where` and the sensor) for no samples or a sensor id above 15 (a Polhemus
/// has 16 stations, the CAN hub 16 sensors).
Result<Playback> playback_from_samples(const std::vector<SensorSample>& samples, double rate,
                                       const std::string& where);

struct EmulatedPolhemusOptions {
  polhemus::Family family = polhemus::Family::liberty;
  uint32_t stations = 0xffff;  ///< active station mask (bit i = station i + 1)
  double rate = 240.0;         ///< Hz
  double boot_seconds = 0.3;   ///< silent after ^Y
  Motion motion;               ///< default_motion() if empty
};

/// A Liberty streaming `p`: its stations, rate and motion.
EmulatedPolhemusOptions polhemus_options(const Playback& p);

class EmulatedPolhemus {
 public:
  explicit EmulatedPolhemus(EmulatedPolhemusOptions opts = {});

  /// Host-to-device bytes arriving at time `t` (s, any monotonic clock).
  void receive(std::span<const uint8_t> bytes, double t);
  /// Device-to-host bytes due by time `t`.
  std::vector<uint8_t> poll(double t);

  // Faults.
  void inject_garbage(size_t n);              ///< n random bytes before the next record
  void stall(double t_from, double seconds);  ///< no output in [t_from, t_from + seconds)
  void skip_frames(uint32_t n);               ///< the frame counter jumps by n (frames lost)
  /// Ignore every command until the reset of `level` arrives (1: F0, 2: ^Y), like a unit
  /// left in a state the plain start-up cannot talk it out of.
  void wedge(int level);
  /// Power cycle: back to power-on defaults (ASCII, inches, not streaming).
  void power_cycle();

  // What happened, for tests.
  std::vector<std::string> commands() const;  ///< as text (^X for control bytes)
  bool streaming() const;
  uint64_t frames_sent() const;

 private:
  void command(const std::string& text, double t);
  void emit_frame(uint64_t frame, double t, uint8_t cmd);
  void defaults();
  uint64_t frame_at(double t) const;

  mutable std::mutex mu_;
  EmulatedPolhemusOptions opts_;
  std::string line_;
  std::vector<std::string> log_;
  std::vector<uint8_t> out_;
  bool binary_ = false, cm_ = false, streaming_ = false, list_ok_ = false;
  double power_t0_ = -1.0, clock_t0_ = 0.0, busy_until_ = -1e300;
  double stall_from_ = 0.0, stall_until_ = -1e300;
  uint64_t next_frame_ = 0, frame_skip_ = 0, frames_sent_ = 0;
  size_t garbage_ = 0;
  int wedged_ = 0;
  uint32_t rng_ = 12345;
};

}  // namespace bisector::drivers::emulators
