// RS-232 byte transport (Boost.Asio serial_port, raw 8N1, no flow control). Works as well on
// a pseudo-terminal, which the emulated device uses.
#pragma once

#include <bisector/drivers/transport.h>

#include <memory>
#include <string>

namespace bisector::drivers {

struct SerialOptions {
  std::string path;  ///< /dev/ttyUSB0, /dev/serial/by-id/..., a pty
  unsigned baud = 115200;
};

/// Opens the port; an Error naming the path if it cannot (absent, permissions: see
/// docs/rig-setup.md for the dialout group).
Result<std::unique_ptr<ByteTransport>> open_serial(const SerialOptions& opts);

}  // namespace bisector::drivers
