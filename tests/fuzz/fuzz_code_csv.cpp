// libFuzzer target for the raw-code inputs of `ahrs calibrate` (host/cal code_csv.hpp): the
// codes CSV and the $GPADC capture.
//
//   codes CSV: the reader has no writer. When it accepts the input, the samples written in the
//              format's plainest form (the c0..c8 header, decimal codes) read back the same, and
//              so does the hex form of the same samples (0x%04X, a_x..m_z header, '#' comment,
//              blank lines, CRLF), so both spellings and the ignored lines mean one thing.
//   capture:   read_gpadc_capture over the same bytes never fails on a stream that holds a
//              frame our encoder wrote (appended when the first byte is odd) and returns it last.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "ahrs/cal/code_csv.hpp"
#include "ahrs/gpadc.hpp"
#include "fuzz_support.hpp"

namespace {

using ahrs::RawSample;

std::string write_plain(const std::vector<RawSample>& v) {
  std::string s = "c0,c1,c2,c3,c4,c5,c6,c7,c8\n";
  for (const RawSample& r : v) {
    for (std::size_t c = 0; c < ahrs::kChannelCount; ++c) {
      s += (c ? "," : "") + std::to_string(r.codes[c]);
    }
    s += '\n';
  }
  return s;
}

std::string write_hex(const std::vector<RawSample>& v) {
  std::string s = "# hex codes\r\n\r\nt, a_x, a_y, a_z, g_x, g_y, g_z, m_x, m_y, m_z\r\n";
  char buf[16];
  for (std::size_t i = 0; i < v.size(); ++i) {
    s += std::to_string(i);
    for (std::size_t c = 0; c < ahrs::kChannelCount; ++c) {
      std::snprintf(buf, sizeof buf, ", 0x%04X", v[i].codes[c]);
      s += buf;
    }
    s += "\r\n";
  }
  return s;
}

bool same(const std::vector<RawSample>& a, const std::vector<RawSample>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].codes != b[i].codes) return false;
  }
  return true;
}

void check_codes_csv(const std::string& text) {
  std::istringstream in(text);
  const auto first = ahrs::cal::read_code_csv(in, "fuzz.csv");
  if (!first) {
    FUZZ_CHECK(first.message().starts_with("fuzz.csv"),
               "error without the source: " + first.message());
    return;
  }
  for (const std::string& again : {write_plain(*first), write_hex(*first)}) {
    std::istringstream in2(again);
    const auto second = ahrs::cal::read_code_csv(in2, "again.csv");
    FUZZ_CHECK(second.ok(), "own form rejected: " + (second ? std::string() : second.message()));
    FUZZ_CHECK(same(*first, *second), "codes changed on the way back:\n" + again.substr(0, 300));
  }
}

void check_capture(std::string text, bool append_frame) {
  RawSample known{};
  for (std::size_t c = 0; c < ahrs::kChannelCount; ++c) {
    known.codes[c] = static_cast<std::uint16_t>(0x1111 * (c + 1));
  }
  if (append_frame) {
    char frame[ahrs::kMaxFrameLength];
    // A '$' first: whatever the input left half-done is ended there, as on a real link.
    const std::size_t n = ahrs::encode_frame(known, ahrs::FrameForm::kChecked, 7, frame);
    text += "\r\n";
    text.append(frame, n);
  }
  std::istringstream in(text);
  std::uint64_t rejected = 0;
  const auto got = ahrs::cal::read_gpadc_capture(in, "fuzz.cap", &rejected);
  if (append_frame) {
    FUZZ_CHECK(got.ok(), "a capture ending in a valid frame: " + got.message());
    FUZZ_CHECK(got->back().codes == known.codes, "the last frame read is not the one appended");
  }
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(ahrs::fuzz::as_text(data + 1, size - 1));
  check_codes_csv(text);
  check_capture(text, data[0] % 2 == 1);
  return 0;
}
