// The Linux monotonic clock (CLOCK_MONOTONIC) as a hal::Clock, plus absolute sleeps on it. The
// host's deadlines, retry back-offs, real-time pacing and elapsed times all read this one clock,
// through MonotonicClock or, where no Clock object is at hand, monotonic_now_us/_ms().
#pragma once

#include <cstdint>

#include "ahrs/hal/clock.hpp"

namespace ahrs::hal::posix {

/// CLOCK_MONOTONIC now, microseconds (what MonotonicClock::now_us() reads). Signed, for deadline
/// arithmetic; it cannot overflow (2^63 us is 292 000 years of uptime).
std::int64_t monotonic_now_us();
/// The same clock in whole milliseconds (monotonic_now_us() / 1000).
std::int64_t monotonic_now_ms();

class MonotonicClock final : public Clock {
 public:
  /// Sleeps until the clock reads `deadline_us` (absolute; returns at once when past). Returns
  /// early (false) when a signal interrupts the sleep.
  bool sleep_until_us(std::uint64_t deadline_us) const;

 private:
  [[nodiscard]] std::uint64_t DoNowUs() const override;
  [[nodiscard]] ClockSource DoSource() const override { return ClockSource::kHost; }
};

}  // namespace ahrs::hal::posix
