// The command protocol (ahrs/command.hpp): the parser, the encoders, the line assembler and the
// sequence window, with the worked examples of docs/protocol.md.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ahrs/checksum.hpp"
#include "ahrs/command.hpp"

namespace ahrs {
namespace {

std::string sentence(std::string_view body) {
  const std::uint8_t x = nmea_checksum(body);
  return "$" + std::string(body) + "*" + hex_digit(x >> 4U) + hex_digit(x);
}

std::string encoded(const Command& c) {
  std::array<char, kMaxSentenceLength> buf{};
  const std::size_t n = encode_command(c, buf);
  return std::string(buf.data(), n);
}

TEST(Command, WorkedExamplesOfTheProtocolDocument) {
  // docs/protocol.md quotes these sentences with their checksums.
  EXPECT_EQ(encoded(Command{.seq = 1, .verb = CommandVerb::kInfo}), "$GPCMD,1,INFO*62\r\n");
  EXPECT_EQ(encoded(Command{.seq = 2, .verb = CommandVerb::kRate, .value = 200}),
            "$GPCMD,2,RATE,200*73\r\n");
  ReplyWriter w(2, true, "RATE");
  w.field_u32(200);
  EXPECT_EQ(w.finish_ok(), "$GPRSP,2,RATE,OK,200*40\r\n");
  ReplyWriter e(0, false, "?");
  EXPECT_EQ(e.finish_error(CommandError::kOversized), "$GPRSP,-,?,ERR,length*0D\r\n");
  ReplyWriter n(20, true, "READ");
  EXPECT_EQ(n.finish_error(CommandError::kNoRecord), "$GPRSP,20,READ,ERR,norecord*1F\r\n");
  ReplyWriter r(12, true, "STATUS");
  EXPECT_EQ(r.finish_error(CommandError::kReplayed), "$GPRSP,12,STATUS,ERR,replay*07\r\n");
  Command wd{
      .seq = 5, .verb = CommandVerb::kWriteData, .value = 0, .crc = 0x181417A8, .data_len = 16};
  const std::uint8_t head[16] = {0x41, 0x43, 0x41, 0x4C, 0x01, 0x00, 0x6C, 0x00,
                                 0x00, 0x00, 0x00, 0x00, 0x00, 0xC0, 0xE5, 0x3F};
  for (std::size_t i = 0; i < 16; ++i) wd.data[i] = static_cast<std::byte>(head[i]);
  EXPECT_EQ(crc32(std::span<const std::byte>(wd.data.data(), 16)), 0x181417A8U);
  EXPECT_EQ(encoded(wd), "$GPCMD,5,WDATA,0,4143414C01006C000000000000C0E53F,181417A8*32\r\n");
}

TEST(Command, EveryVerbRoundTripsThroughTheEncoderAndTheParser) {
  Command wd{.seq = 65535, .verb = CommandVerb::kWriteData, .value = 96, .data_len = 12};
  for (std::size_t i = 0; i < wd.data_len; ++i) wd.data[i] = static_cast<std::byte>(0xF0 + i);
  wd.crc = crc32(std::span<const std::byte>(wd.data.data(), wd.data_len));
  const Command cases[] = {
      {.seq = 0, .verb = CommandVerb::kInfo},
      {.seq = 9, .verb = CommandVerb::kStatus},
      {.seq = 10, .verb = CommandVerb::kRate, .value = 1000},
      {.seq = 11, .verb = CommandVerb::kForm, .value = 1},
      {.seq = 12, .verb = CommandVerb::kForm, .value = 0},
      {.seq = 13, .verb = CommandVerb::kUart, .value = 0},
      {.seq = 14, .verb = CommandVerb::kCan, .value = 1},
      {.seq = 15, .verb = CommandVerb::kWriteBegin, .value = 108, .crc = 0xDEADBEEF},
      wd,
      {.seq = 16, .verb = CommandVerb::kWriteEnd},
      {.seq = 17, .verb = CommandVerb::kRead, .value = 32},
      {.seq = 18, .verb = CommandVerb::kReboot},
  };
  for (const Command& c : cases) {
    const std::string s = encoded(c);
    ASSERT_FALSE(s.empty()) << to_string(c.verb);
    EXPECT_LE(s.size(), kMaxSentenceLength);
    const ParsedCommand p = parse_command(std::string_view(s).substr(0, s.size() - 2));
    ASSERT_EQ(p.error, CommandError::kNone) << s;
    EXPECT_EQ(p.command.seq, c.seq);
    EXPECT_EQ(p.command.verb, c.verb);
    EXPECT_EQ(p.command.value, c.value);
    EXPECT_EQ(p.command.crc, c.crc);
    EXPECT_EQ(p.command.data_len, c.data_len);
    EXPECT_EQ(p.command.data, c.data);
  }
}

TEST(Command, MalformedLinesAreRefusedAsSyntaxWithTheSeqWhenReadable) {
  const struct {
    std::string line;
    bool has_seq;
  } cases[] = {
      {"GPCMD,1,INFO*62", false},                        // no '$'
      {"$GPCMD,1,INFO*63", false},                       // checksum off by one
      {"$GPCMD,1,INFO", false},                          // no checksum
      {sentence("GPXXX,1,INFO"), false},                 // other sentence
      {sentence("GPCMD,1"), false},                      // no verb
      {sentence("GPCMD,65536,INFO"), false},             // seq out of range
      {sentence("GPCMD,-1,INFO"), false},                // sign
      {sentence("GPCMD,1,HELLO"), true},                 // unknown verb
      {sentence("GPCMD,1,INFO,1"), true},                // argument too many
      {sentence("GPCMD,1,RATE"), true},                  // argument missing
      {sentence("GPCMD,1,RATE,2x0"), true},              // not a number
      {sentence("GPCMD,1,FORM,paper"), true},            // lower case
      {sentence("GPCMD,1,UART,YES"), true},              // neither ON nor OFF
      {sentence("GPCMD,1,WBEGIN,108,1234"), true},       // CRC not 8 digits
      {sentence("GPCMD,1,WDATA,0,ABC,00000000"), true},  // odd hex digits
      {sentence("GPCMD,1,WDATA,0,,00000000"), true},     // no data
      {sentence("GPCMD,1,WDATA,0," + std::string(34, 'A') + ",00000000"), true},  // 17 bytes
  };
  for (const auto& c : cases) {
    const ParsedCommand p = parse_command(c.line);
    EXPECT_EQ(p.error, CommandError::kMalformed) << c.line;
    EXPECT_EQ(p.has_seq, c.has_seq) << c.line;
  }
}

TEST(Command, RateOutsideTenToThousandIsARangeError) {
  EXPECT_EQ(parse_command(sentence("GPCMD,1,RATE,9")).error, CommandError::kRange);
  EXPECT_EQ(parse_command(sentence("GPCMD,1,RATE,1001")).error, CommandError::kRange);
  EXPECT_EQ(parse_command(sentence("GPCMD,1,RATE,10")).error, CommandError::kNone);
  EXPECT_EQ(parse_command(sentence("GPCMD,1,RATE,1000")).error, CommandError::kNone);
}

TEST(Command, ALineLongerThanNmeaIsOversized) {
  // 80 bytes + CR LF = 82 is the limit.
  std::string body = "GPCMD,1,STATUS";
  const std::string ok = sentence(body);
  std::string longer = sentence("GPCMD,1,RATE," + std::string(63, '0') + "1");
  ASSERT_EQ(longer.size(), 81U);
  EXPECT_EQ(parse_command(longer).error, CommandError::kOversized);
  EXPECT_EQ(parse_command(ok).error, CommandError::kNone);
}

TEST(LineAssembler, SplitsLinesDropsCrAndReportsAnOverlongLineOnce) {
  LineAssembler a;
  std::vector<std::string> lines;
  int oversized = 0;
  const std::string in = "$A\r\n\n$B\n" + std::string(200, 'x') + "\n$C\r\n";
  for (char c : in) {
    const LineAssembler::Event e = a.push(c);
    if (e == LineAssembler::Event::kLine) lines.emplace_back(a.line());
    if (e == LineAssembler::Event::kOversized) ++oversized;
  }
  EXPECT_EQ(lines, (std::vector<std::string>{"$A", "$B", "$C"}));
  EXPECT_EQ(oversized, 1);
}

TEST(SequenceWindow, ReplayAndStepsBackAreRefusedAndInfoRestartsTheWindow) {
  SequenceWindow w;
  EXPECT_EQ(w.check(100, CommandVerb::kStatus), CommandError::kNone);  // the first starts it
  EXPECT_EQ(w.check(100, CommandVerb::kStatus), CommandError::kReplayed);
  EXPECT_EQ(w.check(99, CommandVerb::kStatus), CommandError::kOutOfOrder);
  EXPECT_EQ(w.check(101, CommandVerb::kStatus), CommandError::kNone);
  EXPECT_EQ(w.check(101 + 0x8000, CommandVerb::kStatus), CommandError::kOutOfOrder);
  EXPECT_EQ(w.check(101 + 0x7FFF, CommandVerb::kStatus), CommandError::kNone);
  EXPECT_EQ(w.check(5, CommandVerb::kInfo), CommandError::kNone);  // restart
  EXPECT_EQ(w.check(6, CommandVerb::kStatus), CommandError::kNone);
  EXPECT_EQ(w.check(65535, CommandVerb::kInfo), CommandError::kNone);
  EXPECT_EQ(w.check(0, CommandVerb::kStatus), CommandError::kNone);  // wraps
}

TEST(Reply, ParseReadsOkFieldsErrorsAndRejectsBadChecksums) {
  ReplyWriter w(7, true, "READ");
  w.field_u32(16);
  const std::array<std::byte, 2> b{std::byte{0xAB}, std::byte{0x01}};
  w.field_bytes(b);
  const std::string ok(w.finish_ok());
  const ReplyView r = parse_reply(std::string_view(ok).substr(0, ok.size() - 2));
  ASSERT_TRUE(r.valid);
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.seq, 7);
  EXPECT_EQ(r.verb, "READ");
  ASSERT_EQ(r.field_count, 2U);
  EXPECT_EQ(r.fields[0], "16");
  EXPECT_EQ(r.fields[1], "AB01");

