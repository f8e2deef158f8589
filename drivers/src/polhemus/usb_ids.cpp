// The Polhemus USB product table.
#include <bisector/drivers/polhemus/usb_ids.h>

#include <array>

namespace bisector::drivers::polhemus {

namespace {
constexpr std::array<UsbProduct, 11> kProducts = {{
    {0xff12, "Liberty", false, 0x04, 0x88},
    {0xff20, "Liberty HS/Latus", false, 0x04, 0x88},
    {0xef12, "Patriot", false, 0x02, 0x82},
    {0xef20, "Patriot HS", false, 0x04, 0x88},
    {0x0002, "Fastrak", false, 0x02, 0x82},
    {0xcf01, "G4", false, 0x04, 0x88},
    {0xbf01, "Viper", false, 0x04, 0x88},
    // EZ-USB before firmware load: one below the loaded id.
    {0xff11, "Liberty (firmware not loaded)", true, 0, 0},
    {0xef11, "Patriot (firmware not loaded)", true, 0, 0},
    {0xff1f, "Liberty HS/Latus (firmware not loaded)", true, 0, 0},
    {0xef1f, "Patriot HS (firmware not loaded)", true, 0, 0},
}};
}  // namespace

std::optional<UsbProduct> polhemus_product(uint16_t pid) {
  for (const auto& p : kProducts)
    if (p.product_id == pid) return p;
  return std::nullopt;
}

}  // namespace bisector::drivers::polhemus
