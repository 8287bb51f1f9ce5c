// Driver for the TI ADS8344 (16-bit, 8-channel, serial SAR ADC), and the board's pair of them.
//
// Facts from the datasheet (TI SBAS139E) that this driver relies on; the simulator's emulator
// (firmware/board/linux/sim, ahrs/sim/ads8344_emulator.hpp) implements the same facts
// independently:
//
//  * SPI mode 0 (DIN latched on DCLK rising, DOUT changes on DCLK falling), MSB first, CS low for
//    the whole conversion. The serial clock drives the conversion (external clock mode).
//  * Control byte (Table I): bit 7 S (start: the first 1 on DIN while idle), bits 6-4 A2-A0
//    (channel), bit 3 unused, bit 2 SGL/DIF (1 = single-ended against COM), bits 1-0 PD1-PD0.
//  * Single-ended channel select (Table I) is NOT binary: A2A1A0 = 000 CH0, 100 CH1, 001 CH2,
//    101 CH3, 010 CH4, 110 CH5, 011 CH6, 111 CH7. Differential (Table II): 000 CH0+/CH1-,
//    001 CH2+/CH3-, 010 CH4+/CH5-, 011 CH6+/CH7-, 100..111 the same pairs with the sign swapped.
//  * PD1-PD0 (Table V): 00 power-down between conversions (first conversion after it is valid),
//    10 internal clock mode, 01 reserved, 11 no power-down, external clock mode.
//  * External clock mode timing: clocks 1-8 carry the control byte (the input is acquired during
//    the last bits), clock 9 is the BUSY clock (DOUT low), clocks 10-25 carry D15..D0 MSB first,
//    then DOUT is low. So the result sits one clock late relative to byte boundaries: with 8-bit
//    transfers, byte 1 = 0 D15..D9, byte 2 = D8..D1, byte 3 bit 7 = D0.
//  * "24 clocks per conversion": the next control byte may start on clock 25, the clock that
//    carries D0, so a burst of N conversions takes 3 N + 1 bytes:
//        tx: C0 00 00 C1 00 00 ... C(N-1) 00 00 00
//        rx: 00 aa bb cc ..: code(i) = (rx[3i+1] & 0x7F) << 9 | rx[3i+2] << 1 | rx[3i+3] >> 7
//  * Output coding: straight binary, code = (V(+IN) - V(-IN)) / VREF * 65536, clipped to
//    0..65535.
//
// Reply checks (what a broken bus looks like): the BUSY bit (rx[3i+1] bit 7) and the seven clocks
// after D0 (rx[3i+3] bits 6..0) must read 0. MISO stuck high or floating fails them; MISO stuck low
// reads all codes 0 and is reported as kUnavailable when every channel of a chip reads 0.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/hal/spi.hpp"
#include "ahrs/sample.hpp"
#include "ahrs/status.hpp"

