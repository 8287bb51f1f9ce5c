// libFuzzer target for the command channel's parser (common/command.hpp): the bytes a board
// receives on its UART, and the replies a host reads.
//
// The input goes through a LineAssembler; every line is parsed as a command and as a reply.
// Invariants checked:
//   - a line longer than kMaxSentenceLength - 2 is never accepted (oversized), a line the
//     assembler reports is at most its buffer;
//   - an accepted command re-encodes (encode_command) to at most 82 bytes that parse to the same
//     command, and that sentence is canonical: re-encoding it gives the same bytes;
//   - an accepted reply's seq, verb and fields re-written by ReplyWriter parse back the same;
//   - the sequence window never accepts the same seq twice in a row unless the verb is INFO.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "ahrs/command.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

std::string encode(const ahrs::Command& c) {
  std::array<char, ahrs::kMaxSentenceLength> buf{};
  const std::size_t n = ahrs::encode_command(c, buf);
  check(n > 0 && n <= ahrs::kMaxSentenceLength);
  return {buf.data(), n};
}

bool same(const ahrs::Command& a, const ahrs::Command& b) {
  return a.seq == b.seq && a.verb == b.verb && a.value == b.value && a.crc == b.crc &&
         a.data_len == b.data_len && a.data == b.data;
}

void check_command(std::string_view line, ahrs::SequenceWindow& window, bool& have_last,
                   std::uint16_t& last) {
  const ahrs::ParsedCommand p = ahrs::parse_command(line);
  if (line.size() + 2 > ahrs::kMaxSentenceLength) check(p.error == ahrs::CommandError::kOversized);
  if (p.error != ahrs::CommandError::kNone) return;
  const std::string s = encode(p.command);
  const ahrs::ParsedCommand q = ahrs::parse_command(std::string_view(s).substr(0, s.size() - 2));
  check(q.error == ahrs::CommandError::kNone && same(p.command, q.command));
  check(encode(q.command) == s);
  const ahrs::CommandError e = window.check(p.command.seq, p.command.verb);
  if (have_last && p.command.seq == last && p.command.verb != ahrs::CommandVerb::kInfo) {
    check(e == ahrs::CommandError::kReplayed);
  }
  if (e == ahrs::CommandError::kNone) {
    have_last = true;
    last = p.command.seq;
  }
}

void check_reply(std::string_view line) {
  const ahrs::ReplyView r = ahrs::parse_reply(line);
  if (!r.valid || !r.ok) return;
  ahrs::ReplyWriter w(r.seq, r.has_seq, r.verb);
  for (std::size_t i = 0; i < r.field_count; ++i) w.field(r.fields[i]);
  const std::string_view s = w.finish_ok();
  check(!s.empty() && s.size() <= ahrs::kMaxSentenceLength);
  const std::string copy(s.substr(0, s.size() - 2));
  const ahrs::ReplyView b = ahrs::parse_reply(copy);
  check(b.valid && b.ok && b.has_seq == r.has_seq && b.seq == r.seq && b.verb == r.verb &&
        b.field_count == r.field_count);
  for (std::size_t i = 0; i < r.field_count; ++i) check(b.fields[i] == r.fields[i]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ahrs::LineAssembler lines;
  ahrs::SequenceWindow window;
  bool have_last = false;
  std::uint16_t last = 0;
  for (std::size_t i = 0; i < size; ++i) {
    const ahrs::LineAssembler::Event e = lines.push(static_cast<char>(data[i]));
    if (e != ahrs::LineAssembler::Event::kLine) continue;
    const std::string_view line = lines.line();
    check(!line.empty() && line.size() <= ahrs::kMaxSentenceLength);
    check_command(line, window, have_last, last);
    check_reply(line);
  }
  return 0;
}
