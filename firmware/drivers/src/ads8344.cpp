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

Status Ads8344::prepare(std::span<const std::uint8_t> channels) {
  const std::size_t n = channels.size();
  if (n == 0 || n > kMaxBurst) return StatusCode::kInvalidArgument;
  for (std::size_t i = 0; i < n; ++i) {
    if (channels[i] >= kAds8344Channels) return StatusCode::kInvalidArgument;
    tx_[3 * i] =
        ads8344_control(channels[i], Ads8344Input::kSingleEnded, Ads8344PowerMode::kExternalClock);
    tx_[3 * i + 1] = kZero;
    tx_[3 * i + 2] = kZero;
  }
  tx_[3 * n] = kZero;  // clocks out the last D0; no new start bit
  n_ = n;
  return Status::Ok();
}

Status Ads8344::run_burst(std::span<const std::uint8_t> channels) {
  if (Status s = prepare(channels); !s.ok()) return s;
  const std::size_t bytes = kAds8344BytesPerConversion * n_ + 1;
  return bus_.transfer(cs_, std::span<const std::byte>(tx_.data(), bytes),
                       std::span<std::byte>(rx_.data(), bytes));
}

Status Ads8344::read_burst(std::span<const std::uint8_t> channels,
                           std::span<std::uint16_t> codes_out) {
  if (codes_out.size() != channels.size()) {
    std::fill(codes_out.begin(), codes_out.end(), std::uint16_t{0});
    return StatusCode::kInvalidArgument;
  }
  return finish_burst(run_burst(channels), codes_out);
}

Status Ads8344::start_burst(std::span<const std::uint8_t> channels, hal::SpiCompletion& done) {
  if (Status s = prepare(channels); !s.ok()) return s;
  const std::size_t bytes = kAds8344BytesPerConversion * n_ + 1;
  return bus_.start_transfer(cs_, std::span<const std::byte>(tx_.data(), bytes),
                             std::span<std::byte>(rx_.data(), bytes), done);
}

Status Ads8344::finish_burst(Status bus_status, std::span<std::uint16_t> codes_out) const {
  std::fill(codes_out.begin(), codes_out.end(), std::uint16_t{0});
  if (!bus_status.ok()) return bus_status;
  if (codes_out.size() != n_) return StatusCode::kInvalidArgument;
  const std::span<const std::byte> rxs(rx_.data(), kAds8344BytesPerConversion * n_ + 1);
  bool any_nonzero = false;
  for (std::size_t i = 0; i < n_; ++i) {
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
    : bus_(bus), chips_{Ads8344(bus, 0), Ads8344(bus, 1)} {
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    const auto& e = map.entries[ch];
    const std::size_t c = e.chip & 1U;
    if (slots_[c] >= kAds8344Channels) continue;
    slot_channel_[c][slots_[c]] = static_cast<std::uint8_t>(ch);
    slot_input_[c][slots_[c]] = e.input;
    ++slots_[c];
  }
}

void AdcPair::take_chip(std::size_t c, Status bus_status) {
  const std::size_t n = slots_[c];
  std::array<std::uint16_t, kAds8344Channels> codes{};
  const Status s = chips_[c].finish_burst(bus_status, std::span<std::uint16_t>(codes.data(), n));
  if (!s.ok()) {
    report_.failed_chips = static_cast<std::uint8_t>(report_.failed_chips | (1U << c));
    if (report_.status.ok()) report_.status = s;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t ch = slot_channel_[c][i];
    sample_.codes[ch] = codes[i];
    if (s.ok() && (codes[i] == 0 || codes[i] == 0xFFFF)) {
      report_.railed_channels = static_cast<std::uint16_t>(report_.railed_channels | (1U << ch));
    }
  }
}

AdcReadReport AdcPair::read(RawSample& out) {
  report_ = AdcReadReport{};
  for (std::size_t c = 0; c < chips_.size(); ++c) {
    if (slots_[c] == 0) continue;
    take_chip(c, chips_[c].run_burst(inputs(c)));
  }
  out = sample_;
  return report_;
}

Status AdcPair::start_read(AdcReadHandler& handler) {
  if (busy_) return StatusCode::kResourceExhausted;
  handler_ = &handler;
  report_ = AdcReadReport{};
  sample_ = RawSample{};
  aborting_ = false;
  busy_ = true;
  start_chips_from(0);
  return Status::Ok();
}

void AdcPair::start_chips_from(std::size_t c) {
  // On a bus without DMA each burst ends inside start_burst(): on_spi_done() then runs the next
  // chip from there, and this loop only returns.
  for (; c < chips_.size(); ++c) {
    if (slots_[c] == 0) continue;
    chip_ = c;
    const Status s =
        aborting_ ? Status(StatusCode::kDeadlineExceeded) : chips_[c].start_burst(inputs(c), *this);
    if (s.ok()) return;
    take_chip(c, s);  // not started: this chip failed
  }
  busy_ = false;
  handler_->on_adc_read(report_, sample_);
}

void AdcPair::on_spi_done(Status status) {
  const std::size_t c = chip_;
  take_chip(c, status);
  start_chips_from(c + 1);
}

void AdcPair::abort() {
  if (!busy_) return;
  aborting_ = true;
  bus_.abort();  // the burst in flight ends with kDeadlineExceeded; the chips after it too
}

}  // namespace ahrs::fw
