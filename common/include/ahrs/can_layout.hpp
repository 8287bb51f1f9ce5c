// CAN layout: one sample set and the board status on classic CAN 2.0 (11-bit IDs, 8 data bytes).
//
// IDs are consecutive from a configurable base (default 0x100; CanLayout::base_id):
//
//   id        name            dlc  bytes (all multi-byte fields little-endian, Intel order)
//   base + 0  AHRS_ACCEL      8    0-1 counter u16 | 2-3 accel X | 4-5 accel Y | 6-7 accel Z
//   base + 1  AHRS_GYRO       8    0-1 counter u16 | 2-3 gyro X  | 4-5 gyro Y  | 6-7 gyro Z
//   base + 2  AHRS_MAG        8    0-1 counter u16 | 2-3 mag X   | 4-5 mag Y   | 6-7 mag Z
//   base + 3  AHRS_STATUS_0   8    0-3 uptime_s u32 | 4-7 samples u32
//   base + 4  AHRS_STATUS_1   8    0-3 uart_frames_dropped u32 | 4-7 spi_faults u32
//   base + 5  AHRS_STATUS_2   8    0 fw minor | 1 fw major | 2-3 watchdog_resets u16 |
//                                  4-5 sample_rate_hz u16 | 6 calibration_state u8 |
//                                  7 flags: bit 0 clock_fallback, bit 1 sample_gap,
//                                    bits 4-6 can_state (CanState), bits 2, 3, 7 zero
//   base + 6  AHRS_CMD_REQUEST   host -> board: command sentences, 7 bytes a frame (command.hpp,
//                                docs/protocol.md "On CAN"). The only ID the board receives
//                                (its acceptance filter passes nothing else).
//   base + 7  AHRS_CMD_RESPONSE  board -> host: the reply sentences, the same way.
//   base + 8  AHRS_STATUS_3   8    0-3 can_sets_dropped u32 | 4-5 can_tx_aborted u16 |
//                                  6 can_bus_off u8 | 7 can_rx_overruns u8
//   base + 9  AHRS_STATUS_4   8    0-3 uart_rx_bytes u32 | 4-7 uart_rx_overruns u32
//
// Codes are the raw 16-bit ADC codes (ahrs::RawSample), the counter is the same sample counter
// modulo 65536 as in the checked $GPADC frame. Nine codes and a counter need 20 bytes; three
// 8-byte frames are the fewest that carry them, and repeating the counter in each frame lets the
// receiver reassemble sets without relying on frame order. common/dbc/ahrs.dbc describes all
// ten frames for standard CAN tools.
//
// Worked example, base 0x100, counter 0x002A, the paper's codes
// (0x7C9B,0x9298,0x748C, 0x778F,0x298A,0x791B, 0x6E48,0x7F50,0x9101), in candump log notation:
//   can0 100#2A009B7C98928C74
//   can0 101#2A008F778A291B79
//   can0 102#2A00486E507F0191
//
// The five status frames are independent: unpack_status() updates the fields one frame carries.
// The board sends them together about once per second (a status goes out whole or not at all).
//
// CanFrame::id follows SocketCAN's can_id: the 11-bit identifier in bits 0-10; a frame with the
// extended-format (bit 31) or remote-request (bit 30) flag set is not ours.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "ahrs/board_status.hpp"
#include "ahrs/sample.hpp"
#include "ahrs/status.hpp"

namespace ahrs {

/// One classic CAN 2.0 data frame.
struct CanFrame {
  std::uint32_t id = 0;  ///< 11-bit identifier (+ SocketCAN flag bits, see above)
  std::uint8_t dlc = 0;  ///< data length, 0..8
  std::array<std::uint8_t, 8> data{};

  friend constexpr bool operator==(const CanFrame&, const CanFrame&) = default;
};

inline constexpr std::uint32_t kCanEffFlag = 0x80000000u;  ///< SocketCAN extended-frame flag
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000u;  ///< SocketCAN remote-request flag
inline constexpr std::uint32_t kCanMaxStdId = 0x7FFu;

/// Frames per sample set (accel, gyro, mag) and status frames.
inline constexpr std::size_t kSampleFrameCount = 3;
inline constexpr std::size_t kStatusFrameCount = 5;
/// Offsets from the base of the command channel (see the table above).
inline constexpr std::uint32_t kCommandRequestOffset = 6;
inline constexpr std::uint32_t kCommandResponseOffset = 7;
/// Offset of status frames 3 and 4 (after the command channel).
inline constexpr std::uint32_t kStatusHighOffset = 8;
/// IDs used from the base: base .. base + kIdCount - 1.
inline constexpr std::uint32_t kIdCount = kStatusHighOffset + (kStatusFrameCount - 3);
/// Codes per sample frame.
inline constexpr std::size_t kCodesPerFrame = 3;

static_assert(kSampleFrameCount * kCodesPerFrame == ahrs::kChannelCount,
              "three sample frames carry all nine channels");
static_assert(2 + kCodesPerFrame * 2 == 8, "counter u16 + three u16 codes fill 8 bytes");

/// Where on the bus our frames live.
struct CanLayout {
  std::uint16_t base_id = 0x100;  ///< 11-bit; base + 9 must be <= 0x7FF

