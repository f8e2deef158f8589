// The Polhemus command set the driver uses (ASCII lines ending in CR; ^X is control-X) and
// the start-up sequence, as data so the driver, the emulator and the tests agree on it.
#pragma once

#include <bisector/drivers/polhemus/codec.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::drivers::polhemus {

/// A command as sent: "^U0" becomes 0x15 '0' CR; "F1" becomes "F1" CR.
std::string encode_command(std::string_view text);
/// The inverse for logs and the emulator: control bytes shown as ^X, without the CR.
std::string command_text(std::string_view wire);

inline constexpr std::string_view kStopContinuous = "P";  ///< also a single-shot request
inline constexpr std::string_view kBinary = "F1";
inline constexpr std::string_view kAscii = "F0";
inline constexpr std::string_view kCentimetres = "U1";
inline constexpr std::string_view kOutputList = "O*,8,9,11,3,7";
inline constexpr std::string_view kActiveStations = "^U0";
inline constexpr std::string_view kClearTimestamp = "Q0";
inline constexpr std::string_view kContinuous = "C";
inline constexpr std::string_view kReinitialise = "^Y";

/// The configuration between the drain and the station query: F1, U1, O*,8,9,11,3,7 and,
/// if given, H*,x,y,z (hemisphere).
std::vector<std::string> configuration_commands(const std::optional<std::string>& hemisphere);

/// The escalating reset, one level per failed start-up attempt: level 0 is no reset,
/// 1 sends F0 (an ASCII-mode unit misreads binary), 2 ^Y (reinitialise; the unit takes
/// seconds to boot), 3 and later P then ^Y again.
std::vector<std::string> reset_commands(int level);

/// Station masks from the ^U0 reply (bit i = station i + 1).
struct StationMasks {
  uint32_t detected = 0;
  uint32_t active = 0;
};
std::optional<StationMasks> parse_station_reply(const Reply& r);
/// The 1-based stations set in a mask.
std::vector<int> stations_in(uint32_t mask);

}  // namespace bisector::drivers::polhemus
