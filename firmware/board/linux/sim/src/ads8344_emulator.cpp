// ADS8344 emulator: the serial interface clock by clock (see the header for the datasheet facts).
#include "ahrs/sim/ads8344_emulator.hpp"

#include <cmath>

namespace ahrs::sim {
namespace {

constexpr std::uint8_t kSglBit = 0x04;
constexpr std::uint8_t kPdMask = 0x03;
constexpr std::uint8_t kPdPowerDownBetween = 0b00;
constexpr std::uint8_t kPdReserved = 0b01;
constexpr std::uint8_t kPdInternalClock = 0b10;

}  // namespace

Ads8344Emulator::Ads8344Emulator(double vref_v, std::uint64_t seed) : vref_v_(vref_v), rng_(seed) {}

std::uint16_t Ads8344Emulator::code_for(double diff_v) const {
  if (!(diff_v > 0.0)) return 0;  // also NaN
  const double c = std::floor(diff_v / vref_v_ * 65536.0);
  if (c >= 65535.0) return 65535;
  return static_cast<std::uint16_t>(c);
}

double Ads8344Emulator::channel_v(std::size_t ch) const {
  if (is_dead(ch)) return 0.0;
  if (is_saturated(ch)) return vref_v_ * 1.1;
  return inputs_[ch];
}

std::uint16_t Ads8344Emulator::convert(std::uint8_t control) const {
  const std::uint8_t a = static_cast<std::uint8_t>((control >> 4) & 0x07U);
  const std::uint8_t a2 = static_cast<std::uint8_t>(a >> 2);
  const std::uint8_t a10 = static_cast<std::uint8_t>(a & 0x03U);
  if ((control & kSglBit) != 0) {
    // Table I: A1A0 picks the pair, A2 the odd member.
    const std::size_t ch = static_cast<std::size_t>(a10 * 2 + a2);
    if (is_dead(ch)) return 0;
    if (is_saturated(ch)) return 65535;
    return code_for(channel_v(ch) - com_v_);
  }
  // Table II: pair a10; A2 = 0: even channel is +IN, A2 = 1: odd channel is +IN.
  const std::size_t even = static_cast<std::size_t>(a10 * 2);
  const std::size_t plus = even + a2;
  const std::size_t minus = even + (1U - a2);
  return code_for(channel_v(plus) - channel_v(minus));
}

void Ads8344Emulator::select() {
  selected_ = true;
  receiving_ = false;
  control_bits_ = 0;
  out_bits_ = 0;
  out_is_result_ = false;
  if (internal_pending_) {
    // Internal clock mode: the finished result waits behind one leading zero.
    out_ = internal_code_;
    out_bits_ = 17;
    out_is_result_ = true;
    internal_pending_ = false;
  }
}

void Ads8344Emulator::deselect() {
  if (receiving_ || (out_is_result_ && out_bits_ > 0)) ++counters_.aborted;
  selected_ = false;
  receiving_ = false;
  control_bits_ = 0;
  out_bits_ = 0;
  out_is_result_ = false;
}

void Ads8344Emulator::start_conversion(std::uint8_t control) {
  ++counters_.conversions;
  powered_down_ = false;
  const std::uint8_t pd = control & kPdMask;
  const std::uint16_t code = convert(control);
  if (pd == kPdInternalClock) {
    ++counters_.internal_clock;
    internal_pending_ = true;
    internal_code_ = code;
    return;  // DOUT stays low for the rest of this session
  }
  if (pd == kPdReserved) ++counters_.reserved_mode;
  // BUSY clock (0) then D15..D0: 17 bits. Reserved mode: undefined, emulated as zeros.
  out_ = pd == kPdReserved ? 0U : code;
  out_bits_ = 17;
  out_is_result_ = true;
  pending_powerdown_ = pd == kPdPowerDownBetween;
}

bool Ads8344Emulator::clock(bool din) {
  ++counters_.clocks;
  bool dout = false;
  bool accept_din = true;
  if (out_bits_ > 0) {
    --out_bits_;
    dout = ((out_ >> out_bits_) & 1U) != 0;
    if (out_bits_ > 0) {
      accept_din = !out_is_result_;  // converting: BUSY clock through D1 ignore DIN
    } else if (out_is_result_) {
      ++counters_.results_completed;
      out_is_result_ = false;
      if (pending_powerdown_) {
        powered_down_ = true;
        pending_powerdown_ = false;
        ++counters_.power_downs;
      }
    }
  }
  if (accept_din) {
    if (!receiving_) {
      if (din) {
        receiving_ = true;
        control_ = 1;
        control_bits_ = 1;
      }
    } else {
      control_ = static_cast<std::uint8_t>((control_ << 1) | (din ? 1U : 0U));
      if (++control_bits_ == 8) {
        receiving_ = false;
        start_conversion(control_);
      }
    }
  } else if (din) {
    ++counters_.ignored_din_ones;
  }
  return dout;
}

std::uint8_t Ads8344Emulator::exchange(std::uint8_t mosi) {
  std::uint8_t miso = 0;
  for (int bit = 7; bit >= 0; --bit) {
    const bool din = ((mosi >> bit) & 1U) != 0;
    bool dout = selected_ ? clock(din) : true;  // not selected: DOUT high-Z, pulled up
    switch (miso_) {
      case MisoFault::kNone:
        break;
      case MisoFault::kStuckLow:
        dout = false;
        break;
      case MisoFault::kStuckHigh:
        dout = true;
        break;
      case MisoFault::kFloating:
        dout = (rng_() & 1U) != 0;
        break;
    }
    miso = static_cast<std::uint8_t>((miso << 1) | (dout ? 1U : 0U));
  }
  return miso;
}

}  // namespace ahrs::sim