  /// ok when all ten IDs are valid 11-bit identifiers.
  constexpr Status validate() const {
    return base_id + kIdCount - 1 <= kCanMaxStdId ? Status::Ok() : StatusCode::kOutOfRange;
  }
  /// ID of sample frame i (0 accel, 1 gyro, 2 mag).
  constexpr std::uint32_t sample_id(std::size_t i) const {
    return base_id + static_cast<std::uint32_t>(i);
  }
  /// ID of status frame i (0..4): base + 3 .. base + 5, then base + 8, base + 9.
  constexpr std::uint32_t status_id(std::size_t i) const {
    return base_id +
           static_cast<std::uint32_t>(i < 3 ? kSampleFrameCount + i : kStatusHighOffset + (i - 3));
  }
  /// The command channel: requests host -> board, responses board -> host.
  constexpr std::uint32_t command_request_id() const { return base_id + kCommandRequestOffset; }
  constexpr std::uint32_t command_response_id() const { return base_id + kCommandResponseOffset; }
  friend constexpr bool operator==(const CanLayout&, const CanLayout&) = default;
};

/// True when `id` is one of our ten standard-format data-frame IDs (for receive filters).
constexpr bool is_ours(const CanLayout& layout, std::uint32_t id) {
  return id >= layout.base_id && id < layout.base_id + kIdCount;
}
constexpr bool is_sample_id(const CanLayout& layout, std::uint32_t id) {
  return id >= layout.base_id && id < layout.base_id + kSampleFrameCount;
}
constexpr bool is_command_id(const CanLayout& layout, std::uint32_t id) {
  return id == layout.command_request_id() || id == layout.command_response_id();
}
constexpr bool is_status_id(const CanLayout& layout, std::uint32_t id) {
  return is_ours(layout, id) && !is_sample_id(layout, id) && !is_command_id(layout, id);
}
/// Which status frame (0..4) `id` is; only for is_status_id(id).
constexpr std::size_t status_index(const CanLayout& layout, std::uint32_t id) {
  const std::uint32_t off = id - layout.base_id;
  return off < kStatusHighOffset ? off - kSampleFrameCount : 3 + (off - kStatusHighOffset);
}

/// The three frames of one sample set.
std::array<CanFrame, kSampleFrameCount> pack_sample(const CanLayout& layout,
                                                    const ahrs::RawSample& sample,
                                                    std::uint16_t counter);

/// The five status frames.
std::array<CanFrame, kStatusFrameCount> pack_status(const CanLayout& layout,
                                                    const BoardStatus& status);

/// Updates the fields of `into` that status frame `frame` carries.
/// kNotFound: not one of our status IDs; kInvalidArgument: dlc is not 8;
/// kOutOfRange: calibration state or flags hold values the layout does not define.
Status unpack_status(const CanLayout& layout, const CanFrame& frame, BoardStatus& into);

/// A reassembled sample set.
struct SampleSet {
  ahrs::RawSample sample{};
  std::uint16_t counter = 0;
  friend constexpr bool operator==(const SampleSet&, const SampleSet&) = default;
};

/// Counters of the reassembler. Each sample frame offered ends up in exactly one of
/// frames_used, duplicate_frames, late_frames, or in a dropped set (incomplete/conflicting).
struct ReassemblerCounters {
  std::uint64_t frames = 0;            ///< frames pushed
  std::uint64_t sets_completed = 0;    ///< sample sets returned
  std::uint64_t sets_incomplete = 0;   ///< sets dropped with frames missing (evicted or flushed)
  std::uint64_t sets_conflicting = 0;  ///< sets dropped because a frame came twice with
                                       ///< different data (mixed sets from two sources)
  std::uint64_t duplicate_frames = 0;  ///< identical repeats of a frame already held (ignored)
  std::uint64_t late_frames = 0;       ///< frames of a set already completed or dropped (ignored)
  std::uint64_t foreign_id = 0;        ///< not a sample-frame ID of the layout (incl. status,
                                       ///< extended and remote frames)
  std::uint64_t bad_dlc = 0;           ///< sample-frame ID with dlc != 8
  friend constexpr bool operator==(const ReassemblerCounters&,
                                   const ReassemblerCounters&) = default;
};

/// Rebuilds sample sets from sample frames keyed by their counter. Frames of a set may arrive in
/// any order and interleaved with up to kSlots - 1 other sets; a set that is still incomplete
/// when it falls more than kSlots counts behind the newest counter (or when its slot is needed)
/// is dropped and counted. Fixed storage, no allocation.
class CanReassembler {
 public:
  static constexpr std::size_t kSlots = 4;

  explicit CanReassembler(CanLayout layout = {}) : layout_(layout) {}

  /// Offers one received frame; returns a set when this frame completes one.
  std::optional<SampleSet> push(const CanFrame& frame);

  /// Drops the sets in progress, counting them as incomplete (end of stream).
  void flush();

  const ReassemblerCounters& counters() const { return counters_; }
  void reset_counters() { counters_ = ReassemblerCounters{}; }
  const CanLayout& layout() const { return layout_; }

 private:
  struct Slot {
    bool used = false;
    std::uint8_t have = 0;  // bit i: frame i present
    std::uint16_t counter = 0;
    std::uint32_t age = 0;  // insertion order
    std::array<std::array<std::uint8_t, 8>, kSampleFrameCount> data{};
  };
  static constexpr std::size_t kHistory = 8;

  bool recently_finished(std::uint16_t counter) const;
  void remember_finished(std::uint16_t counter);

  CanLayout layout_;
  std::array<Slot, kSlots> slots_{};
  std::array<std::uint16_t, kHistory> finished_{};  // counters of sets completed or dropped
  std::size_t finished_count_ = 0;
  std::size_t finished_next_ = 0;
  std::uint32_t age_ = 0;
  ReassemblerCounters counters_{};
};

}  // namespace ahrs
