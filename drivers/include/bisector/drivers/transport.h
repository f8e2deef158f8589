// What a device source needs from a byte transport (USB bulk pipe, serial port, pty): write
// a command, read what arrived with a timeout, and say when the device is gone. Each
// transport lives in its own adapter file; its header speaks only std types.
#pragma once

#include <bisector/result.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::drivers {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  virtual std::string describe() const = 0;
  /// Writes all of `bytes` (blocking, bounded by an internal timeout). An Error means the
  /// device is gone or wedged.
  virtual Status write(std::string_view bytes) = 0;
  /// Appends the bytes that have arrived to `out`, waiting at most `timeout` for the first.
  /// Returns how many were appended (0 on timeout); an Error when the device is gone.
  virtual Result<size_t> read(std::vector<uint8_t>& out, std::chrono::milliseconds timeout) = 0;
};

/// Opens a transport to the device; called again after every loss (reconnect).
using ByteTransportFactory = std::function<Result<std::unique_ptr<ByteTransport>>()>;

}  // namespace bisector::drivers
