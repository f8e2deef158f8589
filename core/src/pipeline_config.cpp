// Loading the pipeline configuration: one table per stage, every key typed and range-checked.
#include <bisector/pipeline_config.h>
#include <bisector/rig.h>

#include <bisector/toml_util.h>

#include <fstream>
#include <functional>
#include <sstream>
#include <variant>
#include <vector>

namespace bisector {
namespace {

using config_detail::key_error;

/// One key of a section: where it goes and which values are allowed.
struct Field {
  const char* key;
  std::variant<double*, int*, bool*, std::string*, uint64_t*> target;
  double min = -1e300;
  double max = 1e300;
  std::vector<std::string> choices = {};  // for strings
};

void read_section(const toml::table& root, const std::string& name, const std::vector<Field>& fields,
                  const std::string& source) {
  const toml::node* n = root.get(name);
  if (!n) return;
  const toml::table* t = n->as_table();
  if (!t) throw key_error(source, name, "expected a table", n);
  for (auto&& kv : *t) {
    // Plain references, not structured bindings: lambdas below capture them (clang 14).
    const toml::key& k = kv.first;
    const toml::node& v = kv.second;
    const std::string key(k.str());
    const std::string path = name + "." + key;
    const Field* f = nullptr;
    for (const auto& cand : fields)
      if (key == cand.key) f = &cand;
    if (!f) throw key_error(source, path, "unknown key", &v);
    auto range = [&](double x) {
      if (!(x >= f->min && x <= f->max))
        throw key_error(source, path,
                        "out of range (" + std::to_string(f->min) + " .. " + std::to_string(f->max) + ")", &v);
    };
    std::visit(
        [&](auto* p) {
          using T = std::remove_pointer_t<decltype(p)>;
          if constexpr (std::is_same_v<T, bool>) {
            auto b = v.value<bool>();
            if (!b) throw key_error(source, path, "expected true or false", &v);
            *p = *b;
          } else if constexpr (std::is_same_v<T, std::string>) {
            auto s = v.value<std::string>();
            if (!s) throw key_error(source, path, "expected a string", &v);
            bool ok = f->choices.empty();
            for (const auto& c : f->choices) ok = ok || c == *s;
            if (!ok) throw key_error(source, path, "unknown value '" + *s + "'", &v);
            *p = *s;
          } else if constexpr (std::is_same_v<T, double>) {
            auto d = v.value<double>();
            if (!d) throw key_error(source, path, "expected a number", &v);
            range(*d);
            *p = *d;
          } else {
            auto i = v.value<int64_t>();
            if (!i || !v.is_integer()) throw key_error(source, path, "expected an integer", &v);
            range(static_cast<double>(*i));
            *p = static_cast<T>(*i);
          }
        },
        f->target);
  }
}

PipelineConfig parse_or_throw(const toml::table& root, const std::string& source) {
  static const char* kTop[] = {"sampling", "ibs", "feature", "keyframes", "dtw", "recognizer", "live"};
  config_detail::reject_unknown(root, kTop, "", source);
  PipelineConfig c;
  c.source = source;
  auto& s = c.sampling;
  read_section(root, "sampling",
               {{"body_samples_per_m2", &s.body_samples_per_m2, 1, 1e6},
                {"object_samples", &s.object_samples, 1, 1e6},
                {"seed", &s.seed, 0, 1e18}},
               source);
  auto& i = c.ibs;
  read_section(root, "ibs",
               {{"shell_radius_factor", &i.shell_radius_factor, 0.1, 100},
                {"shell_sites_fraction", &i.shell_sites_fraction, 0, 10},
                {"shell_sites_min", &i.shell_sites_min, 8, 1e6},
                {"cull", &i.cull},
                {"cull_weight", &i.cull_weight, 0, 1},
                {"jitter", &i.jitter, 0, 0.01}},
               source);
  auto& f = c.feature;
  read_section(root, "feature",
               {{"distance_exponent", &f.distance_exponent, 0, 1000},
                {"angle_limit_deg", &f.angle_limit_deg, 0.1, 180},
                {"levels", &f.levels, 1, 5},
                {"normalisation", &f.normalisation, 0, 0, {"sum", "none"}},
                {"w1", &f.w1, 0, 1e6},
                {"w2", &f.w2, 0, 1e6},
                {"w3", &f.w3, 0, 1e6},
                {"pfh_samples", &f.pfh_samples, 2, 1e5}},
               source);
  read_section(root, "keyframes", {{"threshold", &c.keyframes.threshold, 0, 1e6}}, source);
  read_section(root, "dtw", {{"window_fraction", &c.dtw.window_fraction, 0, 1}}, source);
  auto& r = c.recognizer;
  read_section(root, "recognizer",
               {{"threshold_scale", &r.threshold_scale, 0, 1e6},
                {"override_threshold", &r.override_threshold, 0, 1e6},
                {"min_duration", &r.min_duration, 0, 1e6},
                {"min_stretch", &r.min_stretch, 0, 1},
                {"max_stretch", &r.max_stretch, 1, 100},
                {"stretch_slack", &r.stretch_slack, 0, 100},
                {"stretch_penalty", &r.stretch_penalty, 0, 1e6},
                {"settle", &r.settle, 0, 100},
                {"max_wait", &r.max_wait, 0, 1e6}},
               source);
  auto& l = c.live;
  read_section(root, "live",
               {{"feature_rate", &l.feature_rate, 0.1, 10000},
                {"feature_threads", &l.feature_threads, 0, 256},
                {"queue_frames", &l.queue_frames, 1, 1e6},
                {"hold_frames", &l.hold_frames, 0, 1e6},
                {"volume_half_extent", &l.volume_half_extent, 0.01, 1e6}},
               source);
  return c;
}

}  // namespace

Result<PipelineConfig> parse_pipeline_config(const std::string& toml_text, const std::string& source) {
  try {
    return parse_or_throw(toml::parse(toml_text, source), source);
  } catch (const toml::parse_error& e) {
    return config_detail::parse_error(e, source);
  } catch (const BisectorError& e) {
    return e.error();
  }
}

Result<PipelineConfig> load_pipeline_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open pipeline config", path, {}, {}};
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_pipeline_config(ss.str(), path);
}

Result<std::string> with_config_value(const std::string& toml_text, const std::string& source,
                                      const std::string& table, const std::string& key, double value) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    return config_detail::parse_error(e, source);
  }
  toml::node* section = root.get(table);
  if (!section) section = root.insert(table, toml::table{}).first->second.as_table();
  if (!section->is_table()) return Error{"'" + table + "' is not a table", source, {}, {}};
  section->as_table()->insert_or_assign(key, value);
  std::ostringstream out;
  out << root << "\n";
  auto check = parse_pipeline_config(out.str(), source);
  if (!check) return check.error();
  return out.str();
}

PipelineConfig default_pipeline_config() {
  auto r = load_pipeline_config(config_dir() + "/pipeline/default.toml");
  if (!r) throw BisectorError(r.error());
  return std::move(r).value();
}

}  // namespace bisector
