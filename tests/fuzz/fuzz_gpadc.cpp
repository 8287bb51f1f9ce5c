// libFuzzer target for the $GPADC / $GPSTS streaming decoder.
//
// The input is split into reads at positions taken from its first byte, then fed to one decoder
// through feed() and to a second one byte by byte through push(). Invariants checked:
//   - both decoders return the same messages and end with the same counters (read boundaries
//     do not matter);
//   - every sentence started ends as exactly one accepted message or one rejection;
//   - last_sentence() of an accepted checked frame re-encodes to the same bytes when written in
//     canonical form (4 upper-case digits, upper-case checksum); re-decoding our own encoding of
//     any accepted frame or status gives the same message;
//   - values are in range (guaranteed by the types) and the form/has_counter flags agree.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "ahrs/board_status.hpp"
#include "ahrs/gpadc.hpp"

namespace {

using ahrs::BoardStatus;
using ahrs::DecodedFrame;
using ahrs::FrameForm;
using ahrs::GpadcDecoder;
using ahrs::Message;
using ahrs::MessageKind;

void check(bool ok) {
  if (!ok) {
    std::abort();
  }
}

// True when `raw` is written the way our encoder writes `enc`: same length, separators (',' and
// '.') at the same places (so every field has the canonical width: 4 hex digits, decimal without
// leading zeros) and no lower-case hex digits. Then the bytes must be identical.
bool canonical(std::span<const char> raw, const char* enc, std::size_t n) {
  if (raw.size() != n) {
    return false;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const char c = raw[i];
    if (c >= 'a' && c <= 'f') {
      return false;
    }
    const bool sep_raw = c == ',' || c == '.';
    const bool sep_enc = enc[i] == ',' || enc[i] == '.';
    if (sep_raw != sep_enc) {
      return false;
    }
  }
  return true;
}

bool same(const Message& a, const Message& b) {
  if (a.kind != b.kind) {
    return false;
  }
  return a.kind == MessageKind::kFrame ? a.frame == b.frame : a.status == b.status;
}

void check_reencode(const Message& m, std::span<const char> raw) {
  char buf[ahrs::kMaxFrameLength > ahrs::kMaxStatusLength ? ahrs::kMaxFrameLength
                                                          : ahrs::kMaxStatusLength];
  std::size_t n = 0;
  if (m.kind == MessageKind::kFrame) {
    const DecodedFrame& f = m.frame;
    check(f.has_counter == (f.form == FrameForm::kChecked));
    if (!f.has_counter) {
      check(f.counter == 0);
    }
    n = ahrs::encode_frame(f.sample, f.form, f.counter, buf);
    check(n ==
          (f.form == FrameForm::kChecked ? ahrs::kCheckedFrameLength : ahrs::kPaperFrameLength));
    if (canonical(raw, buf, n)) {
      check(std::memcmp(raw.data(), buf, n) == 0);
    }
  } else {
    n = ahrs::encode_status(m.status, buf);
    check(n > 0 && n <= ahrs::kMaxStatusLength);
    if (canonical(raw, buf, n)) {
      check(std::memcmp(raw.data(), buf, n) == 0);
    }
  }
  GpadcDecoder again;
  int count = 0;
  again.feed(std::span<const char>(buf, n), [&](const Message& m2) {
    check(same(m, m2));
    ++count;
  });
  check(count == 1);
  check(again.counters().rejected_total() == 0 && again.counters().garbage_bytes == 0);
}

void check_invariant(const GpadcDecoder& d) {
  const auto& c = d.counters();
  check(c.sentences_started == c.accepted_total() + c.rejected_total() + (d.in_sentence() ? 1 : 0));
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) {
    return 0;
  }
  const std::size_t step = 1 + data[0] % 97;  // read size pattern
  const char* bytes = reinterpret_cast<const char*>(data + 1);
  const std::size_t n = size - 1;

  constexpr std::size_t kMaxMessages = 4096;
  static Message fed[kMaxMessages];
  std::size_t fed_count = 0;

  GpadcDecoder a;
  for (std::size_t at = 0; at < n; at += step) {
    const std::size_t len = n - at < step ? n - at : step;
    a.feed(std::span<const char>(bytes + at, len), [&](const Message& m) {
      check_reencode(m, a.last_sentence());
      if (fed_count < kMaxMessages) {
        fed[fed_count] = m;
      }
      ++fed_count;
    });
    check_invariant(a);
  }

  GpadcDecoder b;
  std::size_t pushed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (auto m = b.push(bytes[i])) {
      if (pushed < kMaxMessages) {
        check(same(*m, fed[pushed]));
      }
      ++pushed;
    }
  }
  check(pushed == fed_count);
  check(a.counters() == b.counters());
  check(a.counters().bytes == n);
  check_invariant(b);
  return 0;
}
