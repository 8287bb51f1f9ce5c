// Time for the simulated board: a clock the run loop sets (simulated time, identical in
// real-time and --fast runs), a sample timer the loop fires, and a software watchdog that checks
// its deadline against that clock.
#pragma once

#include <cstdint>

#include "ahrs/hal/clock.hpp"
#include "ahrs/hal/watchdog.hpp"

namespace ahrs::sim {

class SimClock final : public hal::Clock {
 public:
  void set_us(std::uint64_t t) { now_ = t; }

 private:
  [[nodiscard]] std::uint64_t DoNowUs() const override { return now_; }
  [[nodiscard]] hal::ClockSource DoSource() const override {
    return hal::ClockSource::kExternalCrystal;
  }
  std::uint64_t now_ = 0;
};

/// The run loop calls fire() once per period (it owns the pacing).
class LoopTimer final : public hal::SampleTimer {
 public:
  [[nodiscard]] std::uint32_t rate_hz() const { return rate_hz_; }
  [[nodiscard]] bool running() const { return handler_ != nullptr; }
  void fire() {
    if (handler_ != nullptr) handler_->on_tick();
  }

 private:
  Status DoStart(std::uint32_t rate_hz, hal::TickHandler& handler) override {
    rate_hz_ = rate_hz;
    handler_ = &handler;
    return Status::Ok();
  }
  void DoStop() override { handler_ = nullptr; }
  hal::TickHandler* handler_ = nullptr;
  std::uint32_t rate_hz_ = 0;
};

/// Counts the times the real watchdog would have reset the board.
class SoftWatchdog final : public hal::Watchdog {
 public:
  explicit SoftWatchdog(const hal::Clock& clock) : clock_(clock) {}
  /// Call regularly: counts an expiry (and restarts the window) when the deadline passed.
  bool check() {
    if (started_ && clock_.now_us() - last_us_ > std::uint64_t{timeout_ms_} * 1000) {
      ++expiries_;
      last_us_ = clock_.now_us();
      return true;
    }
    return false;
  }
  [[nodiscard]] std::uint32_t expiries() const { return expiries_; }
  [[nodiscard]] std::uint32_t kicks() const { return kicks_; }

 private:
  Status DoStart(std::uint32_t timeout_ms) override {
    started_ = true;
    timeout_ms_ = timeout_ms;
    last_us_ = clock_.now_us();
    return Status::Ok();
  }
  void DoKick() override {
    (void)check();
    last_us_ = clock_.now_us();
    ++kicks_;
  }
  const hal::Clock& clock_;
  bool started_ = false;
  std::uint32_t timeout_ms_ = 0;
  std::uint64_t last_us_ = 0;
  std::uint32_t expiries_ = 0;
  std::uint32_t kicks_ = 0;
};

}  // namespace ahrs::sim
