// The board's NMEA text sentences: complete at the longest text, clipped beyond it, bounded by
// the buffer they are written into, and skipped by the host decoder as unknown sentences.
#include "ahrs/fw/text_sentence.hpp"

#include <gtest/gtest.h>

#include <string>

#include "../decoded_text.hpp"
#include "ahrs/checksum.hpp"

namespace ahrs::fw {
namespace {

std::string encode(TextSeverity sev, std::string_view text) {
  std::array<char, kMaxTextSentenceLength> buf{};
  const std::size_t n = encode_text_sentence(sev, text, buf);
  return {buf.data(), n};
}

TEST(TextSentence, LongestBannerLineIsComplete) {
  // The clock line of a board on the HSI PLL: 61 characters of text, an 82-byte sentence.
  TextLine line;
  line.str("clock=hsi-pll fallback=").num(1).str(" sysclk=").num(168'000'000).str(" fault=");
  line.str("hse-not-ready");
  ASSERT_EQ(line.text().size(), kMaxText);
  EXPECT_FALSE(line.clipped());
  const std::string s = encode(TextSeverity::kWarning, line.text());
  ASSERT_EQ(s.size(), kMaxTextSentenceLength);
  EXPECT_EQ(s,
            "$GPTXT,01,01,01,clock=hsi-pll fallback=1 sysclk=168000000 fault=hse-not-ready*3C\r\n");
  EXPECT_EQ(nmea_checksum(std::string_view(s).substr(1, s.size() - 6)), 0x3C);
}

TEST(TextSentence, LongerTextIsClippedNotOverrun) {
  TextLine line;
  line.str("tick=systick fallback=tim2-not-counting rate=1000 spi_hz=1312500 can=off");
  EXPECT_TRUE(line.clipped());
  EXPECT_EQ(line.text(), "tick=systick fallback=tim2-not-counting rate=1000 spi_hz=1312");
  line.num(4'294'967'295u).hex(0xDEADBEEF);  // more after the clip: still bounded
  EXPECT_EQ(line.text().size(), kMaxText);
  const std::string s = encode(TextSeverity::kNotice, std::string(200, 'x'));
  EXPECT_EQ(s.size(), kMaxTextSentenceLength);
  line.clear();
  EXPECT_EQ(line.text(), "");
  EXPECT_FALSE(line.clipped());
}

TEST(TextSentence, RefusesABufferTooSmall) {
  std::array<char, kMaxTextSentenceLength> buf{};
  buf.fill('#');
  const std::string_view text = "uart=115200 cal=valid start=ok";
  const std::size_t need = 13 + 3 + text.size() + 5;
  EXPECT_EQ(encode_text_sentence(TextSeverity::kNotice, text, std::span(buf).first(need - 1)), 0u);
  EXPECT_EQ(buf[need - 1], '#');  // nothing written past the span
  EXPECT_EQ(encode_text_sentence(TextSeverity::kNotice, text, std::span(buf).first(need)), need);
}

TEST(TextSentence, NumbersAndUnsafeCharacters) {
  TextLine line;
  line.num(0).str(" ").num(4'294'967'295u).str(" ").hex(0x0800'0210);
  EXPECT_EQ(line.text(), "0 4294967295 0x08000210");
  const std::string s = encode(TextSeverity::kError, "a$b*c,d\te");
  EXPECT_EQ(s.substr(0, 26), "$GPTXT,01,01,00,a_b_c_d_e*");
}

TEST(TextSentence, HostDecoderSkipsItAsUnknownSentence) {
  const std::string s = encode(TextSeverity::kWarning, "clock=hsi fallback=1") +
                        encode(TextSeverity::kNotice, "uart=115200 cal=valid start=ok");
  const test::Decoded d = test::decode(s);
  EXPECT_EQ(d.counters.unknown_sentence, 2u);
  EXPECT_EQ(d.counters.garbage_bytes, 0u);
}

}  // namespace
}  // namespace ahrs::fw
