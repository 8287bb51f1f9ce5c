// Time on the STM32F405: SysTick as the 1 kHz monotonic clock, TIM2 as the sample timer, and
// SysTick as the sample timer's fall-back when TIM2 does not work (a broken timer or an emulator
// that does not model it must not leave the board without ticks). Two checks, both bounded:
//  1. at start: TIM2_CNT must move within kCountCheckPolls polls;
//  2. while running: SysTick counts TIM2's update interrupts over windows of at least 200 ms
//     (and 20 periods); fewer than 80 % or more than 120 % (+1) of the expected number in a window
//     switches the ticks to SysTick for good. (QEMU's STM32F2xx timer counts but raises its update
//     interrupt at the wrong times; this check catches that.)
//
//   SysTickClock clock;  clock.start(clocks);            // 1 ms interrupt, now_us() to ~1 us
//   Tim2SampleTimer timer(clock);
//   ahrs::Status s = timer.start(100, app);              // app.on_tick() at 100 Hz
//   if (timer.on_systick_fallback()) { /* report */ }
//
// Interrupt priorities (0 highest): SysTick 0 (a few instructions), TIM2 1 (the ADC burst),
// USART2 2, CAN1 3. SysTick above TIM2 keeps now_us() exact inside the sample interrupt.
#pragma once

#include <cstdint>

#include "ahrs/hal/clock.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"

namespace ahrs::hal::stm32f4 {

/// For code that must mask interrupts for longer than a millisecond (the flash erase): take
/// begin_masked_time() after masking, count the SysTick wraps while waiting (SysTick CTRL
/// COUNTFLAG: set at each wrap, cleared by reading CTRL), and hand them to end_masked_time()
/// before unmasking. The clock then gets the milliseconds its interrupt could not count: while
/// masked, any number of wraps leave one pending interrupt, which counts one of them.
struct MaskedTime {
  bool tick_pending = false;  ///< a wrap before the mask was already pending (counted by it)
};
MaskedTime begin_masked_time();
void end_masked_time(MaskedTime started, std::uint32_t wraps_seen);

inline constexpr unsigned kSysTickPriority = 0;
inline constexpr unsigned kTim2Priority = 1;
inline constexpr unsigned kUsart2Priority = 2;
inline constexpr unsigned kCan1Priority = 3;

class Tim2SampleTimer;

/// Monotonic microsecond clock from SysTick (1 ms interrupt + the down-counter for the fraction).
class SysTickClock final : public hal::Clock {
 public:
  SysTickClock() = default;

  /// Starts the 1 kHz tick from HCLK. Call after configure_clocks().
  void start(const ClockTree& tree);

  /// SysTick interrupt body (called by SysTick_Handler).
  void on_interrupt();

  /// Milliseconds since start() (wraps after 49 days; now_us() does not wrap).
  [[nodiscard]] std::uint32_t millis() const { return static_cast<std::uint32_t>(ms_); }

 private:
  friend class Tim2SampleTimer;
  friend void end_masked_time(MaskedTime started, std::uint32_t wraps_seen);
  [[nodiscard]] std::uint64_t DoNowUs() const override;
  /// Read live: the clock security system may switch to the HSI after start().
  [[nodiscard]] hal::ClockSource DoSource() const override { return current_clocks().hal_source(); }

  // Written by the SysTick interrupt only; readers retry on a torn read (no 64-bit atomics on
  // the M4 without a lock).
  volatile std::uint64_t ms_ = 0;
  std::uint32_t cycles_per_ms_ = 16'000;
  std::uint32_t cycles_per_us_ = 16;
  Tim2SampleTimer* ms_sink_ = nullptr;  ///< the sample timer while started (supervision, fall-back)
};

/// The sample timer: TIM2 (32-bit, prescaler 1, auto-reload = f_TIM / rate, exact to one timer
/// clock), or SysTick when TIM2 does not count.
class Tim2SampleTimer final : public hal::SampleTimer {
 public:
  static constexpr std::uint32_t kMaxRateHz = 10'000;
  /// Polls of TIM2_CNT that must see it move (the counter runs at >= 16 MHz, so a working timer
  /// moves within a handful of polls; 2000 polls is ~0.1 ms at 168 MHz).
  static constexpr std::uint32_t kCountCheckPolls = 2'000;

  /// The reload follows the clock tree as configured when start() runs (current_clocks()).
  explicit Tim2SampleTimer(SysTickClock& systick) : systick_(systick) {}

  /// Why the ticks come from SysTick (at 1 ms resolution: exact on average, up to 1 ms jitter for
  /// rates that do not divide 1000), or kNone while TIM2 delivers them.
  enum class Fallback : std::uint8_t { kNone, kNotCounting, kWrongRate };
  [[nodiscard]] Fallback fallback() const { return fallback_; }
  [[nodiscard]] bool on_systick_fallback() const { return fallback_ != Fallback::kNone; }
  /// TIM2 update interrupts counted in the window that triggered kWrongRate, and the expected
  /// count (diagnostics for the boot log).
  [[nodiscard]] std::uint32_t bad_window_ticks() const { return bad_window_ticks_; }
  [[nodiscard]] std::uint32_t window_expected_ticks() const { return window_expected_; }

  /// TIM2 interrupt body (called by TIM2_IRQHandler).
  void on_interrupt();
  /// Called by the SysTick interrupt every millisecond while started: supervises TIM2, or makes
  /// the ticks on the fall-back.
  void on_millisecond();

 private:
  Status DoStart(std::uint32_t rate_hz, hal::TickHandler& handler) override;
  void DoStop() override;
  bool tim2_counts();

  SysTickClock& systick_;
  void switch_to_systick(Fallback why);

  hal::TickHandler* handler_ = nullptr;
  volatile Fallback fallback_ = Fallback::kNone;
  std::uint32_t rate_hz_ = 0;
  std::uint32_t phase_ = 0;  ///< fall-back phase accumulator, in rate_hz units per ms
  // Supervision of TIM2 (SysTick context; TIM2 only increments window_ticks_).
  volatile std::uint32_t window_ticks_ = 0;
  std::uint32_t window_ms_ = 0;
  std::uint32_t window_len_ms_ = 200;
  std::uint32_t window_expected_ = 0;
  std::uint32_t bad_window_ticks_ = 0;
};

}  // namespace ahrs::hal::stm32f4
