// The TOML adapter of the loaders (rig, pipeline configuration, BVH mapping tables): toml++
// behind typed lookups whose errors name file, key and line. The one header that includes
// toml++; bisector's own loaders include this, not toml++.
#pragma once

#include <bisector/result.h>

#include <toml++/toml.h>

#include <optional>
#include <string>

namespace bisector::config_detail {

/// Error for `key` in `source`, with the line of `node` when toml++ knows it.
inline BisectorError key_error(const std::string& source, const std::string& key,
                               const std::string& what, const toml::node* node = nullptr) {
  Error e{"key '" + key + "': " + what, source, {}, {}};
  if (node && node->source().begin.line > 0) e.line = node->source().begin.line;
  return BisectorError(e);
}

/// A number (integer or float) at `key` in `tbl`, or nullopt if absent; throws if not a number.
inline std::optional<double> get_number(const toml::table& tbl, const std::string& key,
                                        const std::string& path, const std::string& source) {
  const toml::node* n = tbl.get(key);
  if (!n) return std::nullopt;
  if (auto v = n->value<double>()) return *v;
  throw key_error(source, path + key, "expected a number", n);
}

inline std::optional<std::string> get_string(const toml::table& tbl, const std::string& key,
                                             const std::string& path, const std::string& source) {
  const toml::node* n = tbl.get(key);
  if (!n) return std::nullopt;
  if (auto v = n->value<std::string>()) return *v;
  throw key_error(source, path + key, "expected a string", n);
}

inline std::optional<bool> get_bool(const toml::table& tbl, const std::string& key,
                                    const std::string& path, const std::string& source) {
  const toml::node* n = tbl.get(key);
  if (!n) return std::nullopt;
  if (auto v = n->value<bool>()) return *v;
  throw key_error(source, path + key, "expected true or false", n);
}

/// Rejects keys of `tbl` not in `allowed` (a typo must not silently fall back to a default).
template <typename Range>
void reject_unknown(const toml::table& tbl, const Range& allowed, const std::string& path,
                    const std::string& source) {
  for (auto&& [k, v] : tbl) {
    bool ok = false;
    for (const auto& a : allowed)
      if (k.str() == a) ok = true;
    if (!ok) throw key_error(source, path + std::string(k.str()), "unknown key", &v);
  }
}

inline Error parse_error(const toml::parse_error& e, const std::string& source) {
  Error err{std::string(e.description()), source, {}, {}};
  if (e.source().begin.line > 0) err.line = e.source().begin.line;
  return err;
}

}  // namespace bisector::config_detail
