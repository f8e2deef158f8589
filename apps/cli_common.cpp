#include "cli_common.h"

#include <bisector/result.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

namespace bisector::apps {

PipelineConfig config_or_default(const std::string& path) {
  if (path.empty()) return default_pipeline_config();
  auto c = load_pipeline_config(path);
  if (!c) throw BisectorError(c.error());
  return std::move(c).value();
}

std::vector<std::string> session_files(const std::vector<std::string>& inputs, const std::string& command) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (!fs::is_directory(in, ec)) {
      files.push_back(in);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& e : fs::recursive_directory_iterator(in, ec))
      if (e.is_regular_file() && e.path().extension() == ".bsn") found.push_back(e.path().string());
    std::sort(found.begin(), found.end());
    if (found.empty()) std::cerr << "bisector " << command << ": no .bsn sessions under " << in << "\n";
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

}  // namespace bisector::apps
