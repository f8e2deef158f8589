// CAN frame transport: a SocketCAN raw socket (PF_CAN, CAN_RAW) with the hub's CAN filters
// and error frames enabled, read through a Boost.Asio posix::stream_descriptor. The same read
// path accepts any descriptor that delivers one struct can_frame per read (a
// socketpair(AF_UNIX, SOCK_SEQPACKET) in tests, since the build kernel has no AF_CAN).
#pragma once

#include <bisector/drivers/canhub/protocol.h>
#include <bisector/result.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace bisector::drivers {

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  virtual std::string describe() const = 0;
  /// Appends the frames that have arrived, waiting at most `timeout` for the first.
  /// Returns how many (0 on timeout); an Error when the interface or peer is gone.
  virtual Result<size_t> read(std::vector<canhub::CanFrame>& out,
                              std::chrono::milliseconds timeout) = 0;
  virtual Status write(const canhub::CanFrame& f) = 0;
};

/// True if this kernel can create SocketCAN sockets (and the backend was built).
bool socketcan_available();
/// Opens a raw CAN socket on `iface` (can0, vcan0) with the hub v1 filters (0x080,
/// 0x180-0x18F, 0x280-0x28F, 0x700-0x77F) and all error frames. Error if the backend is not
/// built, the kernel lacks AF_CAN, or the interface does not exist.
Result<std::unique_ptr<CanTransport>> open_socketcan(const std::string& iface);
/// Wraps a descriptor that carries struct can_frame records (takes ownership).
std::unique_ptr<CanTransport> adopt_can_descriptor(int fd, std::string name);

/// struct can_frame <-> CanFrame (16 bytes, host byte order, as the kernel uses).
void to_wire(const canhub::CanFrame& f, unsigned char out[16]);
canhub::CanFrame from_wire(const unsigned char in[16]);

}  // namespace bisector::drivers
