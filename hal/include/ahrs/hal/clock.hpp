// Time: a monotonic microsecond clock and the periodic sample timer that drives sampling.
//
//   class App : public ahrs::hal::TickHandler { void on_tick() override; ... };
//   ahrs::Status s = timer.start(100, app);   // app.on_tick() 100 times per second
#pragma once

#include <cstdint>

#include "ahrs/status.hpp"

namespace ahrs::hal {

/// Where the system clock comes from (reported in the status message).
enum class ClockSource : std::uint8_t {
  kExternalCrystal,   ///< HSE + PLL as designed
  kInternalFallback,  ///< the crystal failed to start: HSI + PLL (UART/CAN timing less accurate)
  kHost,              ///< a Linux monotonic clock
};

/// Monotonic time since an arbitrary origin.
class Clock {
 public:
  virtual ~Clock() = default;

  /// Microseconds, monotonic, wraps after 2^64 us (never in practice).
  [[nodiscard]] std::uint64_t now_us() const { return DoNowUs(); }

  /// The clock's source (fall-back to the internal oscillator is a reported fault).
  [[nodiscard]] ClockSource source() const { return DoSource(); }

 private:
  [[nodiscard]] virtual std::uint64_t DoNowUs() const = 0;
  [[nodiscard]] virtual ClockSource DoSource() const { return ClockSource::kHost; }
};

/// Receives the periodic tick (interrupt context on the target: keep it short, no blocking).
class TickHandler {
 public:
  virtual void on_tick() = 0;

 protected:
  ~TickHandler() = default;
};

/// A hardware timer that calls a handler at a fixed rate.
class SampleTimer {
 public:
  virtual ~SampleTimer() = default;

  /// Starts calling `handler.on_tick()` `rate_hz` times per second (first call one period from
  /// now). kInvalidArgument when the rate cannot be produced. Restarting replaces the handler.
  Status start(std::uint32_t rate_hz, TickHandler& handler) {
    if (rate_hz == 0) return StatusCode::kInvalidArgument;
    return DoStart(rate_hz, handler);
  }

  /// Stops the ticks.
  void stop() { DoStop(); }

 private:
  virtual Status DoStart(std::uint32_t rate_hz, TickHandler& handler) = 0;
  virtual void DoStop() = 0;
};

}  // namespace ahrs::hal
