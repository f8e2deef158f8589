// Opening hardware and device-log sources from a --source spec:
//   polhemus-usb[:SERIAL]                     a Polhemus on USB (vid 0f44), optionally by serial
//   polhemus-serial:/dev/ttyUSB0[?baud=115200]  a Polhemus on RS-232
//   can:IFACE[?candump=FILE]                  the CAN hub on a SocketCAN interface; candump=
//                                             also logs every frame (candump -l format)
//   polhemus-raw:FILE[?factor=F]              a raw byte dump of a Polhemus (offline)
//   candump:FILE[?factor=F&candump=LOG]       a can-utils log of the hub (offline); candump=
//                                             copies every frame read to LOG
// Options follow '?' as key=value pairs joined by '&'. Live sources fail at open when the
// device is not there; once open, faults are states on the stream.
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/result.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace bisector::drivers {

/// One kind of driver source, for registration in the source table (replay/src/sources.cpp).
struct DriverSourceKind {
  const char* prefix;  ///< "polhemus-usb", "can:", ...
  const char* usage;   ///< one line for --help
  Result<std::unique_ptr<Source>> (*open)(const std::string& spec);
};
const std::vector<DriverSourceKind>& driver_source_kinds();

/// Opens any of the specs above; an Error naming the spec or device otherwise.
Result<std::unique_ptr<Source>> open_driver_source(const std::string& spec);

Result<std::unique_ptr<Source>> open_polhemus_usb_spec(const std::string& spec);
Result<std::unique_ptr<Source>> open_polhemus_serial_spec(const std::string& spec);
Result<std::unique_ptr<Source>> open_can_spec(const std::string& spec);
Result<std::unique_ptr<Source>> open_polhemus_raw_spec(const std::string& spec);
Result<std::unique_ptr<Source>> open_candump_spec(const std::string& spec);

/// `spec` (a can: or candump: source) with the option that also logs every frame to
/// `log_path` in candump -l format; an Error for any other source, a path with '&' or '?',
/// or a spec that already names a log. For `bisector record --candump`.
Result<std::string> with_candump_log(const std::string& spec, const std::string& log_path);

/// Splits "kind:BODY?k=v&k2=v2" into BODY and the options (BODY may be empty).
struct ParsedSpec {
  std::string body;
  std::map<std::string, std::string> options;
};
Result<ParsedSpec> parse_spec(const std::string& spec, const std::string& prefix);

}  // namespace bisector::drivers
