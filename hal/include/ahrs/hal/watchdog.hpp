// Independent watchdog: once started it cannot be stopped; kick it or the MCU resets.
//
//   ahrs::Status s = wdg.start(500);   // reset when not kicked for 500 ms
//   wdg.kick();
#pragma once

#include <cstdint>

#include "ahrs/status.hpp"

namespace ahrs::hal {

class Watchdog {
 public:
  virtual ~Watchdog() = default;

  /// Starts the watchdog with a timeout in milliseconds (the backend rounds up to what the
  /// prescaler can do). kInvalidArgument when out of range.
  Status start(std::uint32_t timeout_ms) {
    if (timeout_ms == 0) return StatusCode::kInvalidArgument;
    return DoStart(timeout_ms);
  }

  /// Reloads the counter.
  void kick() { DoKick(); }

  /// True when the last reset of the MCU was caused by this watchdog (reset-cause flags).
  [[nodiscard]] bool caused_last_reset() const { return DoCausedLastReset(); }

 private:
  virtual Status DoStart(std::uint32_t timeout_ms) = 0;
  virtual void DoKick() = 0;
  [[nodiscard]] virtual bool DoCausedLastReset() const { return false; }
};

}  // namespace ahrs::hal
