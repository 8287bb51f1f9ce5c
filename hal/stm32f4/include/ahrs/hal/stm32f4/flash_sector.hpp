// One sector of the STM32F405's internal flash as a FlashPage (the calibration record's home:
// sector 3, 16 KiB at 0x0800C000, reserved by the linker script).
//
//   FlashSector page(FlashSector::calibration_sector());
//   ahrs::Status s = page.erase();          // RAM-resident wait, bounded; kicks the IWDG
//   s = page.program(0, bytes);             // byte programming, verified
//
// Erase stalls every flash read, so instruction fetches too: the erase wait loop runs from SRAM
// (section .ramfunc) with interrupts masked, for at most kEraseBoundMs (a 16 KiB sector takes
// typ. 0.25-0.5 s, max 0.8 s at x32 parallelism, DS8626 table 40). The loop reloads the
// independent watchdog, whose timeout (500 ms) is shorter than the worst-case erase.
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

 private:
  [[nodiscard]] std::size_t DoSizeBytes() const override { return info_.size_bytes; }
  Status DoRead(std::size_t offset, std::span<std::byte> out) const override;
  Status DoErase() override;
  Status DoProgram(std::size_t offset, std::span<const std::byte> data) override;

  FlashSectorInfo info_;
};

}  // namespace ahrs::hal::stm32f4
