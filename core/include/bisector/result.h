// Results at parse and I/O boundaries: a value, or an error that says where it happened.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace bisector {

/// An error with its context: which file (or device, or sensor), where in it, and what.
struct Error {
  std::string message;            ///< what went wrong, a full sentence fragment
  std::string where;              ///< file path, device or sensor name; may be empty
  std::optional<uint64_t> offset; ///< byte offset in `where`, when it is a byte stream
  std::optional<uint64_t> line;   ///< line number in `where`, when it is text

  /// "FILE: byte 123: message" / "FILE:12: message" / "message".
  std::string to_string() const {
    std::string s;
    if (!where.empty()) s += where + ": ";
    if (line) s += "line " + std::to_string(*line) + ": ";
    if (offset) s += "byte " + std::to_string(*offset) + ": ";
    return s + message;
  }
};

/// Thrown for configuration errors and failed construction (documented where thrown).
class BisectorError : public std::runtime_error {
 public:
  explicit BisectorError(Error e) : std::runtime_error(e.to_string()), error_(std::move(e)) {}
  explicit BisectorError(const std::string& msg) : BisectorError(Error{msg, {}, {}, {}}) {}
  const Error& error() const { return error_; }

 private:
  Error error_;
};

/// A value of type T or an Error. Deliberately small: ok(), value(), error(), operator*.
template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}          // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}      // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & {
    if (!ok()) throw BisectorError(error());
    return std::get<0>(v_);
  }
  const T& value() const& {
    if (!ok()) throw BisectorError(error());
    return std::get<0>(v_);
  }
  T&& value() && {
    if (!ok()) throw BisectorError(error());
    return std::get<0>(std::move(v_));
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

/// Success or an Error.
class Status {
 public:
  Status() = default;
  Status(Error e) : e_(std::move(e)) {}  // NOLINT
  static Status success() { return {}; }
  bool ok() const { return !e_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const { return *e_; }

 private:
  std::optional<Error> e_;
};

}  // namespace bisector
