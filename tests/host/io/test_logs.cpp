// Raw log and candump log formats: exact text, round trips, malformed input.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ahrs/io/candump_log.hpp"
#include "ahrs/io/raw_log.hpp"
#include "ahrs/io/source.hpp"

namespace ahrs::io {
namespace {

TEST(RawLog, EscapesEveryByteValueAndRoundTrips) {
  std::vector<char> all;
  for (int b = 0; b < 256; ++b) all.push_back(static_cast<char>(b));
  std::string esc;
  escape_bytes(all, esc);
  // No literal space or control byte survives escaping.
  for (char c : esc) {
    const auto u = static_cast<unsigned char>(c);
    EXPECT_TRUE(u > 0x20 && u < 0x7F) << "byte " << static_cast<int>(u);
  }
  std::vector<char> back;
  ASSERT_TRUE(unescape_bytes(esc, back));
  EXPECT_EQ(back, all);
}

TEST(RawLog, LineFormatOfAFrame) {
  const std::string frame = "$GPADC,0x7C9B,N*4E\r\n";
  std::string esc;
  escape_bytes(std::span<const char>(frame.data(), frame.size()), esc);
  EXPECT_EQ(esc, "$GPADC,0x7C9B,N*4E\\r\\n");
  std::string t;
  append_time_us(1699999999123456, t);
  EXPECT_EQ(t, "1699999999.123456");
  t.clear();
  append_time_us(5, t);
  EXPECT_EQ(t, "0.000005");
  RawLogLine line;
  ASSERT_TRUE(parse_raw_log_line("1699999999.123456 $GPADC\\x20\\\\\\t", line));
  EXPECT_EQ(line.t_us, 1699999999123456);
  EXPECT_EQ(std::string(line.bytes.begin(), line.bytes.end()), "$GPADC \\\t");
}

TEST(RawLog, MalformedLinesAreRefused) {
  RawLogLine line;
  EXPECT_FALSE(parse_raw_log_line("", line));
  EXPECT_FALSE(parse_raw_log_line("1699999999.123456", line));  // no separator
  EXPECT_FALSE(parse_raw_log_line("abc $GPADC", line));         // bad time
  EXPECT_FALSE(parse_raw_log_line("1.1234567 $GPADC", line));   // 7 decimals
  EXPECT_FALSE(parse_raw_log_line("1.5 \\q", line));            // unknown escape
  EXPECT_FALSE(parse_raw_log_line("1.5 \\x4", line));           // truncated escape
  EXPECT_FALSE(parse_raw_log_line("1.5 \\xZZ", line));          // bad hex
  EXPECT_FALSE(parse_raw_log_line("1.5 a b", line));            // literal space in data
  std::int64_t t = 0;
  ASSERT_TRUE(parse_time_us("12.5", t));
  EXPECT_EQ(t, 12500000);
}

TEST(CandumpLog, FormatsLikeCandumpAndParsesBack) {
  hal::CanFrame f;
  f.id = 0x100;
  f.dlc = 8;
  const unsigned char d[8] = {0x2A, 0x00, 0x9B, 0x7C, 0x98, 0x92, 0x8C, 0x74};
  for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::byte>(d[i]);
  std::string line;
  format_candump_line(1699999999123456, "vcan0", f, false, line);
  EXPECT_EQ(line, "(1699999999.123456) vcan0 100#2A009B7C98928C74\n");

  CandumpRecord r;
  ASSERT_EQ(parse_candump_line(line.substr(0, line.size() - 1), r), CandumpParse::kOk);
  EXPECT_EQ(r.t_us, 1699999999123456);
  EXPECT_EQ(r.interface, "vcan0");
  EXPECT_EQ(r.frame, f);
  EXPECT_FALSE(r.error_frame);

  // Seconds are zero-padded to ten digits as candump writes them.
  line.clear();
  format_candump_line(1500000, "can0", f, false, line);
  EXPECT_EQ(line.substr(0, 20), "(0000000001.500000) ");
}

TEST(CandumpLog, ExtendedRemoteErrorAndFdLines) {
  CandumpRecord r;
  ASSERT_EQ(parse_candump_line("(1.000001) can0 12345678#11", r), CandumpParse::kOk);
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x12345678u);
  EXPECT_EQ(r.frame.dlc, 1);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 123#R", r), CandumpParse::kOk);
  EXPECT_TRUE(r.frame.remote);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 20000004#0004000000000000", r), CandumpParse::kOk);
  EXPECT_TRUE(r.error_frame);
  EXPECT_EQ(r.frame.id, 0x4u);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 123##1112233", r), CandumpParse::kFd);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 123#1", r), CandumpParse::kMalformed);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 800#11", r), CandumpParse::kMalformed);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 1234#11", r), CandumpParse::kMalformed);
  ASSERT_EQ(parse_candump_line("(1.000001) can0 123#112233445566778899", r),
            CandumpParse::kMalformed);
  ASSERT_EQ(parse_candump_line("1.000001 can0 123#11", r), CandumpParse::kMalformed);

