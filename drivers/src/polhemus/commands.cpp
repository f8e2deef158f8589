// Polhemus command encoding and the start-up/reset command lists.
#include <bisector/drivers/polhemus/commands.h>

namespace bisector::drivers::polhemus {

std::string encode_command(std::string_view text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '^' && i + 1 < text.size()) {
      out.push_back(static_cast<char>(text[i + 1] & 0x1f));
      ++i;
    } else {
      out.push_back(text[i]);
    }
  }
  out.push_back('\r');
  return out;
}

std::string command_text(std::string_view wire) {
  std::string out;
  for (char c : wire) {
    if (c == '\r' || c == '\n') continue;
    if (static_cast<unsigned char>(c) < 0x20) {
      out.push_back('^');
      out.push_back(static_cast<char>(c + '@'));
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::vector<std::string> configuration_commands(const std::optional<std::string>& hemisphere) {
  std::vector<std::string> c{std::string(kBinary), std::string(kCentimetres),
                             std::string(kOutputList)};
  if (hemisphere) c.push_back("H*," + *hemisphere);
  return c;
}

std::vector<std::string> reset_commands(int level) {
  if (level <= 0) return {};
  if (level == 1) return {std::string(kAscii)};
  if (level == 2) return {std::string(kReinitialise)};
  return {std::string(kStopContinuous), std::string(kReinitialise)};
}

std::optional<StationMasks> parse_station_reply(const Reply& r) {
  if (r.header.command != kCmdActiveStations || r.payload.size() < 8) return std::nullopt;
  auto u32 = [&](size_t o) {
    return uint32_t(r.payload[o]) | uint32_t(r.payload[o + 1]) << 8 |
           uint32_t(r.payload[o + 2]) << 16 | uint32_t(r.payload[o + 3]) << 24;
  };
  return StationMasks{u32(0), u32(4)};
}

std::vector<int> stations_in(uint32_t mask) {
  std::vector<int> s;
  for (int i = 0; i < 32; ++i)
    if (mask & (1u << i)) s.push_back(i + 1);
  return s;
}

}  // namespace bisector::drivers::polhemus
