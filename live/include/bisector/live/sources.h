// Opening any sample source from a spec string ("replay:FILE?factor=1", "polhemus-usb",
// "can:can0", ...): the one place the CLI and tests turn a --source argument into a
// drivers::Source. It lives above replay/ and drivers/, whose kinds it lists.
#pragma once

#include <bisector/drivers/source.h>
#include <bisector/result.h>
#include <bisector/rig.h>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace bisector::live {

/// One kind of source: the spec prefix that selects it and how to open it.
struct SourceKind {
  std::string_view prefix;  ///< e.g. "replay:"; a spec selects the first kind it starts with
  std::string_view usage;   ///< one line for --help: "replay:FILE[?factor=F&start=S&...]"
  Result<std::unique_ptr<drivers::Source>> (*open)(const std::string& spec);
};

/// The explicit table of source kinds (sources.cpp), in --help order.
const std::vector<SourceKind>& source_kinds();

/// Opens `spec` through the table. A spec without a known prefix that names an existing file
/// is replayed. Errors name the spec and list the known prefixes.
Result<std::unique_ptr<drivers::Source>> open_source(const std::string& spec);

/// The usage lines of every kind, one per line (for --help texts).
std::string source_usage();

/// The rig a run uses: `rig_path`'s if given, else the source's own (a replayed session's),
/// else the default rig. Throws BisectorError if `rig_path` cannot be loaded.
RigConfig rig_for(const std::string& rig_path, const drivers::Source& source);

}  // namespace bisector::live