namespace ahrs::fw {

/// Bits of the ADS8344 control byte (datasheet Table I).
enum class Ads8344Bit : std::uint8_t {
  kStart = 0x80,        ///< S
  kSingleEnded = 0x04,  ///< SGL/DIF = 1
};

/// PD1-PD0 field (datasheet Table V).
enum class Ads8344PowerMode : std::uint8_t {
  kPowerDownBetween = 0b00,  ///< auto power-down after each conversion, external clock
  kReserved = 0b01,          ///< do not use
  kInternalClock = 0b10,     ///< conversion clocked internally; read the result after t_conv
  kExternalClock = 0b11,     ///< always powered, external clock (what this driver uses)
};

/// Input selection: single-ended (channel against COM) or a differential pair.
enum class Ads8344Input : std::uint8_t { kSingleEnded, kDifferential };

inline constexpr std::size_t kAds8344Channels = 8;
inline constexpr std::size_t kAds8344BytesPerConversion = 3;  ///< 24 clocks per conversion

/// A2-A0 for a single-ended channel 0..7 (Table I: A0 selects the upper half... see above).
constexpr std::uint8_t ads8344_single_ended_address(std::uint8_t channel) {
  // CH(2k) -> A2=0, A1A0=k; CH(2k+1) -> A2=1, A1A0=k.
  return static_cast<std::uint8_t>(((channel & 1U) << 2) | (channel >> 1));
}

/// The control byte for a conversion. For differential input, `channel` is the +IN channel
/// (0..7); its pair is channel ^ 1.
constexpr std::byte ads8344_control(std::uint8_t channel, Ads8344Input input,
                                    Ads8344PowerMode mode) {
  std::uint8_t address = 0;
  std::uint8_t c = static_cast<std::uint8_t>(static_cast<std::uint8_t>(Ads8344Bit::kStart) |
                                             static_cast<std::uint8_t>(mode));
  if (input == Ads8344Input::kSingleEnded) {
    address = ads8344_single_ended_address(channel & 7U);
    c = static_cast<std::uint8_t>(c | static_cast<std::uint8_t>(Ads8344Bit::kSingleEnded));
  } else {
    // Pair p = channel / 2 in A1A0; A2 = 1 when the odd channel is +IN.
    address = static_cast<std::uint8_t>(((channel & 1U) << 2) | ((channel >> 1) & 3U));
  }
  return std::byte{static_cast<std::uint8_t>(c | (address << 4))};
}

/// Extracts conversion `i` of a burst reply (see the header comment).
constexpr std::uint16_t ads8344_code(std::span<const std::byte> rx, std::size_t i) {
  const auto b1 = static_cast<std::uint32_t>(rx[3 * i + 1]);
  const auto b2 = static_cast<std::uint32_t>(rx[3 * i + 2]);
  const auto b3 = static_cast<std::uint32_t>(rx[3 * i + 3]);
  return static_cast<std::uint16_t>(((b1 & 0x7FU) << 9) | (b2 << 1) | (b3 >> 7));
}

/// One ADS8344 on a chip select of a SPI bus: bursts of up to 8 single-ended conversions.
class Ads8344 {
 public:
  /// Most conversions per burst, and the matching buffer size.
  static constexpr std::size_t kMaxBurst = kAds8344Channels;
  static constexpr std::size_t kMaxBurstBytes = kAds8344BytesPerConversion * kMaxBurst + 1;

  Ads8344(hal::SpiBus& bus, std::uint8_t chip_select) : bus_(bus), cs_(chip_select) {}

  /// Converts `channels` (each 0..7, single-ended, external clock) in one CS-low burst of
  /// 3 N + 1 bytes and writes the codes into `codes_out` (same length). kDataLoss when the reply
  /// fails the BUSY / trailing-zero checks, kUnavailable when every code is 0 (MISO stuck low or
  /// chip absent with a pull-down), bus errors as the bus returns them. `codes_out` is written
  /// in every case (0 on failure) so callers never see stale values.
  Status read_burst(std::span<const std::uint8_t> channels, std::span<std::uint16_t> codes_out);

  /// The burst's bus transfer alone (finish_burst() checks it and takes the codes).
  Status run_burst(std::span<const std::uint8_t> channels);

  /// The same burst, asynchronously: starts it and returns (the bytes live in this object);
  /// `done.on_spi_done()` follows, then finish_burst() takes the codes. Errors as
  /// SpiBus::start_transfer() and kInvalidArgument for bad channels (done is not called then).
  Status start_burst(std::span<const std::uint8_t> channels, hal::SpiCompletion& done);
  /// The codes of the burst that ended with `bus_status`; checks and results as read_burst().
  Status finish_burst(Status bus_status, std::span<std::uint16_t> codes_out) const;

  /// One conversion with explicit input mode and power mode (bring-up and tests).
  Result<std::uint16_t> read_one(std::uint8_t channel, Ads8344Input input, Ads8344PowerMode mode);

  [[nodiscard]] std::uint8_t chip_select() const { return cs_; }

 private:
  Status prepare(std::span<const std::uint8_t> channels);

