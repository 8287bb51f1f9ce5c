// $GPADC encoder/decoder and the $GPSTS status sentence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <random>
#include <string>
#include <vector>

#include "ahrs/board_status.hpp"
#include "ahrs/checksum.hpp"
#include "ahrs/gpadc.hpp"

namespace ahrs {
namespace {

constexpr const char* kPaperFrame =
    "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N";
constexpr const char* kCheckedFrame =
    "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4E\r\n";
constexpr RawSample kPaperCodes{
    {0x7C9B, 0x9298, 0x748C, 0x778F, 0x298A, 0x791B, 0x6E48, 0x7F50, 0x9101}};

std::string encode(const RawSample& s, FrameForm form, std::uint16_t counter) {
  char buf[kMaxFrameLength];
  const std::size_t n = encode_frame(s, form, counter, buf);
  return std::string(buf, n);
}

std::string encode(const BoardStatus& s) {
  char buf[kMaxStatusLength];
  const std::size_t n = encode_status(s, buf);
  return std::string(buf, n);
}

// Builds "$" + body + "*hh\r\n" with the right checksum.
std::string with_checksum(const std::string& body) {
  const std::uint8_t sum = nmea_checksum(std::string_view(body));
  std::string s = "$" + body + "*";
  s += hex_digit(sum >> 4);
  s += hex_digit(sum);
  s += "\r\n";
  return s;
}

std::vector<Message> decode_all(GpadcDecoder& dec, const std::string& in) {
  std::vector<Message> out;
  dec.feed(std::span<const char>(in.data(), in.size()),
           [&](const Message& m) { out.push_back(m); });
  return out;
}

RawSample random_sample(std::mt19937& rng) {
  std::uniform_int_distribution<unsigned> u16(0, 0xFFFF);
  RawSample s;
  for (auto& c : s.codes) {
    c = static_cast<std::uint16_t>(u16(rng));
  }
  return s;
}

BoardStatus random_status(std::mt19937& rng) {
  std::uniform_int_distribution<std::uint32_t> u32;
  BoardStatus s;
  s.uptime_s = u32(rng);
  s.samples = u32(rng);
  s.uart_frames_dropped = u32(rng) >> (u32(rng) % 32);
  s.spi_faults = u32(rng) >> (u32(rng) % 32);
  s.firmware_version = static_cast<std::uint16_t>(u32(rng));
  s.watchdog_resets = static_cast<std::uint16_t>(u32(rng));
  s.sample_rate_hz = static_cast<std::uint16_t>(u32(rng));
  s.calibration_state = static_cast<CalibrationState>(u32(rng) % kCalibrationStateCount);
  s.clock_fallback = (u32(rng) & 1) != 0;
  s.sample_gap = (u32(rng) & 1) != 0;
  s.can_state = static_cast<CanState>(u32(rng) % kCanStateCount);
  s.can_sets_dropped = u32(rng) >> (u32(rng) % 32);
  s.can_tx_aborted = static_cast<std::uint16_t>(u32(rng));
  s.can_bus_off = static_cast<std::uint8_t>(u32(rng));
  s.can_rx_overruns = static_cast<std::uint8_t>(u32(rng));
  s.uart_rx_bytes = u32(rng) >> (u32(rng) % 32);
  s.uart_rx_overruns = u32(rng) >> (u32(rng) % 32);
  return s;
}

void expect_invariant(const GpadcDecoder& dec) {
  const DecoderCounters& c = dec.counters();
  EXPECT_EQ(c.sentences_started,
            c.accepted_total() + c.rejected_total() + (dec.in_sentence() ? 1u : 0u));
}

TEST(Gpadc, PaperFrameDecodesToTheExactCodes) {
  GpadcDecoder dec;
  const auto msgs = decode_all(dec, kPaperFrame);
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0].kind, MessageKind::kFrame);
  EXPECT_EQ(msgs[0].frame.sample, kPaperCodes);
  EXPECT_EQ(msgs[0].frame.sample[Channel::kAccelX], 0x7C9B);
  EXPECT_EQ(msgs[0].frame.sample[Channel::kGyroZ], 0x791B);
  EXPECT_EQ(msgs[0].frame.sample[Channel::kMagZ], 0x9101);
  EXPECT_EQ(msgs[0].frame.form, FrameForm::kPaper);
  EXPECT_FALSE(msgs[0].frame.has_counter);
  EXPECT_EQ(dec.counters().accepted_paper, 1u);
  EXPECT_EQ(dec.counters().rejected_total(), 0u);
  EXPECT_EQ(std::string(dec.last_sentence().data(), dec.last_sentence().size()), kPaperFrame);
}

