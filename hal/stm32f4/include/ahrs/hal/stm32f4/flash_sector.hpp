// One sector of the STM32F405's internal flash as a FlashPage (the calibration record's home:
// sector 3, 16 KiB at 0x0800C000, reserved by the linker script).
//
//   FlashSector page(FlashSector::calibration_sector());
//   ahrs::Status s = page.erase();          // RAM-resident wait, bounded; kicks the IWDG
//   s = page.program(0, bytes);             // byte programming, verified
//
// Erase stalls every flash read, so instruction fetches too: the erase wait loop runs from SRAM
// (section .ramfunc) with interrupts masked, for at most kEraseBoundMs (a 16 KiB sector takes
// typ. 250 ms, max 500 ms at x32 parallelism; 400 / 800 ms at x8, DS8626 "Flash memory
// programming"). The loop reloads the independent watchdog, whose timeout (500 ms) is shorter
// than the worst-case erase, and counts the SysTick wraps that the masked SysTick interrupt cannot
// count, so that the monotonic clock (SysTickClock) comes out of the erase right: the time base
// survives it. The sample timer's ticks in that time are the app's business (App stops it).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ahrs/hal/flash.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"

namespace ahrs::hal::stm32f4 {

struct FlashSectorInfo {
  std::uintptr_t address = 0;
  std::size_t size_bytes = 0;
  std::uint8_t number = 0;  ///< FLASH_CR.SNB
};

class FlashSector final : public hal::FlashPage {
 public:
  static constexpr std::uint32_t kEraseBoundMs = 2'000;
  static constexpr std::uint32_t kProgramPolls = 10'000;  ///< byte program: typ. 16 us

  /// The wait bounds follow the clock tree as configured when the erase runs (current_clocks()).
  explicit FlashSector(const FlashSectorInfo& info) : info_(info) {}

  /// The sector the linker script reserves for the calibration record.
  static FlashSectorInfo calibration_sector();

  /// Fault injection for test images only: every erase waits at least `ms` (QEMU has no flash
  /// controller, so its erases end at once).
  void set_test_min_erase_ms(std::uint32_t ms) { test_min_erase_ms_ = ms; }

 private:
  [[nodiscard]] std::size_t DoSizeBytes() const override { return info_.size_bytes; }
  Status DoRead(std::size_t offset, std::span<std::byte> out) const override;
  Status DoErase() override;
  Status DoProgram(std::size_t offset, std::span<const std::byte> data) override;

  FlashSectorInfo info_;
  std::uint32_t test_min_erase_ms_ = 0;
};

}  // namespace ahrs::hal::stm32f4
