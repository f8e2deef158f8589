// Writing a small text file (a config, a rig, a prop's track) so that nothing is lost: the
// text goes to a temporary file beside it, which replaces the file only once fully written.
#pragma once

#include <bisector/result.h>

#include <string>

namespace bisector {

/// Writes `text` to `path` through `path`.tmp, renamed over it. A failure (no such folder,
/// disk full) leaves an existing file as it was, removes the temporary and names the path.
Status write_text_file(const std::string& path, const std::string& text);

}  // namespace bisector
