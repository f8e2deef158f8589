// Polhemus USB identities: product ids after firmware load, and the EZ-USB ids some older
// units enumerate with until their firmware is loaded (fxload), which must be detected and
// named rather than opened.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace bisector::drivers::polhemus {

inline constexpr uint16_t kPolhemusVendor = 0x0f44;

struct UsbProduct {
  uint16_t product_id;
  std::string_view name;
  bool needs_firmware;   ///< true: a pre-firmware EZ-USB id, the unit cannot stream yet
  uint8_t out_endpoint;  ///< documented defaults; the descriptors are used when present
  uint8_t in_endpoint;
};

/// The product with `pid` under vendor 0x0f44, if we know it.
std::optional<UsbProduct> polhemus_product(uint16_t pid);

}  // namespace bisector::drivers::polhemus
