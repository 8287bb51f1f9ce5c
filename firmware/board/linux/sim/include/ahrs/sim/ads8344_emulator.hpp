// Emulator of the TI ADS8344 (16-bit, 8-channel SAR ADC) at the level of its serial interface,
// written from the datasheet (SBAS139E), independently of the driver in firmware/drivers:
//
//  * Every DCLK is emulated: one DIN bit in, one DOUT bit out (SPI mode 0, MSB first).
//  * Idle: DOUT low; the first 1 on DIN is the start bit S of a control byte
//    S A2 A1 A0 - SGL/DIF PD1 PD0 (Table I).
//  * Channel decode: single-ended A2A1A0 = 000 CH0, 100 CH1, 001 CH2, 101 CH3, 010 CH4, 110 CH5,
//    011 CH6, 111 CH7 against COM; differential 000 CH0+/CH1-, 001 CH2+/CH3-, 010 CH4+/CH5-,
//    011 CH6+/CH7-, 1xx the same pairs reversed (Table II).
//  * The input is sampled when the control byte completes. External clock mode (PD = 11, and 00
//    which also powers down after the conversion): the next clock is the BUSY clock (DOUT low),
//    the 16 after it carry D15..D0, then DOUT is low. While converting (BUSY clock through D1)
//    DIN is ignored; the clock carrying D0 may carry the next start bit (24 clocks per
//    conversion). Ignored 1 bits on DIN are counted (a driver starting too early shows up).
//  * Internal clock mode (PD = 10): the chip converts on its own clock after the control byte;
//    DOUT stays low for the rest of that CS-low session; the result is clocked out in the next
//    session as one 0 then D15..D0 (the caller waits t_conv between; time is not modelled).
//  * PD = 01 is reserved: the result is undefined; the emulator outputs zeros and counts it.
//  * CS high aborts a control byte or a conversion in progress (its result is lost).
//  * Coding: straight binary, code = floor((V+ - V-) / VREF * 65536) clipped to 0..65535.
//
// Fault injection: MISO stuck low / stuck high / floating (random bits), a dead channel (input
// open: reads 0), a saturated channel (input over VREF: reads 65535).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>

#include "ahrs/sim/spi_slave.hpp"

namespace ahrs::sim {

enum class MisoFault : std::uint8_t { kNone, kStuckLow, kStuckHigh, kFloating };

class Ads8344Emulator final : public SpiSlave {
 public:
  static constexpr std::size_t kChannels = 8;

  struct Counters {
    std::uint64_t clocks = 0;
    std::uint64_t conversions = 0;        ///< control bytes accepted
    std::uint64_t results_completed = 0;  ///< conversions whose D0 was clocked out
    std::uint64_t aborted = 0;            ///< conversions cut short by CS high
    std::uint64_t ignored_din_ones = 0;   ///< 1 bits on DIN while converting
    std::uint64_t reserved_mode = 0;      ///< control bytes with PD = 01
    std::uint64_t power_downs = 0;        ///< auto power-downs (PD = 00) after a conversion
    std::uint64_t internal_clock = 0;     ///< internal-clock conversions
  };

  explicit Ads8344Emulator(double vref_v = 5.0, std::uint64_t seed = 1);

  /// Analog input of channel 0..7, volts (against ground).
  void set_input(std::size_t channel, double volts) { inputs_[channel & 7U] = volts; }
  [[nodiscard]] double input(std::size_t channel) const { return inputs_[channel & 7U]; }
  /// Voltage of the COM pin (single-ended -IN), volts.
  void set_com(double volts) { com_v_ = volts; }

  void set_miso_fault(MisoFault f) { miso_ = f; }
  /// Channel reads 0 (open input). -1 clears.
  void set_dead_channel(int channel) { dead_ = channel; }
  /// Channel reads 65535 (input over VREF). -1 clears.
  void set_saturated_channel(int channel) { saturated_ = channel; }

  /// The ideal code for a differential voltage (also used by tests).
  [[nodiscard]] std::uint16_t code_for(double diff_v) const;

  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] bool powered_down() const { return powered_down_; }

  // SpiSlave
  void select() override;
  void deselect() override;
  std::uint8_t exchange(std::uint8_t mosi) override;

  /// One DCLK: DIN bit in, DOUT bit out (before fault injection is applied).
  bool clock(bool din);

 private:
  void start_conversion(std::uint8_t control);
  [[nodiscard]] std::uint16_t convert(std::uint8_t control) const;
  [[nodiscard]] double channel_v(std::size_t ch) const;
  [[nodiscard]] bool is_dead(std::size_t ch) const {
    return dead_ >= 0 && ch == std::size_t(dead_);
  }
  [[nodiscard]] bool is_saturated(std::size_t ch) const {
    return saturated_ >= 0 && ch == std::size_t(saturated_);
  }

  double vref_v_;
  double com_v_ = 0.0;
  std::array<double, kChannels> inputs_{};
  MisoFault miso_ = MisoFault::kNone;
  int dead_ = -1;
  int saturated_ = -1;
  std::mt19937_64 rng_;

  bool selected_ = false;
  bool receiving_ = false;  // collecting control bits
  std::uint8_t control_ = 0;
  std::uint8_t control_bits_ = 0;
  std::uint32_t out_ = 0;       // DOUT shift register, MSB = next bit
  std::uint8_t out_bits_ = 0;   // bits left in out_
  bool out_is_result_ = false;  // out_ holds a conversion result (for counters)
  bool powered_down_ = true;
  bool pending_powerdown_ = false;
  bool internal_pending_ = false;  // internal-clock result waits for the next CS-low session
  std::uint16_t internal_code_ = 0;
  Counters counters_{};
};

}  // namespace ahrs::sim
