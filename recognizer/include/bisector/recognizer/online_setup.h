// Building the online recognizer from the interaction database: templates from the indexed
// clips, thresholds from the database (computed and stored there on first use).
#pragma once

#include <bisector/pipeline_config.h>
#include <bisector/recognizer/online.h>
#include <bisector/result.h>

#include <map>
#include <string>
#include <vector>

namespace bisector::recognizer {

struct RecognizerSetup {
  std::vector<Template> templates;
  std::map<std::string, double> thresholds;  ///< after scale / override
  std::string threshold_origin;  ///< "database", "computed and stored", "config override"
};

/// Loads the multi_pfh clips of `db_path`. Class thresholds come from the database's meta
/// table; when it has none they are computed (class_thresholds) and stored. The config's
/// recognizer.threshold_scale multiplies them; recognizer.override_threshold > 0 replaces them.
Result<RecognizerSetup> load_recognizer(const std::string& db_path, const PipelineConfig& cfg);

}  // namespace bisector::recognizer
