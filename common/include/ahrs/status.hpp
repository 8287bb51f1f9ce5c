// Errors as values, for the firmware and the host alike (no exceptions, no heap).
//
//   ahrs::Status s = do_thing();           // [[nodiscard]]: ignoring it is a warning
//   if (!s.ok()) return s;
//   ahrs::Result<uint16_t> r = parse();     // a value or a non-ok Status
//   if (r) use(*r); else report(r.status());
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

namespace ahrs {

/// What went wrong, as a small closed set (Pigweed pw_status style).
enum class StatusCode : std::uint8_t {
  kOk = 0,
  kInvalidArgument,     ///< the caller passed something malformed
  kOutOfRange,          ///< a value lies outside what the format can hold
  kDataLoss,            ///< checksum or CRC mismatch, truncated data
  kUnavailable,         ///< the device or peer is not there (try again later)
  kDeadlineExceeded,    ///< a bounded wait ran out
  kResourceExhausted,   ///< a fixed-capacity buffer or queue is full
  kFailedPrecondition,  ///< the object is not in a state that allows the call
  kNotFound,
  kInternal,
};

/// Short stable name of a code, for logs and status lines.
constexpr const char* to_string(StatusCode c) {
  switch (c) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid argument";
    case StatusCode::kOutOfRange:
      return "out of range";
    case StatusCode::kDataLoss:
      return "data loss";
    case StatusCode::kUnavailable:
      return "unavailable";
    case StatusCode::kDeadlineExceeded:
      return "deadline exceeded";
    case StatusCode::kResourceExhausted:
      return "resource exhausted";
    case StatusCode::kFailedPrecondition:
      return "failed precondition";
    case StatusCode::kNotFound:
      return "not found";
    case StatusCode::kInternal:
      return "internal";
  }
  return "unknown";
}

/// A status code; `Status{}` is ok.
class [[nodiscard]] Status {
 public:
  constexpr Status() = default;
  constexpr Status(StatusCode code) : code_(code) {}  // NOLINT(google-explicit-constructor)

  // Named like pw_status's Status::Ok(), against our function naming; renaming it would touch
  // every caller in every part.
  // NOLINTNEXTLINE(readability-identifier-naming)
  static constexpr Status Ok() { return Status{}; }

  [[nodiscard]] constexpr bool ok() const { return code_ == StatusCode::kOk; }
  [[nodiscard]] constexpr StatusCode code() const { return code_; }
  [[nodiscard]] constexpr const char* str() const { return to_string(code_); }

  friend constexpr bool operator==(Status a, Status b) { return a.code_ == b.code_; }

 private:
  StatusCode code_ = StatusCode::kOk;
};

/// A value of T, or a non-ok Status. T must be trivially destructible (freestanding, no heap).
template <typename T>
class [[nodiscard]] Result {
  static_assert(std::is_trivially_destructible_v<T>, "Result<T> holds plain values only");

 public:
  constexpr Result(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  constexpr Result(Status status) : status_(status) {      // NOLINT(google-explicit-constructor)
    if (status_.ok()) {
      status_ = StatusCode::kInternal;  // an ok Status carries no value
    }
  }
  constexpr Result(StatusCode code) : Result(Status{code}) {}  // NOLINT

  [[nodiscard]] constexpr bool ok() const { return status_.ok(); }
  constexpr explicit operator bool() const { return ok(); }
  [[nodiscard]] constexpr Status status() const { return status_; }

  /// The value; only call when ok().
  constexpr const T& value() const { return value_; }
  constexpr T& value() { return value_; }
  constexpr const T& operator*() const { return value_; }
  constexpr T& operator*() { return value_; }
  constexpr const T* operator->() const { return &value_; }
  constexpr T* operator->() { return &value_; }

  /// The value when ok(), otherwise `fallback`.
  constexpr T value_or(T fallback) const { return ok() ? value_ : fallback; }

 private:
  T value_{};
  Status status_{};
};

}  // namespace ahrs
