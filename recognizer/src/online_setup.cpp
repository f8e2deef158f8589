// Templates and thresholds for the online recognizer, from the database.
#include <bisector/recognizer/online_setup.h>

#include <bisector/recognizer/database.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>


namespace bisector::recognizer {
namespace {
// Names the threshold rule (class_thresholds): stored thresholds made by another are recomputed.
constexpr const char* kThresholdRule = "aligned-within-between-gm-or-between-q0.9";
}  // namespace

RecognizerOptions recognizer_options(const PipelineConfig& cfg) {
  RecognizerOptions ro;
  const RecognizerConfig& rc = cfg.recognizer;
  ro.min_duration = rc.min_duration;
  ro.settle = rc.settle;
  ro.max_wait = rc.max_wait;
  ro.align.min_stretch = rc.min_stretch;
  ro.align.max_stretch = rc.max_stretch;
  ro.align.slack = rc.stretch_slack;
  ro.align.stretch_penalty = rc.stretch_penalty;
  return ro;
}

Result<RecognizerSetup> load_recognizer(const std::string& db_path, const PipelineConfig& cfg,
                                        const std::string& object) {
  auto db = Database::open(db_path);
  if (!db) return db.error();
  auto clips = db->clips_for_method("multi_pfh");
  if (!clips) return clips.error();
  RecognizerSetup r;
  for (auto& c : *clips) {
    if (c.keyframes.empty()) continue;
    r.templates.push_back(Template{c.id, c.label, c.object, std::move(c.keyframes), std::move(c.keyframe_times),
                                   c.start, c.end});
  }
  if (r.templates.empty())
    return Error{"the database has no clips with multi_pfh key-frames (run `bisector index` first)", db_path, {}, {}};
  if (!object.empty()) {
    std::vector<Template> same;
    for (const auto& t : r.templates)
      if (t.object == object) same.push_back(t);
    if (same.empty()) {
      spdlog::warn("the database has no clips of the object '{}': matching against all {} clips", object,
                   r.templates.size());
    } else {
      spdlog::info("{} of {} clips are of the object '{}': they are the templates", same.size(),
                   r.templates.size(), object);
      r.templates = std::move(same);
      r.object = object;
    }
  }
  // Thresholds are stored per template set: all clips, or one object's; with what made them.
  const std::string made_key = meta_key::thresholds_made_from(r.object);

  std::map<std::string, double> base;
  if (cfg.recognizer.override_threshold > 0) {
    for (const auto& t : r.templates) base[t.label] = cfg.recognizer.override_threshold;
    r.threshold_origin = "config override";
  } else {
    auto stored = db->class_thresholds(r.object);
    if (!stored) return stored.error();
    // Stored thresholds are valid for the clips and the rule they were computed with.
    // The frame distance's parameters are part of it: thresholds of another distance (the
    // paper's eq. 5 against the extended feature's, other weights) are recomputed.
    const AlignOptions al = recognizer_options(cfg).align;
    const FeatureConfig& fc = cfg.feature;
    const std::string made_from =
        fmt::format("{} clips, {}, stretch {:g}-{:g} slack {:g} penalty {:g}, distance w1 {:g} w2 {:g} w3 {:g} levels {}",
                    r.templates.size(), kThresholdRule, al.min_stretch, al.max_stretch, al.slack,
                    al.stretch_penalty, fc.w1, fc.w2, fc.w3, fc.levels);
    auto count = db->meta(made_key);
    const bool fresh = count.ok() && count->has_value() && **count == made_from;
    if (!stored->empty() && fresh) {
      base = *stored;
      r.threshold_origin = "database";
    } else {
      spdlog::info("computing class thresholds from {} clips (stored in the database)", r.templates.size());
      base = class_thresholds(r.templates, cfg.feature, 0.9, 1.0, al);
      for (const auto& [label, v] : base)
        if (auto st = db->set_class_threshold(label, v, r.object); !st) return st.error();
      if (auto st = db->set_meta(made_key, made_from); !st)
        return st.error();
      r.threshold_origin = "computed and stored";
    }
  }
  for (auto& [label, v] : base) r.thresholds[label] = v * cfg.recognizer.threshold_scale;
  return r;
}

}  // namespace bisector::recognizer
