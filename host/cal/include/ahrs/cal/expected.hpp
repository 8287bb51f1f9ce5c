// A value or an error message, for host-side calibration code (files, fits). The message names
// the file and the key or the input that is wrong, ready to print.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace ahrs::cal {

/// An error message, e.g. "calibration.toml: accel.max[2]: expected integer 0..65535".
struct Error {
  std::string message;
};

/// T or an Error. `Expected<std::monostate>` for operations that return nothing.
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Expected(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  /// Only when ok().
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  /// Only when !ok().
  [[nodiscard]] const std::string& error() const { return std::get<1>(v_).message; }

 private:
  std::variant<T, Error> v_;
};

using Done = Expected<std::monostate>;

}  // namespace ahrs::cal
