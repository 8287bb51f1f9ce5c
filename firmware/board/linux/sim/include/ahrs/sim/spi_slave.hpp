// The simulated SPI bus: a SpiBus whose chip selects lead to emulated SPI slaves.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/hal/spi.hpp"

namespace ahrs::sim {

/// An emulated device on a SPI bus, one byte (8 clocks, MSB first, mode 0) at a time.
class SpiSlave {
 public:
  virtual ~SpiSlave() = default;
  virtual void select() = 0;                             ///< CS falling edge
  virtual void deselect() = 0;                           ///< CS rising edge
  virtual std::uint8_t exchange(std::uint8_t mosi) = 0;  ///< 8 clocks: MOSI in, MISO out
};

/// SpiBus backend that clocks emulated slaves. A chip select with no slave reads 0xFF (MISO
/// pulled up). Counts bytes so that bus time per tick can be reported.
class SimulatedSpiBus final : public hal::SpiBus {
 public:
  static constexpr std::size_t kMaxChips = 4;

  explicit SimulatedSpiBus(std::uint32_t clock_hz = 1'312'500) : clock_hz_(clock_hz) {}

  /// Attaches `slave` to chip select `chip` (< kMaxChips); the bus has max(chip)+1 selects.
  void attach(std::uint8_t chip, SpiSlave& slave);
  /// Makes every transfer fail with `s` (a broken bus or a timeout), Ok clears.
  void inject_failure(Status s) { failure_ = s; }

  [[nodiscard]] std::uint64_t bytes_clocked() const { return bytes_; }
  [[nodiscard]] std::uint64_t transfers() const { return transfers_; }

 private:
  Status DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                    std::span<std::byte> rx) override;
  [[nodiscard]] std::uint8_t DoChipCount() const override { return chips_; }
  [[nodiscard]] std::uint32_t DoClockHz() const override { return clock_hz_; }

  std::uint32_t clock_hz_;
  std::array<SpiSlave*, kMaxChips> slaves_{};
  std::uint8_t chips_ = 0;
  Status failure_ = Status::Ok();
  std::uint64_t bytes_ = 0;
  std::uint64_t transfers_ = 0;
};

}  // namespace ahrs::sim
