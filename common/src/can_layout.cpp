// CAN layout: packing, unpacking and reassembly (layout table in can_layout.hpp).
#include "ahrs/can_layout.hpp"

namespace ahrs {
namespace {

constexpr void put16(std::array<std::uint8_t, 8>& d, std::size_t at, std::uint16_t v) {
  d[at] = static_cast<std::uint8_t>(v);
  d[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
constexpr void put32(std::array<std::uint8_t, 8>& d, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) {
    d[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}
constexpr std::uint16_t get16(const std::array<std::uint8_t, 8>& d, std::size_t at) {
  return static_cast<std::uint16_t>(d[at] | (d[at + 1] << 8));
}
constexpr std::uint32_t get32(const std::array<std::uint8_t, 8>& d, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    v |= static_cast<std::uint32_t>(d[at + i]) << (8 * i);
  }
  return v;
}

constexpr std::uint8_t kFlagClockFallback = 0x01;
constexpr std::uint8_t kFlagSampleGap = 0x02;
constexpr unsigned kCanStateShift = 4;
constexpr std::uint8_t kCanStateMask = 0x70;
constexpr std::uint8_t kFlagsDefined = kFlagClockFallback | kFlagSampleGap | kCanStateMask;
static_assert(kCanStateCount <= (kCanStateMask >> kCanStateShift) + 1, "can_state fits bits 4-6");
constexpr std::size_t kCounterOffset = 0;
constexpr std::size_t kFirstCodeOffset = 2;

// The byte layouts of can_layout.hpp, checked at compile time.
static_assert(kCounterOffset + sizeof(std::uint16_t) == kFirstCodeOffset);
static_assert(kFirstCodeOffset + kCodesPerFrame * sizeof(std::uint16_t) == 8,
              "sample frame: counter + three codes fill the 8 data bytes");
static_assert(2 * sizeof(std::uint32_t) == 8, "status 0 and 1: two u32 each");
static_assert(3 * sizeof(std::uint16_t) + 2 * sizeof(std::uint8_t) == 8,
              "status 2: version, watchdog resets, rate (u16) + calibration state, flags (u8)");
static_assert(sizeof(BoardStatus::can_sets_dropped) + sizeof(BoardStatus::can_tx_aborted) +
                      sizeof(BoardStatus::can_bus_off) + sizeof(BoardStatus::can_rx_overruns) ==
                  8,
              "status 3: the CAN counters fill 8 bytes");
static_assert(sizeof(BoardStatus::uart_rx_bytes) + sizeof(BoardStatus::uart_rx_overruns) == 8,
              "status 4: the UART receive counters fill 8 bytes");
static_assert(kIdCount == 10 && CanLayout{}.status_id(3) == 0x108 &&
                  CanLayout{}.command_request_id() == 0x106 &&
                  CanLayout{}.command_response_id() == 0x107,
              "the ID table of can_layout.hpp");
static_assert(sizeof(CalibrationState) == 1 && kCalibrationStateCount <= 256);
static_assert(std::tuple_size_v<decltype(CanFrame::data)> == 8, "classic CAN: 8 data bytes");
// get16/put16 are little-endian and inverse to each other.
static_assert([] {
  std::array<std::uint8_t, 8> d{};
  put16(d, 2, 0x1234);
  put32(d, 4, 0xA1B2C3D4u);
  return d[2] == 0x34 && d[3] == 0x12 && get16(d, 2) == 0x1234 && d[4] == 0xD4 &&
         get32(d, 4) == 0xA1B2C3D4u;
}());

}  // namespace

std::array<CanFrame, kSampleFrameCount> pack_sample(const CanLayout& layout,
                                                    const ahrs::RawSample& sample,
                                                    std::uint16_t counter) {
  std::array<CanFrame, kSampleFrameCount> frames{};
  for (std::size_t f = 0; f < kSampleFrameCount; ++f) {
    CanFrame& fr = frames[f];
    fr.id = layout.sample_id(f);
    fr.dlc = 8;
    put16(fr.data, kCounterOffset, counter);
    for (std::size_t k = 0; k < kCodesPerFrame; ++k) {
      put16(fr.data, kFirstCodeOffset + 2 * k, sample.codes[f * kCodesPerFrame + k]);
    }
  }
  return frames;
}

std::array<CanFrame, kStatusFrameCount> pack_status(const CanLayout& layout, const BoardStatus& s) {
  std::array<CanFrame, kStatusFrameCount> frames{};
  for (std::size_t f = 0; f < kStatusFrameCount; ++f) {
    frames[f].id = layout.status_id(f);
    frames[f].dlc = 8;
  }
  put32(frames[0].data, 0, s.uptime_s);
  put32(frames[0].data, 4, s.samples);
  put32(frames[1].data, 0, s.uart_frames_dropped);
  put32(frames[1].data, 4, s.spi_faults);
  put16(frames[2].data, 0, s.firmware_version);  // byte 0 minor, byte 1 major
  put16(frames[2].data, 2, s.watchdog_resets);
  put16(frames[2].data, 4, s.sample_rate_hz);
  frames[2].data[6] = static_cast<std::uint8_t>(s.calibration_state);
  frames[2].data[7] = static_cast<std::uint8_t>(
      (s.clock_fallback ? kFlagClockFallback : 0) | (s.sample_gap ? kFlagSampleGap : 0) |
      (static_cast<unsigned>(s.can_state) << kCanStateShift));
  put32(frames[3].data, 0, s.can_sets_dropped);
  put16(frames[3].data, 4, s.can_tx_aborted);
  frames[3].data[6] = s.can_bus_off;
  frames[3].data[7] = s.can_rx_overruns;
  put32(frames[4].data, 0, s.uart_rx_bytes);
  put32(frames[4].data, 4, s.uart_rx_overruns);
  return frames;
}

Status unpack_status(const CanLayout& layout, const CanFrame& frame, BoardStatus& into) {
  if (!is_status_id(layout, frame.id)) {
    return StatusCode::kNotFound;
  }
  if (frame.dlc != 8) {
    return StatusCode::kInvalidArgument;
  }
  const auto& d = frame.data;
  switch (status_index(layout, frame.id)) {
    case 0:
      into.uptime_s = get32(d, 0);
      into.samples = get32(d, 4);
      break;
    case 1:
      into.uart_frames_dropped = get32(d, 0);
      into.spi_faults = get32(d, 4);
      break;
    case 2: {
      const unsigned can_state = (d[7] & kCanStateMask) >> kCanStateShift;
      if (d[6] >= kCalibrationStateCount || (d[7] & ~kFlagsDefined) != 0 ||
          can_state >= kCanStateCount) {
        return StatusCode::kOutOfRange;
      }
      into.firmware_version = get16(d, 0);
      into.watchdog_resets = get16(d, 2);
      into.sample_rate_hz = get16(d, 4);
      into.calibration_state = static_cast<CalibrationState>(d[6]);
      into.clock_fallback = (d[7] & kFlagClockFallback) != 0;
      into.sample_gap = (d[7] & kFlagSampleGap) != 0;
      into.can_state = static_cast<CanState>(can_state);
      break;
    }
    case 3:
      into.can_sets_dropped = get32(d, 0);
      into.can_tx_aborted = get16(d, 4);
      into.can_bus_off = d[6];
      into.can_rx_overruns = d[7];
      break;
    default:
      into.uart_rx_bytes = get32(d, 0);
      into.uart_rx_overruns = get32(d, 4);
      break;
  }
  return Status::Ok();
}

bool CanReassembler::recently_finished(std::uint16_t counter) const {
  for (std::size_t i = 0; i < finished_count_; ++i) {
    if (finished_[i] == counter) {
      return true;
    }
  }
  return false;
}

void CanReassembler::remember_finished(std::uint16_t counter) {
  finished_[finished_next_] = counter;
  finished_next_ = (finished_next_ + 1) % kHistory;
  if (finished_count_ < kHistory) {
    ++finished_count_;
  }
}

void CanReassembler::flush() {
  for (Slot& s : slots_) {
    if (s.used) {
      ++counters_.sets_incomplete;
      remember_finished(s.counter);
      s.used = false;
    }
  }
}

std::optional<SampleSet> CanReassembler::push(const CanFrame& frame) {
  ++counters_.frames;
  if (!is_sample_id(layout_, frame.id)) {
    ++counters_.foreign_id;
    return std::nullopt;
  }
  if (frame.dlc != 8) {
    ++counters_.bad_dlc;
    return std::nullopt;
  }
  const std::size_t index = frame.id - layout_.sample_id(0);
  const std::uint16_t counter = get16(frame.data, kCounterOffset);
  const auto bit = static_cast<std::uint8_t>(1u << index);

  Slot* slot = nullptr;
  for (Slot& s : slots_) {
    if (s.used && s.counter == counter) {
      slot = &s;
    }
  }
  if (slot == nullptr) {
    if (recently_finished(counter)) {
      ++counters_.late_frames;
      return std::nullopt;
    }
    // Drop sets that fell too far behind this counter (modulo 2^16), then take a free slot or
    // the oldest one.
    for (Slot& s : slots_) {
      const auto behind =
          static_cast<std::int16_t>(static_cast<std::uint16_t>(counter - s.counter));
      if (s.used && behind > static_cast<std::int16_t>(kSlots)) {
        ++counters_.sets_incomplete;
        remember_finished(s.counter);
        s.used = false;
      }
    }
    for (Slot& s : slots_) {
      if (!s.used) {
        slot = &s;
        break;
      }
    }
    if (slot == nullptr) {
      slot = &slots_[0];
      for (Slot& s : slots_) {
        if (s.age < slot->age) {
          slot = &s;
        }
      }
      ++counters_.sets_incomplete;
      remember_finished(slot->counter);
    }
    slot->used = true;
    slot->have = 0;
    slot->counter = counter;
    slot->age = age_++;
  }

  if ((slot->have & bit) != 0) {
    if (slot->data[index] == frame.data) {
      ++counters_.duplicate_frames;
    } else {
      ++counters_.sets_conflicting;
      remember_finished(slot->counter);
      slot->used = false;
    }
    return std::nullopt;
  }
  slot->have = static_cast<std::uint8_t>(slot->have | bit);
  slot->data[index] = frame.data;
  if (slot->have != (1u << kSampleFrameCount) - 1) {
    return std::nullopt;
  }

  SampleSet out;
  out.counter = counter;
  for (std::size_t f = 0; f < kSampleFrameCount; ++f) {
    for (std::size_t k = 0; k < kCodesPerFrame; ++k) {
      out.sample.codes[f * kCodesPerFrame + k] = get16(slot->data[f], kFirstCodeOffset + 2 * k);
    }
  }
  slot->used = false;
  remember_finished(counter);
  ++counters_.sets_completed;
  return out;
}

}  // namespace ahrs
