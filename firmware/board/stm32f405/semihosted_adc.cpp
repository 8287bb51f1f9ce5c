// The QEMU board variant's ADC (see the header).
#include "semihosted_adc.hpp"

#include "ahrs/fw/ads8344.hpp"
#include "semihosting.hpp"

namespace ahrs::board {
namespace {

/// ADS8344 Table I: single-ended channel of address A2A1A0 (000 CH0, 001 CH2, 010 CH4, 011 CH6,
/// 100 CH1, 101 CH3, 110 CH5, 111 CH7).
constexpr std::array<std::uint8_t, 8> kChannelOfAddress{0, 2, 4, 6, 1, 3, 5, 7};
constexpr std::uint8_t kStart = 0x80, kSingleEnded = 0x04, kExternalClock = 0x03;

/// The sample channel wired to input `input` of chip `chip` (the board's wiring), or 0xFF.
std::uint8_t sample_channel(std::uint8_t chip, std::uint8_t input) {
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    const auto& e = fw::kBoardChannelMap.entries[ch];
    if (e.chip == chip && e.input == input) return static_cast<std::uint8_t>(ch);
  }
  return 0xFF;
}

}  // namespace

bool SemihostedAdcBus::open(const char* path) {
  std::size_t n = 0;
  while (path[n] != '\0') ++n;
  fd_ = semihosting::open({path, n});
  at_end_ = fd_ < 0;
  return fd_ >= 0;
}

bool SemihostedAdcBus::next_set() {
  std::array<std::byte, 2 * kChannelCount> raw{};
  if (fd_ < 0 || semihosting::read(fd_, raw) != 0) {
    at_end_ = true;
    return false;
  }
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    set_.codes[c] = static_cast<std::uint16_t>(static_cast<unsigned>(raw[2 * c]) |
                                               static_cast<unsigned>(raw[2 * c + 1]) << 8);
  }
  ++sets_read_;
  served_ = 0;
  have_set_ = true;
  return true;
}

bool SemihostedAdcBus::code_for(std::uint8_t chip, std::uint8_t input, std::uint16_t& code) {
  const std::uint8_t ch = sample_channel(chip, input);
  if (ch == 0xFF) {
    code = 0;  // a spare input: grounded
    return true;
  }
  const auto bit = static_cast<std::uint16_t>(1u << ch);
  if (!have_set_ || (served_ & bit) != 0) {
    if (!next_set()) return false;
  }
  served_ = static_cast<std::uint16_t>(served_ | bit);
  code = set_.codes[ch];
  return true;
}

Status SemihostedAdcBus::DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                                    std::span<std::byte> rx) {
  if (at_end_) return StatusCode::kUnavailable;
  std::array<std::byte, 32> out{};
  if (tx.size() > out.size()) return StatusCode::kInvalidArgument;
  for (std::size_t i = 0; 3 * i < tx.size(); ++i) {
    const auto ctl = static_cast<std::uint8_t>(tx[3 * i]);
    if ((ctl & kStart) == 0) continue;  // no start bit: no conversion
    if ((ctl & kSingleEnded) == 0 || (ctl & 0x03) != kExternalClock) continue;
    std::uint16_t code = 0;
    if (!code_for(chip, kChannelOfAddress[(ctl >> 4) & 7], code)) return StatusCode::kUnavailable;
    if (3 * i + 3 >= tx.size()) break;  // the burst ends before D0 is out
    out[3 * i + 1] = std::byte{static_cast<std::uint8_t>((code >> 9) & 0x7F)};
    out[3 * i + 2] = std::byte{static_cast<std::uint8_t>((code >> 1) & 0xFF)};
    out[3 * i + 3] = std::byte{static_cast<std::uint8_t>((code & 1) << 7)};
  }
  for (std::size_t i = 0; i < rx.size(); ++i) rx[i] = out[i];
  return Status::Ok();
}

}  // namespace ahrs::board
