// libFuzzer target for raw log lines (host/io raw_log.hpp): the parser against the writer's
// escaping and time format.
//
//   - escaping any bytes (the whole input) gives only the bytes 0x21..0x7E, and unescaping that
//     gives the input back;
//   - every input line the parser accepts, written again in the writer's form (time with six
//     decimals, a space, the escaped bytes), parses to the same time and bytes, and that form is
//     a fixed point;
//   - parse_time_us accepts no time the writer cannot write back exactly.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ahrs/io/raw_log.hpp"
#include "fuzz_support.hpp"

namespace {

using ahrs::io::RawLogLine;

void check_escape(std::string_view bytes) {
  std::string escaped;
  ahrs::io::escape_bytes(std::span<const char>(bytes.data(), bytes.size()), escaped);
  for (const char c : escaped) {
    const auto b = static_cast<unsigned char>(c);
    FUZZ_CHECK(b >= 0x21 && b <= 0x7E, "escaped form holds byte " + std::to_string(b));
  }
  std::vector<char> back;
  FUZZ_CHECK(ahrs::io::unescape_bytes(escaped, back), "own escape rejected: " + escaped);
  FUZZ_CHECK(std::string_view(back.data(), back.size()) == bytes, "escape round trip: " + escaped);
}

std::string writer_line(const RawLogLine& l) {
  std::string s;
  ahrs::io::append_time_us(l.t_us, s);
  s.push_back(' ');
  ahrs::io::escape_bytes(l.bytes, s);
  return s;
}

void check_line(std::string_view line) {
  RawLogLine rec;
  if (!ahrs::io::parse_raw_log_line(line, rec)) return;
  FUZZ_CHECK(rec.t_us >= 0, std::string(line));
  const std::string written = writer_line(rec);
  RawLogLine again;
  FUZZ_CHECK(ahrs::io::parse_raw_log_line(written, again), "own line rejected: " + written);
  FUZZ_CHECK(again.t_us == rec.t_us && again.bytes == rec.bytes,
             "input " + std::string(line) + "\n  written " + written);
  FUZZ_CHECK(writer_line(again) == written, written);
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = ahrs::fuzz::as_text(data, size);
  check_escape(text);
  for (std::string_view line : ahrs::fuzz::lines(text)) check_line(line);
  return 0;
}
