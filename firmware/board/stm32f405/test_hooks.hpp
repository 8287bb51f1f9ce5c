// Fault injection for the QEMU test images (tests/firmware/board/stm32f405): each image is built
// from the same sources with one of these defines; the real image (ahrs-fw) has none, and these
// hooks compile to nothing. Never flash a test image to a board (they have no flash target).
//
//   AHRS_FW_TEST_FAULT_AFTER_MS=N     first boot after power-up: `udf` once N ms have passed
//   AHRS_FW_TEST_CLOCK_FALLBACK       the crystal path fails (ClockConfig::force_fault), so the
//                                     board runs on the HSI PLL and prints the longest banner
//   AHRS_FW_TEST_STACK_OVERFLOW_AFTER_MS=N
//                                     first boot after power-up: a recursion without bound once
//                                     N ms have passed (the main stack overflows)
//   AHRS_FW_QEMU_ADC                  the QEMU board variant (qemu_variant.cpp): the ADC codes
//                                     come from a host file through semihosting; at its end the
//                                     image drains the UART and leaves QEMU
//   AHRS_FW_TEST_ERASE_AT_MS=N        with AHRS_FW_QEMU_ADC: once N ms have passed, a
//                                     calibration store, whose erase waits at least
//                                     AHRS_FW_TEST_ERASE_STALL_MS with interrupts masked (QEMU's
//                                     flash controller is absent: its erases take no time)
//   AHRS_FW_TEST_CAL_DIGEST           the QEMU variant's calibration check: the digest of
//                                     calibrate() over all codes for every record of a host file,
//                                     printed through semihosting, then QEMU ends
#pragma once

#include <cstdint>

#include "ahrs/calibration.hpp"
#include "ahrs/fw/app.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"
#include "board.hpp"
#include "fault_record.hpp"

namespace ahrs::board {

/// The forced fall-back also gives the QEMU variant the tree QEMU really has: its core runs at
/// 168 MHz, so SysTick time is real time and 921600 baud can be divided from PCLK1.
constexpr hw::ClockConfig test_clock_config() {
  hw::ClockConfig c{};
#if defined(AHRS_FW_TEST_CLOCK_FALLBACK) || defined(AHRS_FW_QEMU_ADC)
  c.force_fault = hw::ClockFault::kHseNotReady;
#endif
  return c;
}

#ifdef AHRS_FW_TEST_STACK_OVERFLOW_AFTER_MS
inline volatile bool g_test_stop_recursion = false;  // never set: keeps the recursion unbounded

/// 16 bytes of stack per level (less than the guard region, so that the overflow must hit it),
/// and the frame is used after the call (no tail call, no loop).
[[gnu::noinline]] inline std::uint32_t recurse_without_bound(std::uint32_t depth) {
  volatile std::uint32_t frame[2];
  frame[0] = depth;
  if (g_test_stop_recursion) return frame[0];
  const std::uint32_t below = recurse_without_bound(depth + 1);
  asm volatile("" ::"r"(frame) : "memory");
  return below + frame[0];
}
#endif

#if defined(AHRS_FW_QEMU_ADC) || defined(AHRS_FW_TEST_CAL_DIGEST)
void prepare_qemu_variant(Board& board);  // qemu_variant.cpp
void service_qemu_variant(Board& board);
#endif

/// After the board is up, before the app exists.
inline void prepare_test_hooks([[maybe_unused]] Board& board) {
#if defined(AHRS_FW_QEMU_ADC) || defined(AHRS_FW_TEST_CAL_DIGEST)
  prepare_qemu_variant(board);
#endif
}

/// Every main-loop pass.
inline void run_test_hooks([[maybe_unused]] Board& board, [[maybe_unused]] fw::App& app) {
#if defined(AHRS_FW_QEMU_ADC)
  service_qemu_variant(board);
#endif
#ifdef AHRS_FW_TEST_ERASE_AT_MS
  // The explicit command of the board-control issue, stood in for by the clock.
  static bool stored = false;
  if (!stored && board.clock().millis() >= AHRS_FW_TEST_ERASE_AT_MS) {
    stored = true;
    board.flash().set_test_min_erase_ms(AHRS_FW_TEST_ERASE_STALL_MS);
    ahrs::Calibration c;
    c.gyro_null_valid = true;
    (void)app.store_calibration(c);  // fails to verify in QEMU; the stall is what matters
  }
#endif
#ifdef AHRS_FW_TEST_FAULT_AFTER_MS
  // The fault handler must record the fault and reset the chip; the next boot reports it and
  // runs normally.
  if (g_persistent.boots == 1 && board.clock().millis() >= AHRS_FW_TEST_FAULT_AFTER_MS) {
    (void)board.uart().drain(1'000'000);
    asm volatile("udf #0");
  }
#endif
#ifdef AHRS_FW_TEST_STACK_OVERFLOW_AFTER_MS
  if (g_persistent.boots == 1 && board.clock().millis() >= AHRS_FW_TEST_STACK_OVERFLOW_AFTER_MS) {
    (void)board.uart().drain(1'000'000);
    (void)recurse_without_bound(0);
  }
#endif
}

}  // namespace ahrs::board
