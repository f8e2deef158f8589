// Puts an EmulatedPolhemus behind a pseudo-terminal, so the real serial transport talks to
// it. The host opens `link_path()`, a symlink to the pty slave (like /dev/serial/by-id/...);
// unplug() closes the pty and removes the link, replug() makes a new pty behind the same link.
// Without flow control, output the host has no room for is lost, as on a UART with no
// handshake (a pty holds only a few kB: ~20 ms of 16 stations at 240 Hz); with it, output waits
// for the host (RTS/CTS) in a buffer of up to kFlowControlBuffer bytes.
#pragma once

#include <bisector/drivers/emulators/polhemus_device.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>

namespace bisector::drivers::emulators {

class PtyPolhemus {
 public:
  static constexpr size_t kFlowControlBuffer = 1 << 20;  ///< ~5 s of 16 stations at 240 Hz

  /// Creates the pty and the symlink `link_path` and starts the device thread. Throws
  /// BisectorError if no pty can be made.
  PtyPolhemus(std::shared_ptr<EmulatedPolhemus> device, std::string link_path,
              bool flow_control = false);
  ~PtyPolhemus();
  PtyPolhemus(const PtyPolhemus&) = delete;
  PtyPolhemus& operator=(const PtyPolhemus&) = delete;

  const std::string& link_path() const { return link_; }
  EmulatedPolhemus& device() { return *device_; }
  /// The device disappears: its pty closes (the host sees EIO) and the link goes.
  void unplug();
  /// The device comes back (power-on defaults) behind the same link.
  void replug();

 private:
  void open_pty();
  void close_pty();
  void run();

  std::shared_ptr<EmulatedPolhemus> device_;
  std::string link_;
  bool flow_control_ = false;
  std::atomic<int> master_{-1};
  int slave_keep_ = -1;  ///< held open so the master never sees EIO between host opens
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace bisector::drivers::emulators
