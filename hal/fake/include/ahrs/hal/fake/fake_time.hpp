// Settable time: a Clock, the SampleTimer it drives, and a Watchdog that checks its deadline
// against that clock. advance() moves time forward and fires every timer period it crosses, in
// order, like the hardware timer interrupt would.
//
//   FakeClock clock;  FakeTimer timer(clock);  FakeWatchdog wdg(clock);
//   app.start();
//   clock.advance_us(10'000'000, [&] { app.poll(); });   // 10 s; poll after each tick
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "ahrs/hal/clock.hpp"
#include "ahrs/hal/watchdog.hpp"

namespace ahrs::hal::fake {

class FakeTimer;

class FakeClock final : public Clock {
 public:
  void set_source(ClockSource s) { source_ = s; }
  void set_us(std::uint64_t t) { now_ = t; }
  /// Advances by `dt_us`, firing the attached timer at each period boundary crossed; calls
  /// `after_tick` after each fired tick (the main loop's turn), when given.
  void advance_us(std::uint64_t dt_us, const std::function<void()>& after_tick = {});
  /// The core stalls for `dt_us` with every interrupt held off (an STM32 flash erase): time
  /// passes, and the ticks of a running timer in that time collapse into one, delivered when the
  /// stall ends (its interrupt stayed pending); the others are lost.
  void stall_us(std::uint64_t dt_us);

 private:
  friend class FakeTimer;
  [[nodiscard]] std::uint64_t DoNowUs() const override { return now_; }
  [[nodiscard]] ClockSource DoSource() const override { return source_; }

  std::uint64_t now_ = 0;
  ClockSource source_ = ClockSource::kExternalCrystal;
  FakeTimer* timer_ = nullptr;
};

class FakeTimer final : public SampleTimer {
 public:
  explicit FakeTimer(FakeClock& clock) : clock_(clock) { clock_.timer_ = this; }
  ~FakeTimer() override { clock_.timer_ = nullptr; }
  FakeTimer(const FakeTimer&) = delete;
  FakeTimer& operator=(const FakeTimer&) = delete;

  [[nodiscard]] bool running() const { return handler_ != nullptr; }
  [[nodiscard]] std::uint32_t rate_hz() const { return rate_hz_; }
  [[nodiscard]] std::uint64_t fired() const { return fired_; }
  /// Ticks that fell into a stall and were never delivered.
  [[nodiscard]] std::uint64_t lost() const { return lost_; }
  /// Refuse rates above this (fault injection; 0 = accept any).
  void set_max_rate_hz(std::uint32_t r) { max_rate_ = r; }

 private:
  friend class FakeClock;
  Status DoStart(std::uint32_t rate_hz, TickHandler& handler) override;
  void DoStop() override { handler_ = nullptr; }
  /// Tick times are start + k * 1e6 / rate (exact, no drift): the k-th tick at
  /// start + ceil(k * 1e6 / rate) us.
  [[nodiscard]] std::uint64_t next_tick_us() const;

  FakeClock& clock_;
  TickHandler* handler_ = nullptr;
  std::uint32_t rate_hz_ = 0;
  std::uint32_t max_rate_ = 0;
  std::uint64_t start_us_ = 0;
  std::uint64_t k_ = 0;
  std::uint64_t fired_ = 0;
  std::uint64_t lost_ = 0;
};

class FakeWatchdog final : public Watchdog {
 public:
  explicit FakeWatchdog(const Clock& clock) : clock_(clock) {}

  [[nodiscard]] bool started() const { return started_; }
  [[nodiscard]] std::uint32_t timeout_ms() const { return timeout_ms_; }
  /// Times of every kick, microseconds.
  [[nodiscard]] const std::vector<std::uint64_t>& kicks() const { return kicks_; }
  /// True when, at some point so far, more than the timeout passed without a kick (the real
  /// watchdog would have reset the MCU). Checked at every kick and by check_now().
  [[nodiscard]] bool would_have_reset() const { return expired_; }
  void check_now();
  void set_caused_last_reset(bool b) { caused_ = b; }

 private:
  Status DoStart(std::uint32_t timeout_ms) override;
  void DoKick() override;
  [[nodiscard]] bool DoCausedLastReset() const override { return caused_; }

  const Clock& clock_;
  bool started_ = false;
  bool expired_ = false;
  bool caused_ = false;
  std::uint32_t timeout_ms_ = 0;
  std::uint64_t last_us_ = 0;
  std::vector<std::uint64_t> kicks_;
};

}  // namespace ahrs::hal::fake