  hal::SpiBus& bus_;
  std::uint8_t cs_;
  std::size_t n_ = 0;  ///< conversions of the burst prepared last
  std::array<std::byte, kMaxBurstBytes> tx_{};
  std::array<std::byte, kMaxBurstBytes> rx_{};
};

/// Where each of the nine sample channels is wired: chip (chip select) and ADS8344 input.
struct AdcChannelMap {
  struct Entry {
    std::uint8_t chip;
    std::uint8_t input;
  };
  std::array<Entry, kChannelCount> entries;
};

/// The board's wiring (docs/simulated-board.md): chip 0 (CS0) CH0-CH2 accel X Y Z, CH3-CH5 gyro
/// X Y Z; chip 1 (CS1) CH0-CH2 magnetometer X Y Z. Spare: chip 0 CH6-7, chip 1 CH3-7.
inline constexpr AdcChannelMap kBoardChannelMap{{{
    {0, 0},
    {0, 1},
    {0, 2},  // accel X Y Z
    {0, 3},
    {0, 4},
    {0, 5},  // gyro X Y Z
    {1, 0},
    {1, 1},
    {1, 2},  // mag X Y Z
}}};

/// Per-burst result of reading the nine channels.
struct AdcReadReport {
  Status status;                      ///< first failure of either chip, ok when both were good
  std::uint8_t failed_chips = 0;      ///< bit c set: chip c failed its reply checks or the bus
  std::uint16_t railed_channels = 0;  ///< bit i set: sample channel i read 0 or 65535
};

/// Told when an asynchronous sample-set read has ended (interrupt context with a DMA bus).
class AdcReadHandler {
 public:
  virtual void on_adc_read(const AdcReadReport& report, const RawSample& sample) = 0;

 protected:
  ~AdcReadHandler() = default;
};

/// Both ADS8344 of the board on one bus: reads all nine channels in two bursts (19 + 10 bytes).
class AdcPair final : private hal::SpiCompletion {
 public:
  /// Bytes clocked per sample set with kBoardChannelMap (6 + 3 conversions).
  static constexpr std::size_t kBytesPerSampleSet = (3 * 6 + 1) + (3 * 3 + 1);

  explicit AdcPair(hal::SpiBus& bus, const AdcChannelMap& map = kBoardChannelMap);

  /// Reads one sample set into `out` (channels of a failed chip read 0).
  AdcReadReport read(RawSample& out);

  /// Starts reading one sample set: the two bursts run one after the other (on a DMA bus
  /// without the CPU), then `handler.on_adc_read()` gets the report and the sample, exactly once
  /// (before start_read() returns on a bus without DMA). kResourceExhausted while a read is still
  /// running (nothing started, no call).
  Status start_read(AdcReadHandler& handler);
  /// True from start_read() until the handler has been called.
  [[nodiscard]] bool busy() const { return busy_; }
  /// Ends a read still running: the handler gets it as failed (kDeadlineExceeded).
  void abort();

 private:
  void on_spi_done(Status status) override;
  void take_chip(std::size_t c, Status bus_status);  // codes of chip c into sample_, report_
  void start_chips_from(std::size_t c);
  [[nodiscard]] std::span<const std::uint8_t> inputs(std::size_t c) const {
    return {slot_input_[c].data(), slots_[c]};
  }

  hal::SpiBus& bus_;
  std::array<Ads8344, 2> chips_;
  // Per chip: which sample channel each burst slot fills.
  std::array<std::array<std::uint8_t, kAds8344Channels>, 2> slot_channel_{};
  std::array<std::array<std::uint8_t, kAds8344Channels>, 2> slot_input_{};
  std::array<std::uint8_t, 2> slots_{};
  // The read in progress (start_read() to the handler call).
  AdcReadHandler* handler_ = nullptr;
  AdcReadReport report_{};
  RawSample sample_{};
  std::size_t chip_ = 0;
  volatile bool busy_ = false;
  bool aborting_ = false;
};

}  // namespace ahrs::fw
