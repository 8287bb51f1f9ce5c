// The CSV of raw codes that `ahrs calibrate` reads.
#include "ahrs/cal/code_csv.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace ahrs::cal {
namespace {

host::Expected<std::vector<RawSample>> read(const std::string& text) {
  std::istringstream in(text);
  return read_code_csv(in, "codes.csv");
}

TEST(CodeCsv, NamedColumnsAnyOrderDecimalAndHex) {
  auto r = read(
      "# comment\n\n"
      "t,m_z,m_y,m_x,g_z,g_y,g_x,a_z,a_y,a_x,counter\n"
      "0.0,9,8,7,6,5,4,3,2,1,0\n"
      "0.01, 0x9101 ,0x7F50,0x6E48,0x791B,0x298A,0x778F,0x748C,0x9298,0x7C9B,1\r\n");
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0].codes, (std::array<std::uint16_t, 9>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  // The paper's frame codes in its order.
  EXPECT_EQ((*r)[1].codes, (std::array<std::uint16_t, 9>{0x7C9B, 0x9298, 0x748C, 0x778F, 0x298A,
                                                         0x791B, 0x6E48, 0x7F50, 0x9101}));
}

TEST(CodeCsv, ChannelNumberColumns) {
  auto r = read("c0,c1,c2,c3,c4,c5,c6,c7,c8\n65535,0,1,2,3,4,5,6,7\n");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ((*r)[0].codes[0], 65535);
  auto s = read("ax,ay,az,gx,gy,gz,mx,my,mz\n1,2,3,4,5,6,7,8,9\n");
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ((*s)[0].codes[8], 9);
}

TEST(CodeCsv, ErrorsNameLineAndColumn) {
  struct Case {
    const char* text;
    const char* expect;
  } cases[] = {
      {"a_x,a_y,a_z,g_x,g_y,g_z,m_x,m_y\n", "codes.csv:1: header has no column m_z"},
      {"c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8,65536\n",
       "codes.csv:2: c8: expected a code 0..65535 or 0x0000..0xFFFF, got '65536'"},
      {"c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8,9\n1,2,3,4,x5,6,7,8,9\n",
       "codes.csv:3: c4: expected a code"},
      {"c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8\n", "codes.csv:2: 8 fields, the header has 9"},
      {"c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8,0x1G\n", "codes.csv:2: c8: expected a code"},
      {"c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8,-1\n", "codes.csv:2: c8: expected a code"},
      {"c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8,\n", "codes.csv:2: c8: expected a code"},
      {"# only a comment\n", "codes.csv: no header line"},
  };
  for (const auto& c : cases) {
    auto r = read(c.text);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.message().rfind(c.expect, 0), 0u) << r.error();
  }
}

}  // namespace
}  // namespace ahrs::cal

#include "ahrs/gpadc.hpp"

namespace ahrs::cal {
namespace {

TEST(GpadcCapture, DecodesFramesSkipsGarbage) {
  std::string text = "noise$GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N";
  RawSample s;
  s.codes = {1, 2, 3, 4, 5, 6, 7, 8, 65535};
  std::array<char, ahrs::kMaxFrameLength> buf{};
  const std::size_t n = ahrs::encode_frame(s, ahrs::FrameForm::kChecked, 7, buf);
  ASSERT_GT(n, 0u);
  text += std::string(buf.data(), n);
  text += "$GPADC,0x7C9B,0xZZ98\r\n";  // rejected
  text += std::string(buf.data(), n);
  std::istringstream in(text);
  std::uint64_t rejected = 0;
  auto r = read_gpadc_capture(in, "cap", &rejected);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[0].codes[0], 0x7C9B);
  EXPECT_EQ((*r)[1], s);
  EXPECT_EQ((*r)[2], s);
  EXPECT_EQ(rejected, 1u);
  std::istringstream empty("hello\n");
  auto e = read_gpadc_capture(empty, "cap");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.message().rfind("cap: no $GPADC frame found", 0), 0u);
}

}  // namespace
}  // namespace ahrs::cal
