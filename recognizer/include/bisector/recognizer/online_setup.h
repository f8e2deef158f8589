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
  std::string object;            ///< the object the templates were restricted to, or empty
};

/// The recognizer's options as the pipeline config sets them ([recognizer]).
RecognizerOptions recognizer_options(const PipelineConfig& cfg);

/// Loads the multi_pfh clips of `db_path`. Class thresholds come from the database's meta
/// table; when it has none they are computed (class_thresholds) and stored. The config's
/// recognizer.threshold_scale multiplies them; recognizer.override_threshold > 0 replaces them.
///
/// `object`: the object on the rig. The IBS feature depends on the object's shape, so when
/// the database holds clips of that object only those become templates, and the thresholds
/// are computed from them (and stored under the object's name). Empty, or an object the
/// database has no clips of: every clip is a template.
Result<RecognizerSetup> load_recognizer(const std::string& db_path, const PipelineConfig& cfg,
                                        const std::string& object = {});

}  // namespace bisector::recognizer
