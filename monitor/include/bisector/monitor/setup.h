// What `bisector live --monitor`, `demo --monitor` and `view` share: the [ADDR:]PORT option,
// the token (from a file or $BISECTOR_MONITOR_TOKEN, never the command line), the rig.
#pragma once

#include <bisector/monitor/server.h>
#include <bisector/result.h>
#include <bisector/rig.h>

#include <string>

namespace bisector::monitor {

/// "PORT", "ADDR:PORT" or "[V6]:PORT" (port 0..65535; 0 any free one) into address and port.
Result<ServerOptions> parse_listen(const std::string& spec);

/// The server options for `spec`: the token from `token_file` (its first line), else
/// $BISECTOR_MONITOR_TOKEN, else, for a non-loopback address only, a generated one
/// (printed once with the URL). The assets from find_web_dir(). Throws BisectorError.
ServerOptions server_options(const std::string& spec, const std::string& token_file, bool* generated = nullptr);

/// The rig a source spec runs with, as run_online picks it: `rig_path` if given, else a
/// replayed session's rig, else the default rig. Hardware sources are not opened.
RigConfig rig_for_source(const std::string& source, const std::string& rig_path);

/// Prints "monitor: http://HOST:PORT/" (the token's URL form only when the token was
/// generated here, so a given token is never printed) to stderr, flushed.
void announce(const Server& s, bool token_generated, const std::string& mode);

}  // namespace bisector::monitor