TEST(Gpadc, PaperFrameIsReturnedOnItsFinalN) {
  GpadcDecoder dec;
  const std::string f = kPaperFrame;
  for (std::size_t i = 0; i + 1 < f.size(); ++i) {
    EXPECT_FALSE(dec.push(f[i])) << i;
  }
  const auto m = dec.push('N');
  ASSERT_TRUE(m);
  EXPECT_EQ(m->frame.sample, kPaperCodes);
  EXPECT_FALSE(dec.in_sentence());
}

TEST(Gpadc, EncoderWritesThePaperFrameByteForByte) {
  EXPECT_EQ(encode(kPaperCodes, FrameForm::kPaper, 0), kPaperFrame);
  EXPECT_EQ(encode(kPaperCodes, FrameForm::kPaper, 0).size(), kPaperFrameLength);
}

TEST(Gpadc, CheckedWorkedExamplesOfTheHeader) {
  EXPECT_EQ(encode(kPaperCodes, FrameForm::kChecked, 0x002A), kCheckedFrame);
  RawSample mid;
  mid.codes.fill(0x8000);
  EXPECT_EQ(encode(mid, FrameForm::kChecked, 0xFFFF),
            "$GPADC,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0xFFFF,N*3B"
            "\r\n");
  EXPECT_EQ(std::string(kCheckedFrame).size(), kCheckedFrameLength);
  GpadcDecoder dec;
  const auto msgs = decode_all(dec, kCheckedFrame);
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0].frame.sample, kPaperCodes);
  EXPECT_EQ(msgs[0].frame.form, FrameForm::kChecked);
  EXPECT_TRUE(msgs[0].frame.has_counter);
  EXPECT_EQ(msgs[0].frame.counter, 0x002A);
}

TEST(Gpadc, EncoderRefusesSmallBuffers) {
  char buf[kMaxFrameLength];
  EXPECT_EQ(encode_frame(kPaperCodes, FrameForm::kPaper, 0, std::span(buf, kPaperFrameLength - 1)),
            0u);
  EXPECT_EQ(
      encode_frame(kPaperCodes, FrameForm::kChecked, 0, std::span(buf, kCheckedFrameLength - 1)),
      0u);
  EXPECT_EQ(encode_frame(kPaperCodes, FrameForm::kChecked, 0, buf), kCheckedFrameLength);
  BoardStatus s;
  char sb[8];
  EXPECT_EQ(encode_status(s, sb), 0u);
}

TEST(Gpadc, RandomRoundTripsBothForms) {
  std::mt19937 rng(1);
  GpadcDecoder dec;
  for (int i = 0; i < 20000; ++i) {
    const RawSample s = random_sample(rng);
    const auto counter = static_cast<std::uint16_t>(rng());
    const FrameForm form = (i % 3 == 0) ? FrameForm::kPaper : FrameForm::kChecked;
    const std::string bytes = encode(s, form, counter);
    const auto msgs = decode_all(dec, bytes);
    ASSERT_EQ(msgs.size(), 1u) << bytes;
    EXPECT_EQ(msgs[0].frame.sample, s);
    EXPECT_EQ(msgs[0].frame.form, form);
    if (form == FrameForm::kChecked) {
      EXPECT_EQ(msgs[0].frame.counter, counter);
    }
  }
  EXPECT_EQ(dec.counters().rejected_total(), 0u);
  EXPECT_EQ(dec.counters().garbage_bytes, 0u);
  EXPECT_EQ(dec.counters().accepted_paper + dec.counters().accepted_checked, 20000u);
}

