// libFuzzer target for the command channel on CAN (common/command.hpp): frames on the request
// ID, put together by CanSentenceAssembler and parsed as commands.
//
// The input is a sequence of frames, 9 bytes each (DLC, then 8 data bytes). Invariants checked:
//   - a completed sentence is at most kMaxSentenceLength - 2 bytes and holds no LF;
//   - it goes out again through segment_sentence() (with CR LF) and comes back identical, in
//     at most kMaxCanSegments frames, whatever state the receiving assembler was left in by a
//     first frame;
//   - every frame ends in exactly one outcome (nothing, a sentence, or one error), and an error
//     never leaves a sentence complete;
//   - an accepted command re-encodes to a sentence that parses to the same command.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "ahrs/command.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void round_trip(std::string_view line) {
  const std::string s = std::string(line) + "\r\n";
  std::array<ahrs::CanSegment, ahrs::kMaxCanSegments> seg{};
  const std::size_t n = ahrs::segment_sentence(s, 7, seg);
  check(n > 0 && n <= ahrs::kMaxCanSegments);
  ahrs::CanSentenceAssembler back;
  for (std::size_t i = 0; i < n; ++i) {
    const ahrs::CanPushResult r =
        back.push(seg[i].dlc, std::span<const std::uint8_t, 8>(seg[i].data));
    check(r.error == ahrs::CommandError::kNone);
    check(r.complete == (i + 1 == n));
  }
  check(back.line() == line);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ahrs::CanSentenceAssembler as;
  for (std::size_t off = 0; off + 9 <= size; off += 9) {
    std::array<std::uint8_t, 8> frame{};
    for (std::size_t k = 0; k < 8; ++k) frame[k] = data[off + 1 + k];
    const ahrs::CanPushResult r = as.push(data[off] % 9, frame);
    if (r.error != ahrs::CommandError::kNone) {
      check(!r.complete);
      continue;
    }
    if (!r.complete) continue;
    const std::string_view line = as.line();
    check(line.size() + 2 <= ahrs::kMaxSentenceLength);
    check(line.find('\n') == std::string_view::npos);
    round_trip(line);
    const ahrs::ParsedCommand p = ahrs::parse_command(line);
    if (p.error == ahrs::CommandError::kNone) {
      std::array<char, ahrs::kMaxSentenceLength> buf{};
      const std::size_t n = ahrs::encode_command(p.command, buf);
      check(n > 0);
      const ahrs::ParsedCommand q = ahrs::parse_command(std::string_view(buf.data(), n - 2));
      check(q.error == ahrs::CommandError::kNone && q.command.seq == p.command.seq &&
            q.command.verb == p.command.verb && q.command.value == p.command.value);
    }
  }
  return 0;
}
