// SPI1 master (PA5 SCK, PA6 MISO, PA7 MOSI, AF5) with GPIO chip selects, 8-bit frames, MSB first.
//
// transfer() is polled; every flag wait is bounded: a dead bus returns kDeadlineExceeded (the app
// counts it as an SPI fault) and the peripheral is reset for the next transfer.
// start_transfer() runs on DMA2 (stream 0 channel 3 SPI1_RX, stream 3 channel 3 SPI1_TX, RM0090
// table 43): the CPU sets the streams up and returns; the RX stream's transfer-complete interrupt
// raises CS and calls the completion. A sample set (two bursts, 29 bytes at 1.3 MHz, 177 us on
// the wire) then costs the CPU three short interrupts instead of 190 us of polling. Where DMA2
// does not answer (init() probes it; QEMU has none) start_transfer() is the polled transfer.
//
//   Spi1Master spi({.chip_selects = {Pin{Port::kA, 4}, Pin{Port::kC, 4}}, .max_clock_hz =
//   2'400'000}); ahrs::Status s = spi.init(clocks);   // mode 0, SCLK = PCLK2 / 2^k <= max_clock_hz
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "ahrs/hal/spi.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"
#include "ahrs/hal/stm32f4/gpio.hpp"

namespace ahrs::hal::stm32f4 {

struct Spi1Config {
  static constexpr std::size_t kMaxChips = 4;
  std::array<Pin, kMaxChips> chip_selects{Pin{Port::kA, 4}, Pin{Port::kC, 4}};
  std::uint8_t chip_count = 2;
  std::uint32_t max_clock_hz = 2'400'000;  ///< ADS8344 at 5 V: f_DCLK <= 2.4 MHz (24 x 100 kHz)
  bool cpol = false;                       ///< mode 0 for the ADS8344
  bool cpha = false;
};

class Spi1Master final : public hal::SpiBus {
 public:
  explicit Spi1Master(const Spi1Config& config) : config_(config) {}

  /// Pins, clock divider and mode. kInvalidArgument when no divider reaches max_clock_hz.
  Status init(const ClockTree& tree);

  /// Transfers that timed out since init (the app counts its own faults; this is the bus view).
  [[nodiscard]] std::uint32_t timeouts() const { return timeouts_; }
  /// True when start_transfer() uses DMA2.
  [[nodiscard]] bool dma() const { return dma_; }
  /// DMA2 stream 0 (SPI1_RX) interrupt body.
  void on_rx_dma_interrupt();

  /// Largest SCLK = pclk / 2^(br+1) <= max_hz; returns br 0..7, or 8 when none fits.
  static constexpr std::uint32_t divider_code(std::uint32_t pclk_hz, std::uint32_t max_hz) {
    for (std::uint32_t br = 0; br < 8; ++br) {
      if ((pclk_hz >> (br + 1)) <= max_hz) return br;
    }
    return 8;
  }

 private:
  Status DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                    std::span<std::byte> rx) override;
  Status DoStartTransfer(std::uint8_t chip, std::span<const std::byte> tx, std::span<std::byte> rx,
                         hal::SpiCompletion& done) override;
  void DoAbort() override;
  void finish(Status status);  // the DMA transfer has ended: CS high, streams off, completion
  bool probe_dma();
  [[nodiscard]] std::uint8_t DoChipCount() const override { return config_.chip_count; }
  [[nodiscard]] std::uint32_t DoClockHz() const override { return clock_hz_; }
  void recover();

  Spi1Config config_;
  std::uint32_t clock_hz_ = 0;
  std::uint32_t polls_per_byte_ = 0;
  std::uint32_t cr1_ = 0;
  std::uint32_t timeouts_ = 0;
  hal::SpiCompletion* volatile done_ = nullptr;  ///< the DMA transfer in flight
  std::uint8_t chip_ = 0;
  bool dma_ = false;
  bool ready_ = false;
};

static_assert(Spi1Master::divider_code(84'000'000, 2'400'000) == 5);  // /64: 1.3125 MHz
static_assert(Spi1Master::divider_code(16'000'000, 2'400'000) == 2);  // /8: 2 MHz

}  // namespace ahrs::hal::stm32f4