TEST(Gpadc, LowerCaseHexAndLeadingZerosAccepted) {
  GpadcDecoder dec;
  const auto msgs = decode_all(
      dec, "$GPADC,0x7c9b,0x9298,0x748c,0x778f,0x298a,0x791b,0x6e48,0x7f50,0x00009101,N");
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0].frame.sample, kPaperCodes);
  const auto m2 = decode_all(dec, with_checksum("GPADC,0x1,0x2,0x3,0x4,0x5,0x6,0x7,0x8,0x9,0xa,N"));
  ASSERT_EQ(m2.size(), 1u);
  EXPECT_EQ(m2[0].frame.sample, (RawSample{{1, 2, 3, 4, 5, 6, 7, 8, 9}}));
  EXPECT_EQ(m2[0].frame.counter, 10);
}

TEST(Gpadc, ChecksumDigitsInLowerCaseAccepted) {
  std::string f = kCheckedFrame;
  f[f.size() - 3] = 'e';  // "*4e"
  GpadcDecoder dec;
  EXPECT_EQ(decode_all(dec, f).size(), 1u);
}

TEST(Gpadc, LineEndingAfterPaperFrameIsTolerated) {
  GpadcDecoder dec;
  const std::string in = std::string(kPaperFrame) + "\r\n" + kPaperFrame + "\n" + kPaperFrame;
  EXPECT_EQ(decode_all(dec, in).size(), 3u);
  EXPECT_EQ(dec.counters().garbage_bytes, 0u);
  EXPECT_EQ(dec.counters().rejected_total(), 0u);
}

// One crafted input per rejection class; the named counter must go up by exactly one, nothing
// else may be rejected, nothing accepted; the valid frame that follows must be accepted.
struct RejectCase {
  const char* name;
  std::string input;
  std::uint64_t DecoderCounters::*counter;
};

// The worked example of board_status.hpp, field by field; status_with() replaces one field.
const std::vector<std::string> kStatusFields = {"3600", "360000", "0", "0",  "1.2", "0",
                                                "100",  "1",      "0", "0",  "1",   "0",
                                                "0",    "0",      "0", "12", "0"};
std::string status_body(const std::vector<std::string>& fields) {
  std::string b = "GPSTS";
  for (const auto& f : fields) b += "," + f;
  return b;
}
std::string status_with(std::size_t field, const std::string& value) {
  std::vector<std::string> f = kStatusFields;
  f[field] = value;
  return with_checksum(status_body(f));
}
std::string status_fields(std::size_t n) {
  std::vector<std::string> f = kStatusFields;
  f.resize(n, "0");
  return with_checksum(status_body(f));
}

