// The QEMU board variant's ADC: the board's two ADS8344 as a SpiBus whose codes come from a host
// file through semihosting, so that the real image's sample path (the app, the ADS8344 driver,
// the encoder) runs on the emulated Cortex-M4 with known codes. QEMU's SPI1 has no device
// behind it (reads 0); this bus takes its place, behind the same interface.
//
// File: sample sets of nine little-endian u16 codes in RawSample order (accel xyz, gyro xyz,
// mag xyz), 18 bytes each, nothing else. A set is taken from the file when a channel is asked for
// again (the app reads each channel once per tick); after the last set every transfer fails
// with kUnavailable and at_end() is true.
//
// The replies follow the ADS8344 datasheet (SBAS139E) in external-clock mode, independent of the
// driver's code: control byte at 3i (S bit 7, A2-A0 bits 6-4 with Table I's channel order,
// SGL/DIF bit 2 = 1, PD1-PD0 = 11), then BUSY low, D15..D0 from the 10th clock: byte 3i+1 =
// 0 D15..D9, byte 3i+2 = D8..D1, byte 3i+3 bit 7 = D0. Anything else gets no conversion (zeros).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/hal/spi.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::board {

class SemihostedAdcBus final : public hal::SpiBus {
 public:
  /// Opens `path` on the host. False when it cannot be opened (every transfer fails then).
  bool open(const char* path);
  [[nodiscard]] bool at_end() const { return at_end_; }
  [[nodiscard]] std::uint32_t sets_read() const { return sets_read_; }

 private:
  Status DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                    std::span<std::byte> rx) override;
  [[nodiscard]] std::uint8_t DoChipCount() const override { return 2; }
  [[nodiscard]] std::uint32_t DoClockHz() const override { return 1'312'500; }
  bool next_set();
  /// The code for input `input` of chip `chip`; takes the next set when it was served already.
  bool code_for(std::uint8_t chip, std::uint8_t input, std::uint16_t& code);

  int fd_ = -1;
  bool at_end_ = false;
  bool have_set_ = false;
  std::uint32_t sets_read_ = 0;
  std::uint16_t served_ = 0;  ///< bit 8 chip + input: served from the current set
  RawSample set_{};
};

}  // namespace ahrs::board
