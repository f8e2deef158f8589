// The engine-independent parts of sql.h: value conversions and URI handling.
#include "sql.h"

#include <cstdlib>
#include <regex>

namespace bisector::recognizer::sql {

namespace {
struct Empty {
  static const Blob& blob() {
    static const Blob b;
    return b;
  }
};
}  // namespace

int64_t Row::i64(size_t c) const {
  const Value& v = v_.at(c);
  if (const auto* i = std::get_if<int64_t>(&v)) return *i;
  if (const auto* d = std::get_if<double>(&v)) return static_cast<int64_t>(*d);
  if (const auto* s = std::get_if<std::string>(&v)) return std::strtoll(s->c_str(), nullptr, 10);
  return 0;
}

double Row::f64(size_t c) const {
  const Value& v = v_.at(c);
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* i = std::get_if<int64_t>(&v)) return static_cast<double>(*i);
  if (const auto* s = std::get_if<std::string>(&v)) return std::strtod(s->c_str(), nullptr);
  return 0.0;
}

std::string Row::text(size_t c) const {
  const Value& v = v_.at(c);
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  if (const auto* i = std::get_if<int64_t>(&v)) return std::to_string(*i);
  if (const auto* b = std::get_if<Blob>(&v)) return std::string(b->begin(), b->end());
  return {};
}

const Blob& Row::blob(size_t c) const {
  const Value& v = v_.at(c);
  if (const auto* b = std::get_if<Blob>(&v)) return *b;
  return Empty::blob();
}

bool is_postgres_uri(std::string_view target) {
  return target.rfind("postgresql://", 0) == 0 || target.rfind("postgres://", 0) == 0;
}

std::string redact_uri(std::string_view uri) {
  std::string s(uri);
  // scheme://user:secret@host -> scheme://user:***@host
  static const std::regex userinfo(R"(^(postgres(?:ql)?://[^:/@?]*):[^@/?]*@)");
  s = std::regex_replace(s, userinfo, "$1:***@");
  // ...?password=secret&... -> password=***
  static const std::regex param(R"(([?&]password=)[^&]*)", std::regex::icase);
  return std::regex_replace(s, param, "$1***");
}

}  // namespace bisector::recognizer::sql