std::vector<RejectCase> reject_cases() {
  const std::string v9 = "0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101";
  return {
      {"eight values", "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,N",
       &DecoderCounters::bad_field_count},
      {"eleven values", with_checksum("GPADC," + v9 + ",0x0001,0x0002,N"),
       &DecoderCounters::bad_field_count},
      {"no values", "$GPADC,N", &DecoderCounters::bad_field_count},
      {"no 0x", "$GPADC,7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::missing_hex_prefix},
      {"0X", "$GPADC,0X7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::missing_hex_prefix},
      {"empty field", "$GPADC,,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::missing_hex_prefix},
      {"counter without 0x", with_checksum("GPADC," + v9 + ",002A,N"),
       &DecoderCounters::missing_hex_prefix},
      {"non-hex digit", "$GPADC,0x7C9B,0x92G8,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::non_hex_digit},
      {"N inside a value",
       "$GPADC,0x7C9B,0x92N8,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::non_hex_digit},
      {"space", "$GPADC,0x7C9B, 0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::missing_hex_prefix},
      {"no digits", "$GPADC,0x,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::non_hex_digit},
      {"over 16 bits", "$GPADC,0x17C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N",
       &DecoderCounters::value_out_of_range},
      {"counter over 16 bits", with_checksum("GPADC," + v9 + ",0x10000,N"),
       &DecoderCounters::value_out_of_range},
      {"bad checksum",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4F\r\n",
       &DecoderCounters::bad_checksum},
      {"corrupted byte",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F51,0x9101,0x002A,N*4E\r\n",
       &DecoderCounters::bad_checksum},
      {"checksum not hex",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4G\r\n",
       &DecoderCounters::bad_checksum},
      {"checksum one digit",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4\r\n",
       &DecoderCounters::bad_checksum},
      {"no checksum",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N\r\n",
       &DecoderCounters::missing_checksum},
      {"status without checksum", "$" + status_body(kStatusFields) + "\r\n",
       &DecoderCounters::missing_checksum},
      {"no N, line end",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101\r\n",
       &DecoderCounters::missing_terminator},
      {"no N, checksum", with_checksum("GPADC," + v9 + ",0x002A"),
       &DecoderCounters::missing_terminator},
      {"no LF",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4E\rX",
       &DecoderCounters::missing_line_end},
      {"LF only",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4E\n",
       &DecoderCounters::missing_line_end},
      {"too long", "$GPADC,0x" + std::string(200, '0') + "1," + v9 + ",N",
       &DecoderCounters::too_long},
      {"too long status", "$GPSTS," + std::string(200, '1') + "*00\r\n",
       &DecoderCounters::too_long},
      {"truncated by $", "$GPADC,0x7C9B,0x9298,0x74", &DecoderCounters::truncated},
      {"truncated id", "$GPA", &DecoderCounters::truncated},
      {"truncated in checksum",
       "$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4",
       &DecoderCounters::truncated},
      {"GPGGA", with_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
       &DecoderCounters::unknown_sentence},
      {"lower-case id", "$gpadc,0x7C9B,N", &DecoderCounters::unknown_sentence},
      {"long id", "$GPADCX,0x7C9B,N", &DecoderCounters::unknown_sentence},
      {"bare $ line", "$\r\n", &DecoderCounters::unknown_sentence},
      {"status sixteen fields", status_fields(16), &DecoderCounters::bad_status_field},
      {"status eighteen fields", status_fields(18), &DecoderCounters::bad_status_field},
      {"status nine fields (the old layout)", with_checksum("GPSTS,3600,360000,0,0,1.2,0,100,1,0"),
       &DecoderCounters::bad_status_field},
      {"status bad cal state", status_with(7, "7"), &DecoderCounters::bad_status_field},
      {"status bad clock flag", status_with(8, "2"), &DecoderCounters::bad_status_field},
      {"status bad gap flag", status_with(9, "2"), &DecoderCounters::bad_status_field},
      {"status bad CAN state", status_with(10, "5"), &DecoderCounters::bad_status_field},
      {"status CAN state two digits", status_with(10, "01"), &DecoderCounters::bad_status_field},
      {"status uptime over 32 bits", status_with(0, "4294967296"),
       &DecoderCounters::bad_status_field},
      {"status CAN aborts over 16 bits", status_with(12, "65536"),
       &DecoderCounters::bad_status_field},
      {"status bus-off over 8 bits", status_with(13, "256"), &DecoderCounters::bad_status_field},
      {"status minor over 255", status_with(4, "1.256"), &DecoderCounters::bad_status_field},
      {"status negative", status_with(0, "-1"), &DecoderCounters::bad_status_field},
      {"status empty field", status_with(1, ""), &DecoderCounters::bad_status_field},
      {"status empty last field", status_with(16, ""), &DecoderCounters::bad_status_field},
      {"status version without dot", status_with(4, "12"), &DecoderCounters::bad_status_field},
      {"status bad checksum", "$" + status_body(kStatusFields) + "*71\r\n",
       &DecoderCounters::bad_checksum},
  };
}

TEST(Gpadc, EachRejectionClassHasItsCounter) {
  for (const RejectCase& rc : reject_cases()) {
    SCOPED_TRACE(rc.name);
    GpadcDecoder dec;
    const auto msgs = decode_all(dec, rc.input);
    EXPECT_TRUE(msgs.empty());
    // A following '$' finishes a sentence still in progress (the truncated cases).
    const auto next = decode_all(dec, kCheckedFrame);
    const DecoderCounters& c = dec.counters();
    EXPECT_EQ(c.*rc.counter, 1u);
    EXPECT_EQ(c.rejected_total(), 1u);
    ASSERT_EQ(next.size(), 1u) << "no resynchronisation";
    EXPECT_EQ(next[0].frame.sample, kPaperCodes);
    EXPECT_EQ(next[0].frame.counter, 0x2A);
    EXPECT_EQ(c.accepted_checked, 1u);
    EXPECT_EQ(c.accepted_total(), 1u);
    expect_invariant(dec);
  }
}

TEST(Gpadc, RejectCasesCoverEveryRejectionCounter) {
  // rejected_total() sums exactly the rejection counters; each must have a crafted case.
  std::vector<std::uint64_t DecoderCounters::*> seen;
  for (const RejectCase& rc : reject_cases()) {
    if (std::find(seen.begin(), seen.end(), rc.counter) == seen.end()) {
      seen.push_back(rc.counter);
    }
  }
  DecoderCounters all;
  for (auto m : seen) {
    all.*m = 1;
  }
  EXPECT_EQ(all.rejected_total(), seen.size());
  EXPECT_EQ(seen.size(), 12u);
}

TEST(Gpadc, CounterUnwrapper) {
  CounterUnwrapper u;
  EXPECT_EQ(u.unwrap(65534), 65534);
  EXPECT_EQ(u.unwrap(65535), 65535);
  EXPECT_EQ(u.unwrap(0), 65536);
  EXPECT_EQ(u.unwrap(5), 65541);      // 4 lost
  EXPECT_EQ(u.unwrap(5), 65541);      // repeated
  EXPECT_EQ(u.unwrap(3), 65539);      // late
  EXPECT_EQ(u.unwrap(65535), 65535);  // back across the wrap
  for (std::int64_t i = 65536; i < std::int64_t{5} * 65536; i += 1000) {
    EXPECT_EQ(u.unwrap(static_cast<std::uint16_t>(i)), i);
  }
  CounterUnwrapper d;
  EXPECT_EQ(d.unwrap(10), 10);
  EXPECT_EQ(d.unwrap(5), 5);  // a step back below the first value is allowed
  d.reset();
  EXPECT_EQ(d.unwrap(7), 7);
}

TEST(Gpadc, SingleByteCorruptionNeverYieldsWrongCodes) {
  // Every checked frame gets one byte replaced by a random other byte (or stays intact). The
  // decoder must accept exactly the intact frames as checked frames and never return codes that
  // were not sent. (A corrupted counter digit that turns into 'N' can end the frame early as a
  // valid paper frame: its codes are still the ones sent.)
  std::mt19937 rng(13);
  std::string bytes;
  std::vector<RawSample> sent;
  std::vector<bool> intact;
  for (int i = 0; i < 20000; ++i) {
    const RawSample s = random_sample(rng);
    std::string f = encode(s, FrameForm::kChecked, static_cast<std::uint16_t>(i));
    const bool keep = rng() % 4 == 0;
    if (!keep) {
      const std::size_t at = rng() % f.size();
      char c = f[at];
      // (A case change of a hex letter is no corruption: both cases are accepted.)
      while (std::tolower(static_cast<unsigned char>(c)) ==
             std::tolower(static_cast<unsigned char>(f[at]))) {
        c = static_cast<char>(rng());
      }
      f[at] = c;
    }
    bytes += f;
    sent.push_back(s);
    intact.push_back(keep);
  }
  GpadcDecoder dec;
  const auto msgs = decode_all(dec, bytes);
  std::size_t next = 0;  // msgs must be a subsequence of sent, in order
  std::size_t checked = 0;
  for (const Message& m : msgs) {
    ASSERT_EQ(m.kind, MessageKind::kFrame);
    while (next < sent.size() && !(sent[next] == m.frame.sample)) {
      ++next;
    }
    ASSERT_LT(next, sent.size()) << "decoder returned codes that were never sent";
    if (m.frame.form == FrameForm::kChecked) {
      EXPECT_TRUE(intact[next]);
      EXPECT_EQ(m.frame.counter, static_cast<std::uint16_t>(next));
      ++checked;
    }
    ++next;
  }
  EXPECT_EQ(checked, static_cast<std::size_t>(std::count(intact.begin(), intact.end(), true)));
  expect_invariant(dec);
}

TEST(Gpadc, GarbageBetweenSentencesIsCounted) {
  GpadcDecoder dec;
  const auto msgs =
      decode_all(dec, std::string("abc\x01\xff") + kCheckedFrame + "zz" + kPaperFrame);
  EXPECT_EQ(msgs.size(), 2u);
  EXPECT_EQ(dec.counters().garbage_bytes, 7u);
  EXPECT_EQ(dec.counters().rejected_total(), 0u);
}

TEST(Gpadc, ResynchronisesAfterRandomGarbage) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> len(0, 200);
  // Garbage alphabets: any byte, printable protocol-like bytes, bytes of real frames cut up.
  const std::string protocolish = "$GPADC,0x0123456789ABCDEFN*\r\n";
  for (int round = 0; round < 3000; ++round) {
    std::string garbage;
    const int n = len(rng);
    for (int i = 0; i < n; ++i) {
      switch (round % 3) {
        case 0:
          garbage += static_cast<char>(byte(rng));
          break;
        case 1:
          garbage += protocolish[static_cast<std::size_t>(byte(rng)) % protocolish.size()];
          break;
        default: {
          const std::string f = encode(random_sample(rng), FrameForm::kChecked, 1);
          garbage += f.substr(0, static_cast<std::size_t>(byte(rng)) % f.size());
        }
      }
    }
    GpadcDecoder dec;
    decode_all(dec, garbage);
    const RawSample s = random_sample(rng);
    const auto msgs = decode_all(dec, encode(s, FrameForm::kChecked, 77));
    ASSERT_EQ(msgs.size(), 1u) << "round " << round;
    EXPECT_EQ(msgs[0].frame.sample, s);
    EXPECT_EQ(msgs[0].frame.counter, 77);
    expect_invariant(dec);
  }
}

// A stream of checked, paper and status sentences with garbage in between.
struct Stream {
  std::string bytes;
  std::vector<Message> expected;
};

Stream make_stream(std::mt19937& rng, int count) {
  Stream s;
  for (int i = 0; i < count; ++i) {
    Message m;
    switch (rng() % 5) {
      case 0:
        m.kind = MessageKind::kFrame;
        m.frame.sample = random_sample(rng);
        m.frame.form = FrameForm::kPaper;
        s.bytes += encode(m.frame.sample, FrameForm::kPaper, 0);
        if (rng() % 2) {
          s.bytes += "\r\n";
        }
        break;
      case 1:
        m.kind = MessageKind::kStatus;
        m.status = random_status(rng);
        s.bytes += encode(m.status);
        break;
      default:
        m.kind = MessageKind::kFrame;
        m.frame.sample = random_sample(rng);
        m.frame.form = FrameForm::kChecked;
        m.frame.has_counter = true;
        m.frame.counter = static_cast<std::uint16_t>(i);
        s.bytes += encode(m.frame.sample, FrameForm::kChecked, m.frame.counter);
    }
    if (rng() % 7 == 0) {
      s.bytes += "#junk#";
    }
    s.expected.push_back(m);
  }
  return s;
}

void expect_same(const std::vector<Message>& got, const std::vector<Message>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].kind, want[i].kind) << i;
    if (got[i].kind == MessageKind::kFrame) {
      EXPECT_EQ(got[i].frame, want[i].frame) << i;
    } else {
      EXPECT_EQ(got[i].status, want[i].status) << i;
    }
  }
}

TEST(Gpadc, InterleavedFormsAndStatusOnOneStream) {
  std::mt19937 rng(11);
  const Stream s = make_stream(rng, 500);
  GpadcDecoder dec;
  expect_same(decode_all(dec, s.bytes), s.expected);
  EXPECT_EQ(dec.counters().rejected_total(), 0u);
  EXPECT_GT(dec.counters().accepted_paper, 50u);
  EXPECT_GT(dec.counters().accepted_checked, 50u);
  EXPECT_GT(dec.counters().accepted_status, 50u);
}

TEST(Gpadc, FramesSplitAcrossReadBoundaries) {
  std::mt19937 rng(3);
  const Stream s = make_stream(rng, 60);
  // Fixed chunk sizes 1..N.
  for (std::size_t chunk = 1; chunk <= 2 * kMaxFrameLength + 3; ++chunk) {
    GpadcDecoder dec;
    std::vector<Message> got;
    for (std::size_t at = 0; at < s.bytes.size(); at += chunk) {
      const std::size_t n = std::min(chunk, s.bytes.size() - at);
      dec.feed(std::span<const char>(s.bytes.data() + at, n),
               [&](const Message& m) { got.push_back(m); });
    }
    SCOPED_TRACE(chunk);
    expect_same(got, s.expected);
  }
  // Random splits, and push() byte by byte.
  for (int round = 0; round < 200; ++round) {
    GpadcDecoder dec;
    std::vector<Message> got;
    std::size_t at = 0;
    while (at < s.bytes.size()) {
      const std::size_t n = std::min<std::size_t>(rng() % 100, s.bytes.size() - at);
      dec.feed(std::span<const char>(s.bytes.data() + at, n),
               [&](const Message& m) { got.push_back(m); });
      at += n;
    }
    expect_same(got, s.expected);
  }
  GpadcDecoder dec;
  std::vector<Message> got;
  for (char c : s.bytes) {
    if (auto m = dec.push(c)) {
      got.push_back(*m);
    }
  }
  expect_same(got, s.expected);
}

TEST(Gpadc, PollStopsRightAfterEachMessage) {
  const std::string two = std::string(kCheckedFrame) + kPaperFrame;
  GpadcDecoder dec;
  std::span<const char> in(two.data(), two.size());
  Message m;
  ASSERT_TRUE(dec.poll(in, m));
  EXPECT_EQ(in.size(), kPaperFrameLength);
  EXPECT_EQ(std::string(dec.last_sentence().data(), dec.last_sentence().size()), kCheckedFrame);
  ASSERT_TRUE(dec.poll(in, m));
  EXPECT_TRUE(in.empty());
  EXPECT_FALSE(dec.poll(in, m));
  EXPECT_EQ(dec.counters().bytes, two.size());
}

TEST(Gpadc, CounterWrapsModulo65536) {
  GpadcDecoder dec;
  std::vector<std::uint16_t> got;
  std::string in;
  for (std::uint32_t c = 65530; c < 65540; ++c) {
    in += encode(kPaperCodes, FrameForm::kChecked, static_cast<std::uint16_t>(c));
  }
  for (const Message& m : decode_all(dec, in)) {
    got.push_back(m.frame.counter);
  }
  EXPECT_EQ(got,
            (std::vector<std::uint16_t>{65530, 65531, 65532, 65533, 65534, 65535, 0, 1, 2, 3}));
}

TEST(Gpadc, CountersResetAndInvariantUnderRandomBytes) {
  std::mt19937 rng(5);
  GpadcDecoder dec;
  const std::string alphabet = "$GPADCST,0x123456789ABCDEFN*\r\n.";
  std::string in;
  for (int i = 0; i < 200000; ++i) {
    in += alphabet[rng() % alphabet.size()];
  }
  decode_all(dec, in);
  expect_invariant(dec);
  EXPECT_EQ(dec.counters().bytes, in.size());
  EXPECT_GT(dec.counters().sentences_started, 1000u);
  dec.reset_counters();
  EXPECT_EQ(dec.counters(), DecoderCounters{});
}

TEST(GpadcStatus, WorkedExampleOfTheHeader) {
  BoardStatus s;
  s.uptime_s = 3600;
  s.samples = 360000;
  s.firmware_version = make_firmware_version(1, 2);
  s.sample_rate_hz = 100;
  s.calibration_state = CalibrationState::kValid;
  s.can_state = CanState::kErrorActive;
  s.uart_rx_bytes = 12;
  EXPECT_EQ(encode(s), "$GPSTS,3600,360000,0,0,1.2,0,100,1,0,0,1,0,0,0,0,12,0*70\r\n");
  EXPECT_EQ(encode(s), with_checksum(status_body(kStatusFields)));
  GpadcDecoder dec;
  const auto msgs = decode_all(dec, encode(s));
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0].kind, MessageKind::kStatus);
  EXPECT_EQ(msgs[0].status, s);
}

TEST(GpadcStatus, ExtremesFitTheMaximumLength) {
  BoardStatus s;
  s.uptime_s = s.samples = s.uart_frames_dropped = s.spi_faults = 0xFFFFFFFFu;
  s.firmware_version = s.watchdog_resets = s.sample_rate_hz = 0xFFFF;
  s.calibration_state = CalibrationState::kBadVersion;
  s.clock_fallback = s.sample_gap = true;
  s.can_state = CanState::kListenOnly;
  s.can_sets_dropped = s.uart_rx_bytes = s.uart_rx_overruns = 0xFFFFFFFFu;
  s.can_tx_aborted = 0xFFFF;
  s.can_bus_off = s.can_rx_overruns = 0xFF;
  const std::string e = encode(s);
  EXPECT_EQ(e.size(), kMaxStatusLength);
  EXPECT_LE(e.size() - 6, kMaxBodyLength);
  EXPECT_EQ(e.substr(0, 48), "$GPSTS,4294967295,4294967295,4294967295,42949672");
  GpadcDecoder dec;
  const auto msgs = decode_all(dec, e);
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0].status, s);
  EXPECT_EQ(encode(BoardStatus{}), with_checksum("GPSTS,0,0,0,0,0.0,0,0,0,0,0,0,0,0,0,0,0,0"));
}

