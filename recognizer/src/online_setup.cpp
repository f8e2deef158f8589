// Templates and thresholds for the online recognizer, from the database.
#include <bisector/recognizer/online_setup.h>

#include <bisector/recognizer/database.h>

#include <spdlog/spdlog.h>

namespace bisector::recognizer {

Result<RecognizerSetup> load_recognizer(const std::string& db_path, const PipelineConfig& cfg) {
  auto db = Database::open(db_path);
  if (!db) return db.error();
  auto clips = db->clips_for_method("multi_pfh");
  if (!clips) return clips.error();
  RecognizerSetup r;
  for (auto& c : *clips) {
    if (c.keyframes.empty()) continue;
    r.templates.push_back(Template{c.id, c.label, c.object, std::move(c.keyframes)});
  }
  if (r.templates.empty())
    return Error{"the database has no clips with multi_pfh key-frames (run `bisector index` first)", db_path, {}, {}};

  std::map<std::string, double> base;
  if (cfg.recognizer.override_threshold > 0) {
    for (const auto& t : r.templates) base[t.label] = cfg.recognizer.override_threshold;
    r.threshold_origin = "config override";
  } else {
    auto stored = db->class_thresholds();
    if (!stored) return stored.error();
    // Stored thresholds are valid for the clips they were computed from.
    auto count = db->meta("thresholds.clip_count");
    const bool fresh = count.ok() && count->has_value() && **count == std::to_string(r.templates.size());
    if (!stored->empty() && fresh) {
      base = *stored;
      r.threshold_origin = "database";
    } else {
      spdlog::info("computing class thresholds from {} clips (stored in the database)", r.templates.size());
      base = class_thresholds(r.templates, cfg.feature);
      for (const auto& [label, v] : base)
        if (auto st = db->set_class_threshold(label, v); !st) return st.error();
      if (auto st = db->set_meta("thresholds.clip_count", std::to_string(r.templates.size())); !st)
        return st.error();
      r.threshold_origin = "computed and stored";
    }
  }
  for (auto& [label, v] : base) r.thresholds[label] = v * cfg.recognizer.threshold_scale;
  return r;
}

}  // namespace bisector::recognizer
