// The STM32F405 clock tree: SYSCLK 168 MHz from the external crystal through the main PLL, with
// a reported fall-back to the internal 16 MHz RC oscillator when the crystal does not start.
//
//   ahrs::hal::stm32f4::ClockTree clocks = ahrs::hal::stm32f4::configure_clocks({});
//   if (clocks.fallback()) { /* report: UART/CAN timing now depends on the HSI's +-1 % */ }
//   uart.init(clocks, 115200);
//
// Sequence (RM0090 section 7.2): regulator scale 1, HSE on (bounded wait on HSERDY), PLL
// M/N/P/Q so that f_in/M = 1 MHz, VCO = 336 MHz, SYSCLK = VCO/2 = 168 MHz, USB = VCO/7 = 48 MHz,
// PLL on (bounded wait on PLLRDY), flash 5 wait states + prefetch + caches (read back), AHB /1,
// APB1 /4 (42 MHz, limit 42), APB2 /2 (84 MHz, limit 84), switch to PLL (bounded wait on SWS).
// Any step that does not confirm in time falls back: HSE -> PLL from HSI (still 168 MHz) -> plain
// HSI at 16 MHz with all prescalers /1 and 0 wait states. The result says what was reached.
#pragma once

#include <cstdint>

#include "ahrs/hal/clock.hpp"

namespace ahrs::hal::stm32f4 {

/// What the system clock runs from after configure_clocks().
enum class SysclkSource : std::uint8_t {
  kHsePll,  ///< as designed: external crystal through the PLL
  kHsiPll,  ///< crystal failed: internal RC through the PLL (same frequencies, +-1 % accuracy)
  kHsi,     ///< PLL failed too: internal RC directly, 16 MHz
};

/// Why the crystal path was abandoned (kNone when it was not).
enum class ClockFault : std::uint8_t {
  kNone,
  kHseNotReady,        ///< HSERDY did not come within the bound
  kPllNotReady,        ///< PLLRDY did not come
  kFlashLatency,       ///< FLASH_ACR did not take the wait states
  kSwitchTimeout,      ///< SWS did not confirm the switch to the PLL
  kCrystalFailedLive,  ///< the clock security system saw the crystal stop (NMI), PLL rebuilt
};

/// The frequencies the peripherals derive their dividers from.
struct ClockTree {
  SysclkSource source = SysclkSource::kHsi;
  ClockFault fault = ClockFault::kNone;
  std::uint32_t sysclk_hz = 16'000'000;
  std::uint32_t hclk_hz = 16'000'000;   ///< AHB, core, SysTick
  std::uint32_t pclk1_hz = 16'000'000;  ///< APB1: USART2, CAN1, TIM2 interface
  std::uint32_t pclk2_hz = 16'000'000;  ///< APB2: SPI1

  /// True when not running from the crystal (the status message's clock_fallback).
  [[nodiscard]] constexpr bool fallback() const { return source != SysclkSource::kHsePll; }
  /// TIM2 kernel clock: PCLK1, doubled when the APB1 prescaler is not 1 (RM0090 7.2).
  [[nodiscard]] constexpr std::uint32_t tim_apb1_hz() const {
    return pclk1_hz == hclk_hz ? pclk1_hz : 2 * pclk1_hz;
  }
  [[nodiscard]] constexpr hal::ClockSource hal_source() const {
    return fallback() ? hal::ClockSource::kInternalFallback : hal::ClockSource::kExternalCrystal;
  }
};

struct ClockConfig {
  std::uint32_t hse_hz = 8'000'000;  ///< crystal, whole MHz in 4..26
  /// Polls of HSERDY before giving up: ~4 cycles each at 16 MHz HSI -> ~25 ms, far above the
  /// crystal's typical 2 ms start-up (datasheet t_SU(HSE)).
  std::uint32_t hse_ready_polls = 100'000;
  std::uint32_t pll_ready_polls = 20'000;  ///< PLL lock takes ~100 us (t_LOCK 0.1..0.2 ms)
  std::uint32_t switch_polls = 1'000;
  bool try_hse = true;     ///< false: go straight to the HSI PLL (board without crystal)
  bool enable_css = true;  ///< clock security system: NMI when the crystal stops
  /// Fault injection for test images only (never on a real board): the crystal path fails with
  /// this fault without touching the HSE, and the HSI PLL is then set up without waiting for its
  /// ready flags (PLLRDY, SWS), as if they had come. An emulator without an RCC (QEMU's
  /// netduinoplus2, whose core runs at 168 MHz) so reaches the tree a crystal-less board reaches:
  /// HSI through the PLL at 168 MHz, reported as a fall-back. kNone: no injection.
  ClockFault force_fault = ClockFault::kNone;
};

/// Configures the clock tree; never hangs (every wait is bounded). Call once, first thing.
ClockTree configure_clocks(const ClockConfig& config);

/// The tree as configured last (or the reset state before configure_clocks()).
const ClockTree& current_clocks();

/// NMI service for the clock security system: clears the flag and rebuilds the 168 MHz tree from
/// the HSI so that every divider stays valid. Returns true when the NMI was a CSS event.
bool handle_clock_security_nmi();

/// Busy-waits about `us` microseconds (cycle loop at the current HCLK; for start-up delays only).
void delay_us(std::uint32_t us);

}  // namespace ahrs::hal::stm32f4
