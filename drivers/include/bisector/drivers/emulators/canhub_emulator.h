// An emulated CAN sensor hub (protocol v1): a thread writing struct can_frame records for
// SYNC, position and orientation frames and heartbeats into a descriptor (one end of a
// socketpair(AF_UNIX, SOCK_SEQPACKET), standing in for a CAN bus). Faults: lost halves,
// skipped frames, stalls, and the hub going away and coming back.
#pragma once

#include <bisector/drivers/canhub/candump.h>
#include <bisector/drivers/canhub/protocol.h>
#include <bisector/drivers/emulators/polhemus_device.h>

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace bisector::drivers::emulators {

struct CanHubEmulatorOptions {
  int sensors = 16;
  double rate = 240.0;
  int node = 1;
  Motion motion;  ///< default_motion() if empty (station = sensor index + 1)
};

/// A hub streaming `p`: its sensor count, rate and motion.
CanHubEmulatorOptions hub_options(const Playback& p);

/// The frames of one hub frame: SYNC, then position and orientation of each sensor.
std::vector<canhub::CanFrame> hub_frames(uint16_t counter, uint32_t hub_time_us, int sensors,
                                         double rate, const Motion& motion, uint64_t frame);

/// Writes `frames` hub frames of `opts` (from frame 0) as the log `candump -l` would have
/// recorded of the emulated hub on `iface`: frame f at wall-clock `start` + f / rate s, its
/// frames 100 us apart (a 1 Mbit/s bus), a heartbeat once a second. Returns the lines written.
uint64_t write_hub_log(canhub::CandumpWriter& log, const CanHubEmulatorOptions& opts,
                       uint64_t frames, double start, const std::string& iface);

class CanHubEmulator {
 public:
  explicit CanHubEmulator(CanHubEmulatorOptions opts = {});
  ~CanHubEmulator();
  CanHubEmulator(const CanHubEmulator&) = delete;
  CanHubEmulator& operator=(const CanHubEmulator&) = delete;

  /// Starts writing into `fd` (takes ownership; a previous descriptor is closed).
  void attach(int fd);
  /// Closes the descriptor: the reader sees end of file, as when the hub is unplugged.
  void detach();

  void drop_orientation(int sensor);  ///< the next orientation half of `sensor` is lost
  void skip_frames(uint16_t n);       ///< the counter jumps by n
  void stall(double seconds);         ///< nothing is written for this long
  uint64_t frames_sent() const { return sent_; }

 private:
  void run();

  CanHubEmulatorOptions opts_;
  std::mutex mu_;
  int fd_ = -1;
  int drop_rot_ = -1;
  uint16_t skip_ = 0;
  double stall_until_ = -1e300;
  std::atomic<uint64_t> sent_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace bisector::drivers::emulators
