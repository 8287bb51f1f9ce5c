// libFuzzer target for the CAN reassembler and the status frame unpacker.
//
// The input is a sequence of 11-byte records: id (2 bytes, little-endian, masked to 12 bits so
// that IDs near and on the layout are common; bit 11 set maps to the extended-frame flag),
// dlc (1 byte), data (8 bytes). Invariants checked:
//   - every returned set re-packs to three frames that were each pushed with that counter (no
//     mixing of data from different frames with the same ID);
//   - counter bookkeeping: frames == foreign_id + bad_dlc + the sample frames the reassembler
//     took (each ends up used, duplicate, late or in a dropped set), and the sets completed
//     equal the sets returned;
//   - unpack_status never accepts a frame that is not a valid status frame, and what it accepts
//     re-packs to the same bytes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "ahrs/can_layout.hpp"

namespace {

using namespace ahrs;

void check(bool ok) {
  if (!ok) {
    std::abort();
  }
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const CanLayout layout{0x100};
  CanReassembler r(layout);
  std::vector<CanFrame> seen;  // sample frames offered, to check returned sets against
  std::uint64_t returned = 0;
  std::uint64_t sample_frames = 0;
  for (std::size_t at = 0; at + 11 <= size; at += 11) {
    CanFrame f;
    const std::uint32_t raw = static_cast<std::uint32_t>(data[at] | (data[at + 1] << 8));
    f.id = (raw & 0x7FF) | ((raw & 0x800) != 0 ? kCanEffFlag : 0);
    if ((raw & 0x1000) == 0) {
      f.id = 0x100 + (raw & 0x7) % 6;  // mostly our IDs
    }
    f.dlc = data[at + 2] % 10;
    for (std::size_t i = 0; i < 8; ++i) {
      f.data[i] = i < f.dlc ? data[at + 3 + i] : 0;
    }
    if (is_sample_id(layout, f.id) && f.dlc == 8) {
      seen.push_back(f);
      ++sample_frames;
    }

    if (auto set = r.push(f)) {
      ++returned;
      const auto packed = pack_sample(layout, set->sample, set->counter);
      for (const CanFrame& p : packed) {
        bool found = false;
        for (const CanFrame& s : seen) {
          found = found || s == p;
        }
        check(found);
      }
    }

    BoardStatus st;
    const ahrs::Status s = unpack_status(layout, f, st);
    if (s.ok()) {
      check(is_status_id(layout, f.id) && f.dlc == 8);
      const auto again = pack_status(layout, st);
      check(again[status_index(layout, f.id)] == f);
    } else {
      check(!is_status_id(layout, f.id) || f.dlc != 8 || f.id == layout.status_id(2));
    }
  }
  const ReassemblerCounters& c = r.counters();
  check(c.sets_completed == returned);
  check(c.frames == size / 11);
  check(c.foreign_id + c.bad_dlc + sample_frames == c.frames);
  // Each completed set used 3 frames; each dropped set held 1..3 frames.
  const std::uint64_t dropped = c.sets_incomplete + c.sets_conflicting;
  const std::uint64_t other = c.duplicate_frames + c.late_frames;
  check(3 * c.sets_completed + other <= sample_frames);
  check(sample_frames <= 3 * c.sets_completed + other + 3 * dropped + 3 * CanReassembler::kSlots);
  r.flush();
  return 0;
}
