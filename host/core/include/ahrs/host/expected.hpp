// The host's result type: a value, or an error that carries common/'s StatusCode and a message
// ready to print. Every host function that can fail returns one (files, devices, configuration,
// fits); the firmware and the HAL interfaces keep common/'s Status and Result<T>, which carry no
// text (freestanding, no heap).
//
//   ahrs::host::Expected<CalibrationFile> f = load_calibration_file(path);
//   if (!f) { std::fprintf(stderr, "%s\n", f.message().c_str()); return 1; }
//   use(*f);
//
//   ahrs::host::Expected<void> s = writer.open(path);   // nothing to return: Expected<void>
//   if (!s) return s.error();                          // an Error converts to any Expected<T>
//
// The message format, one for the whole host (format_message() writes it):
//
//   FILE:LINE: KEY: WHAT     a place in a file, e.g. "ahrs.toml:12: output.format: expected ..."
//   FILE:LINE: WHAT          a line without a key, e.g. "imu.csv:7: 11 fields, but the header..."
//   FILE: KEY: WHAT          a key without a line (a value checked after parsing)
//   FILE: WHAT               a file or device, e.g. "/dev/ttyUSB0: no such device"
//   WHAT                     no place, e.g. "unknown filter 'kalman' (valid: mekf, paper, gyro)"
//
// WHAT starts in lower case and has no final full stop, so that a caller can prefix its own
// context ("ahrs run: error: " + message).
#pragma once

#include <cstddef>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "ahrs/status.hpp"

namespace ahrs::host {

/// "FILE:LINE: KEY: WHAT", leaving out what is empty (line 0: no line). See the file comment.
std::string format_message(std::string_view file, std::size_t line, std::string_view key,
                           std::string_view what);

/// "unknown WHAT 'GOT' (valid: a, b, c)": the one message for a name that is not in a list.
std::string unknown_name_message(std::string_view what, std::string_view got,
                                 std::span<const std::string_view> valid);

/// What went wrong: a code callers may branch on (kNotFound, kUnavailable, ...) and the text.
struct Error {
  StatusCode code = StatusCode::kInvalidArgument;
  std::string message;

  Error() = default;
  /// Bad input, the usual case: kInvalidArgument.
  explicit Error(std::string what) : message(std::move(what)) {}
  Error(StatusCode c, std::string what) : code(c), message(std::move(what)) {}

  /// The message in the one format (format_message()).
  static Error at(StatusCode code, std::string_view file, std::size_t line, std::string_view key,
                  std::string_view what) {
    return Error{code, format_message(file, line, key, what)};
  }
};

/// Prints the message (for logs and test diagnostics).
std::ostream& operator<<(std::ostream& os, const Error& e);

/// A value of T, or an Error. [[nodiscard]]: an ignored failure is a warning.
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Expected(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// The value; only when ok().
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// The error; only when !ok(). `return r.error();` passes it on from a function of another T.
  [[nodiscard]] const Error& error() const { return std::get<1>(v_); }
  [[nodiscard]] const std::string& message() const { return error().message; }
  [[nodiscard]] StatusCode code() const { return ok() ? StatusCode::kOk : error().code; }
  /// common/'s Status of this result (the code without the text).
  [[nodiscard]] Status status() const { return Status{code()}; }

 private:
  std::variant<T, Error> v_;
};

/// Success with nothing to return, or an Error. Default-constructed: ok.
template <>
class [[nodiscard]] Expected<void> {
 public:
  Expected() = default;
  Expected(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT

  [[nodiscard]] bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  [[nodiscard]] const Error& error() const { return error_; }
  [[nodiscard]] const std::string& message() const { return error_.message; }
  [[nodiscard]] StatusCode code() const { return ok_ ? StatusCode::kOk : error_.code; }
  [[nodiscard]] Status status() const { return Status{code()}; }

  /// f() when ok, else this error: `return a().and_then([&] { return b(); });` runs b only
  /// after a succeeded and returns the first error.
  template <typename F>
  Expected<void> and_then(F&& f) const {
    if (!ok_) return *this;
    return f();
  }

 private:
  Error error_{StatusCode::kOk, {}};
  bool ok_ = true;
};

}  // namespace ahrs::host
