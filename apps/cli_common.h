// What several commands share: the pipeline configuration from --config, and the session
// files of a list of files and directories.
#pragma once

#include <bisector/pipeline_config.h>

#include <string>
#include <vector>

namespace bisector::apps {

/// The pipeline configuration of `path` (a TOML file), or the bundled default if `path` is
/// empty. Throws BisectorError naming the file, line and key of what is wrong.
PipelineConfig config_or_default(const std::string& path);

/// Every input that is a directory replaced by the .bsn sessions found under it (recursively,
/// sorted); files are kept as given (a missing one is reported by whoever reads it). A
/// directory without sessions is named on stderr as `command`'s warning.
std::vector<std::string> session_files(const std::vector<std::string>& inputs, const std::string& command);

}  // namespace bisector::apps
