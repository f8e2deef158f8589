// Where the bundled data (pipeline and rig configuration, object meshes, BVH maps) is found:
// next to the binary once installed, else from the environment, else (build tree only) the
// source tree's config/.
#pragma once

#include <string>

namespace bisector {

/// The data directory and how it was found.
struct DataDir {
  std::string path;  ///< holds pipeline/default.toml, rig/default.toml, objects/, bvh/
  std::string
      origin;  ///< "installed", "BISECTOR_DATA_DIR", "BISECTOR_CONFIG_DIR", "build tree", "none"
};

/// Looks, in this order, for:
///  1. `<dir>/../share/bisector` where <dir> holds the running executable or the shared module
///     this code is linked into (and `<dir>/../../../share/bisector` for a Python module in
///     `lib/python3/dist-packages`), if it has pipeline/default.toml;
///  2. $BISECTOR_DATA_DIR, then $BISECTOR_CONFIG_DIR (the older name), if set;
///  3. the source tree's config/, only when the binary itself lies in the build tree it was
///     built in (an installed binary never reads the source tree).
/// With none of them, `path` is the first candidate of 1 (so that errors name it) and
/// `origin` is "none".
DataDir find_data_dir();

/// The file holding the running code: the executable, or the shared module (Python) it is in.
std::string self_binary_path();

}  // namespace bisector
