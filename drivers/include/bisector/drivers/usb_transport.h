// The libusb-1.0 byte transport to a Polhemus unit: found by vendor/product id (and serial),
// bulk endpoints taken from the descriptors, a zero-length packet after writes that are a
// multiple of wMaxPacketSize, asynchronous bulk reads kept in flight by an event thread,
// and hotplug notification where the platform has it. This header speaks only std types.
#pragma once

#include <bisector/drivers/transport.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bisector::drivers {

struct UsbDeviceInfo {
  uint16_t vendor_id = 0;
  uint16_t product_id = 0;
  std::string product;  ///< our name for the product id
  std::string serial;   ///< iSerialNumber, if readable
  int bus = 0, address = 0;
  bool needs_firmware = false;
};

struct UsbOptions {
  std::string serial;      ///< match this serial number; empty: the first unit found
  unsigned transfers = 4;  ///< bulk IN transfers kept in flight
  unsigned transfer_size = 4096;
  unsigned write_timeout_ms = 1000;
};

/// True if the libusb backend was built.
bool usb_backend_available();
/// Every Polhemus-vendor device on the bus (including pre-firmware ones).
Result<std::vector<UsbDeviceInfo>> list_polhemus_usb();
/// Opens the unit. Errors name the problem: none found, firmware not loaded (with the
/// product and bus/address), permission denied (see docs/rig-setup.md), busy.
Result<std::unique_ptr<ByteTransport>> open_polhemus_usb(const UsbOptions& opts);

}  // namespace bisector::drivers