TEST(GpadcStatus, RandomRoundTrips) {
  std::mt19937 rng(9);
  GpadcDecoder dec;
  for (int i = 0; i < 5000; ++i) {
    const BoardStatus s = random_status(rng);
    const auto msgs = decode_all(dec, encode(s));
    ASSERT_EQ(msgs.size(), 1u);
    EXPECT_EQ(msgs[0].status, s);
  }
  EXPECT_EQ(dec.counters().accepted_status, 5000u);
}

TEST(Checksum, KnownValues) {
  EXPECT_EQ(nmea_checksum(std::string_view("GPSTS,3600,360000,0,0,1.2,0,100,1,0,0,1,0,0,0,0,12,0")),
            0x70);
  // The NMEA reference example.
  EXPECT_EQ(nmea_checksum(std::string_view(
                "GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,")),
            0x76);
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc32(std::span<const std::uint8_t>(check)), 0xCBF43926u);
  EXPECT_EQ(crc32(std::span<const std::uint8_t>(check + 4, 5),
                  crc32(std::span<const std::uint8_t>(check, 4))),
            0xCBF43926u);
  EXPECT_EQ(crc32(std::as_bytes(std::span<const std::uint8_t>(check))), 0xCBF43926u);
}

}  // namespace
}  // namespace ahrs
