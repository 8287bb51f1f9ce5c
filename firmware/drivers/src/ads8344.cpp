// ADS8344 driver: bursts of conversions at 24 clocks each (see the header for the datasheet facts).
#include "ahrs/fw/ads8344.hpp"

#include <algorithm>

namespace ahrs::fw {
namespace {

constexpr std::byte kZero{0};

// Reply checks of conversion i: BUSY clock low, the 7 clocks after D0 low.
bool reply_ok(std::span<const std::byte> rx, std::size_t i) {
  const bool busy_low = (static_cast<std::uint8_t>(rx[3 * i + 1]) & 0x80U) == 0;
  const bool tail_low = (static_cast<std::uint8_t>(rx[3 * i + 3]) & 0x7FU) == 0;
  return busy_low && tail_low;
}

}  // namespace

Status Ads8344::read_burst(std::span<const std::uint8_t> channels,
                           std::span<std::uint16_t> codes_out) {
  const std::size_t n = channels.size();
  if (n == 0 || n > kMaxBurst || codes_out.size() != n) return StatusCode::kInvalidArgument;
  std::fill(codes_out.begin(), codes_out.end(), std::uint16_t{0});

  std::array<std::byte, kMaxBurstBytes> tx{};
  std::array<std::byte, kMaxBurstBytes> rx{};
  const std::size_t bytes = kAds8344BytesPerConversion * n + 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (channels[i] >= kAds8344Channels) return StatusCode::kInvalidArgument;
    tx[3 * i] =
        ads8344_control(channels[i], Ads8344Input::kSingleEnded, Ads8344PowerMode::kExternalClock);
    tx[3 * i + 1] = kZero;
    tx[3 * i + 2] = kZero;
  }
  tx[bytes - 1] = kZero;  // clocks out the last D0; no new start bit

  const std::span<const std::byte> txs(tx.data(), bytes);
  const std::span<std::byte> rxs(rx.data(), bytes);
  if (Status s = bus_.transfer(cs_, txs, rxs); !s.ok()) return s;

  bool any_nonzero = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!reply_ok(rxs, i)) {
      std::fill(codes_out.begin(), codes_out.end(), std::uint16_t{0});
      return StatusCode::kDataLoss;
    }
    codes_out[i] = ads8344_code(rxs, i);
    any_nonzero = any_nonzero || codes_out[i] != 0;
  }
  // The first byte clocks only the control byte in; DOUT stays low while the chip is idle.
  if (static_cast<std::uint8_t>(rxs[0]) != 0) {
    std::fill(codes_out.begin(), codes_out.end(), std::uint16_t{0});
    return StatusCode::kDataLoss;
  }
  if (!any_nonzero) return StatusCode::kUnavailable;
  return Status::Ok();
}

Result<std::uint16_t> Ads8344::read_one(std::uint8_t channel, Ads8344Input input,
                                        Ads8344PowerMode mode) {
  if (channel >= kAds8344Channels) return StatusCode::kInvalidArgument;
  if (mode == Ads8344PowerMode::kReserved) return StatusCode::kInvalidArgument;
  if (mode == Ads8344PowerMode::kInternalClock) {
    // Internal clock: send the control byte, release CS; the chip converts on its own clock
    // (t_conv, about 8 us at 5 V; the caller's next bus access comes later than that), then a
    // second CS-low session clocks out one zero and D15..D0: same alignment as external mode.
    const std::array<std::byte, 1> ctl{ads8344_control(channel, input, mode)};
    if (Status s = bus_.transfer(cs_, ctl, {}); !s.ok()) return s;
    std::array<std::byte, 3> tx{};
    std::array<std::byte, 3> rx{};
    if (Status s = bus_.transfer(cs_, tx, rx); !s.ok()) return s;
    const auto b0 = static_cast<std::uint32_t>(rx[0]);
    const auto b1 = static_cast<std::uint32_t>(rx[1]);
    const auto b2 = static_cast<std::uint32_t>(rx[2]);
    if ((b0 & 0x80U) != 0 || (b2 & 0x7FU) != 0) return StatusCode::kDataLoss;
    return static_cast<std::uint16_t>(((b0 & 0x7FU) << 9) | (b1 << 1) | (b2 >> 7));
  }
  std::array<std::byte, 4> tx{ads8344_control(channel, input, mode), kZero, kZero, kZero};
  std::array<std::byte, 4> rx{};
  if (Status s = bus_.transfer(cs_, tx, rx); !s.ok()) return s;
  if (static_cast<std::uint8_t>(rx[0]) != 0 || !reply_ok(rx, 0)) return StatusCode::kDataLoss;
  return ads8344_code(rx, 0);
}

AdcPair::AdcPair(hal::SpiBus& bus, const AdcChannelMap& map)
    : chips_{Ads8344(bus, 0), Ads8344(bus, 1)} {
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    const auto& e = map.entries[ch];
    const std::size_t c = e.chip & 1U;
    if (slots_[c] >= kAds8344Channels) continue;
    slot_channel_[c][slots_[c]] = static_cast<std::uint8_t>(ch);
    slot_input_[c][slots_[c]] = e.input;
    ++slots_[c];
  }
}

AdcReadReport AdcPair::read(RawSample& out) {
  AdcReadReport report;
  for (std::size_t c = 0; c < chips_.size(); ++c) {
    const std::size_t n = slots_[c];
    if (n == 0) continue;
    std::array<std::uint16_t, kAds8344Channels> codes{};
    const Status s = chips_[c].read_burst(std::span<const std::uint8_t>(slot_input_[c].data(), n),
                                          std::span<std::uint16_t>(codes.data(), n));
    if (!s.ok()) {
      report.failed_chips = static_cast<std::uint8_t>(report.failed_chips | (1U << c));
      if (report.status.ok()) report.status = s;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t ch = slot_channel_[c][i];
      out.codes[ch] = codes[i];
      if (s.ok() && (codes[i] == 0 || codes[i] == 0xFFFF)) {
        report.railed_channels = static_cast<std::uint16_t>(report.railed_channels | (1U << ch));
      }
    }
  }
  return report;
}

}  // namespace ahrs::fw