  ReplyWriter e(8, true, "WEND");
  const std::string err(e.finish_error(CommandError::kCrc));
  const ReplyView re = parse_reply(std::string_view(err).substr(0, err.size() - 2));
  ASSERT_TRUE(re.valid);
  EXPECT_FALSE(re.ok);
  EXPECT_EQ(re.error, CommandError::kCrc);

  std::string bad = ok.substr(0, ok.size() - 2);
  bad[8] = '9';  // the seq digit: checksum no longer matches
  EXPECT_FALSE(parse_reply(bad).valid);
}

TEST(Reply, AFieldListTooLongForASentenceGivesNoReplyRatherThanATornOne) {
  ReplyWriter w(1, true, "READ");
  for (int i = 0; i < 20; ++i) w.field_hex32(0x12345678);
  EXPECT_TRUE(w.finish_ok().empty());
}

}  // namespace
}  // namespace ahrs

namespace ahrs {
namespace {

std::vector<CanSegment> segments(std::string_view s, std::uint8_t counter) {
  std::array<CanSegment, kMaxCanSegments> seg{};
  const std::size_t n = segment_sentence(s, counter, seg);
  return {seg.begin(), seg.begin() + static_cast<std::ptrdiff_t>(n)};
}

CanPushResult push(CanSentenceAssembler& a, const CanSegment& f) {
  return a.push(f.dlc, std::span<const std::uint8_t, 8>(f.data));
}

TEST(CanSegments, ASentenceGoesOverInSevenByteFramesAndComesBackWhole) {
  const std::string s = "$GPCMD,13,READ,16*66\r\n";  // 22 bytes: 4 frames
  const std::vector<CanSegment> f = segments(s, 5);
  ASSERT_EQ(f.size(), 4U);
  EXPECT_EQ(f[0].data[0], 0x50);
  EXPECT_EQ(f[3].data[0], 0x53);
  EXPECT_EQ(f[3].dlc, 2);  // one byte left: the LF
  CanSentenceAssembler a;
  for (std::size_t i = 0; i + 1 < f.size(); ++i) {
    const CanPushResult r = push(a, f[i]);
    EXPECT_EQ(r.error, CommandError::kNone);
    EXPECT_FALSE(r.complete);
  }
  const CanPushResult r = push(a, f.back());
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(a.line(), "$GPCMD,13,READ,16*66");
  // The longest sentence takes 12 frames; one byte more does not go.
  EXPECT_EQ(segments(std::string(kMaxSentenceLength, 'x'), 0).size(), 12U);
  EXPECT_TRUE(segments(std::string(kMaxSentenceLength + 1, 'x'), 0).empty());
}

TEST(CanSegments, MissingReorderedRepeatedAndForeignFramesAreOutOfOrder) {
  const std::vector<CanSegment> a = segments("$GPCMD,13,READ,16*66\r\n", 1);
  const std::vector<CanSegment> b = segments("$GPCMD,14,READ,32*61\r\n", 2);
  CanSentenceAssembler as;
  EXPECT_EQ(push(as, a[0]).error, CommandError::kNone);
  EXPECT_EQ(push(as, a[2]).error, CommandError::kOutOfOrder);  // a[1] lost
  EXPECT_EQ(push(as, a[3]).error, CommandError::kOutOfOrder);  // nothing under way
  EXPECT_EQ(push(as, a[0]).error, CommandError::kNone);
  EXPECT_EQ(push(as, a[1]).error, CommandError::kNone);
  EXPECT_EQ(push(as, a[1]).error, CommandError::kOutOfOrder);  // repeated
  EXPECT_EQ(push(as, a[0]).error, CommandError::kNone);
  EXPECT_EQ(push(as, b[1]).error, CommandError::kOutOfOrder);  // another sentence's frame
  EXPECT_EQ(push(as, a[0]).error, CommandError::kNone);
  const CanPushResult r = push(as, b[0]);  // a new sentence starts before the last ended
  EXPECT_TRUE(r.dropped_previous);
  for (std::size_t i = 1; i < b.size(); ++i) EXPECT_EQ(push(as, b[i]).error, CommandError::kNone);
  EXPECT_EQ(as.line(), "$GPCMD,14,READ,32*61");
  EXPECT_EQ(as.push(0, std::span<const std::uint8_t, 8>(a[0].data)).error,
            CommandError::kMalformed);
}

TEST(CanSegments, TwelveFramesWithoutALineEndAreOversized) {
  CanSentenceAssembler as;
  CanSegment f{.dlc = 8, .data = {0, 'x', 'x', 'x', 'x', 'x', 'x', 'x'}};
  for (std::uint8_t i = 0; i < 11; ++i) {
    f.data[0] = i;
    EXPECT_EQ(push(as, f).error, CommandError::kNone) << int{i};
  }
  f.data[0] = 11;
  EXPECT_EQ(push(as, f).error, CommandError::kOversized);
}

}  // namespace
}  // namespace ahrs

namespace ahrs {
namespace {

TEST(CanSegments, TheWorkedExampleOfTheProtocolDocument) {
  std::array<CanSegment, kMaxCanSegments> seg{};
  const std::string s = "$GPCMD,2,RATE,250*76\r\n";
  ASSERT_EQ(segment_sentence(s, 1, seg), 4U);
  const std::array<std::uint8_t, 8> f0{0x10, 0x24, 0x47, 0x50, 0x43, 0x4D, 0x44, 0x2C};
  const std::array<std::uint8_t, 8> f2{0x12, 0x32, 0x35, 0x30, 0x2A, 0x37, 0x36, 0x0D};
  EXPECT_EQ(seg[0].data, f0);
  EXPECT_EQ(seg[2].data, f2);
  EXPECT_EQ(seg[3].dlc, 2);
  EXPECT_EQ(seg[3].data[0], 0x13);
  EXPECT_EQ(seg[3].data[1], 0x0A);
}

}  // namespace
}  // namespace ahrs