  hal::CanFrame e;
  e.id = 0x4;
  e.dlc = 8;
  std::string line;
  format_candump_line(1000001, "can0", e, true, line);
  EXPECT_EQ(line, "(0000000001.000001) can0 20000004#0000000000000000\n");
}

// Found by fuzz_candump_log (crash input tests/fuzz/corpus/fuzz_candump_log/remote_dlc): candump
// writes a remote frame's DLC after the R ("123#R5", can-utils lib.h), the parser read it, the
// writer dropped it, so a recorded remote frame came back with dlc 0.
TEST(CandumpLog, RemoteFrameKeepsItsDlcBothWays) {
  CandumpRecord r;
  ASSERT_EQ(parse_candump_line("(1.000001) can0 123#R5", r), CandumpParse::kOk);
  EXPECT_TRUE(r.frame.remote);
  EXPECT_EQ(r.frame.dlc, 5);
  std::string line;
  format_candump_line(r.t_us, r.interface, r.frame, r.error_frame, line);
  EXPECT_EQ(line, "(0000000001.000001) can0 123#R5\n");
  CandumpRecord back;
  ASSERT_EQ(parse_candump_line(std::string_view(line).substr(0, line.size() - 1), back),
            CandumpParse::kOk);
  EXPECT_EQ(back.frame, r.frame);

  hal::CanFrame zero;  // dlc 0: a bare R, as candump writes it
  zero.id = 0x12345678;
  zero.extended = true;
  zero.remote = true;
  line.clear();
  format_candump_line(2000000, "vcan0", zero, false, line);
  EXPECT_EQ(line, "(0000000002.000000) vcan0 12345678#R\n");
}

// A handler that keeps everything it is given.
struct Collect final : ChunkHandler {
  std::vector<std::pair<std::int64_t, std::string>> bytes;
  std::vector<CandumpRecord> frames;
  int link_down = 0;
  void on_bytes(std::int64_t t, std::span<const char> b) override {
    bytes.emplace_back(t, std::string(b.begin(), b.end()));
  }
  void on_can(std::int64_t t, const hal::CanFrame& f, bool err, std::string_view i) override {
    frames.push_back({t, std::string(i), f, err});
  }
  void on_link(bool up, std::int64_t, std::string_view) override { link_down += up ? 0 : 1; }
};

std::string temp_path(const char* name) { return std::string(::testing::TempDir()) + "/" + name; }

TEST(LogSource, RawLogWrittenIsReadBackChunkByChunkWithBadLinesCounted) {
  const std::string path = temp_path("raw_roundtrip.log");
  {
    RawLogWriter w;
    ASSERT_TRUE(w.open(path, "source=test").ok());
    ASSERT_TRUE(w.write(1000001, std::string_view("$GPADC,1\r\n")).ok());
    ASSERT_TRUE(w.write_link_down(1500000, "gone\nfor a while").ok());
    ASSERT_TRUE(w.write(2000002, std::string_view("\x00\xff  x", 5)).ok());
  }
  {
    std::ofstream app(path, std::ios::app);
    app << "not a line\n"
        << "3.000003 $TAIL";  // a malformed line, then a last line cut short
  }
  auto opened = open_log_source(path, {});
  ASSERT_TRUE(opened.ok()) << opened.error();
  auto& src = *opened;
  EXPECT_EQ(src->kind(), SourceKind::kRawLog);
  Collect c;
  while (src->poll(c, 10).ok()) {
  }
  ASSERT_EQ(c.bytes.size(), 3u);
  EXPECT_EQ(c.bytes[0].first, 1000001);
  EXPECT_EQ(c.bytes[0].second, "$GPADC,1\r\n");
  EXPECT_EQ(c.bytes[1].second, std::string("\x00\xff  x", 5));
  EXPECT_EQ(c.bytes[2].first, 3000003);
  EXPECT_EQ(c.bytes[2].second, "$TAIL");
  EXPECT_EQ(c.link_down, 1);
  EXPECT_EQ(src->link().log_malformed, 1u);
  EXPECT_EQ(src->link().log_first_bad_line, 5u);
}

TEST(LogSource, DetectsCandumpAndPlainBytes) {
  const std::string can_path = temp_path("detect.candump");
  {
    std::ofstream f(can_path);
    f << "(1699999999.000001) vcan0 100#2A009B7C98928C74\n"
      << "(1699999999.000002) vcan1 101#2A008F778A291B79\n"
      << "(1699999999.000003) vcan0 101##0112233\n";
  }
  LogOptions only0;
  only0.candump_interface = "vcan0";
  auto opened = open_log_source(can_path, only0);
  ASSERT_TRUE(opened.ok()) << opened.error();
  auto& src = *opened;
  EXPECT_EQ(src->kind(), SourceKind::kCandumpLog);
  Collect c;
  while (src->poll(c, 10).ok()) {
  }
  ASSERT_EQ(c.frames.size(), 1u);  // the vcan1 frame filtered out, the FD line skipped
  EXPECT_EQ(c.frames[0].frame.id, 0x100u);
  EXPECT_EQ(src->link().log_fd_frames, 1u);

  const std::string bin = temp_path("detect.bin");
  {
    std::ofstream f(bin, std::ios::binary);
    f << "$GPADC,garbage\r\n\x01\x02";
  }
  auto plain_opened = open_log_source(bin, {});
  ASSERT_TRUE(plain_opened.ok());
  auto& plain = *plain_opened;
  EXPECT_EQ(plain->kind(), SourceKind::kPlainBytes);
  Collect p;
  while (plain->poll(p, 10).ok()) {
  }
  ASSERT_EQ(p.bytes.size(), 1u);
  EXPECT_EQ(p.bytes[0].second, "$GPADC,garbage\r\n\x01\x02");

  auto missing = open_log_source(temp_path("does-not-exist.log"), {});
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("does-not-exist.log"), std::string::npos) << missing.error();
}

}  // namespace
}  // namespace ahrs::io
