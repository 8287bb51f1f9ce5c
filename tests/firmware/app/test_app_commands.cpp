// The app's command channel on the fakes: commands pushed into the memory UART's receiver, the
// replies read from its transmitter, among the sample frames. Every rejected class is counted
// exactly; a record is written in chunks, checked whole before the erase, and read back.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ahrs/calibration_record.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/checksum.hpp"
#include "ahrs/command.hpp"
#include "app_fixture.hpp"

namespace ahrs {
namespace {

using test::FakeBoard;

std::string sentence(std::string_view body) {
  const std::uint8_t x = nmea_checksum(body);
  return "$" + std::string(body) + "*" + hex_digit(x >> 4U) + hex_digit(x) + "\r\n";
}

std::string encoded(const Command& c) {
  std::array<char, kMaxSentenceLength> buf{};
  return {buf.data(), encode_command(c, buf)};
}

/// A started app on fakes with its UART receiver wired.
struct CommandBoard {
  FakeBoard b;
  fw::App app;
  std::size_t seen = 0;  ///< of written_text(), already searched for replies

  explicit CommandBoard(fw::AppConfig cfg = {})
      : app(fw::AppHal{b.spi, b.clock, b.timer, b.watchdog, b.flash, &b.uart, nullptr, &b.uart},
            cfg) {
    EXPECT_TRUE(app.start().ok());
  }
  /// Sends `text`, runs 20 ms, returns the $GPRSP lines that came out (without CR LF).
  std::vector<std::string> send(const std::string& text) {
    b.uart.push_rx(std::as_bytes(std::span(text.data(), text.size())));
    b.clock.advance_us(20'000, [&] { app.poll(); });
    app.poll();
    const std::string all = b.uart.written_text();
    std::vector<std::string> replies;
    // Paper frames have no line end: a reply may follow one on the same line.
    for (std::size_t at = all.find("$GPRSP", seen); at != std::string::npos;
         at = all.find("$GPRSP", at + 1)) {
      replies.push_back(all.substr(at, all.find("\r\n", at) - at));
    }
    seen = all.size();
    return replies;
  }
  std::string one(const std::string& text) {
    const std::vector<std::string> r = send(text);
    EXPECT_EQ(r.size(), 1U) << text;
    return r.empty() ? "" : r.front();
  }
  ReplyView reply(const std::string& text, std::string& keep) {
    keep = one(text);
    return parse_reply(keep);
  }
};

std::array<std::byte, kRecordSize> record_of(const Calibration& c) {
  std::array<std::byte, kRecordSize> r{};
  EXPECT_TRUE(serialize(c, r).ok());
  return r;
}

Calibration some_calibration() {
  CalibrationInput in;
  in.accel_max = {40000, 40100, 40200};
  in.accel_min = {24000, 24100, 24200};
  in.mag_max = {36000, 36100, 36200};
  in.mag_min = {30000, 30100, 30200};
  in.gyro_sensitivity_nv_per_dps = {670000, 670000, 670000};
  in.gyro_null_q15 = std::array<std::int32_t, 3>{32768 << 15, 32000 << 15, 33000 << 15};
  return *compute_calibration(in);
}

/// The WBEGIN, WDATA... and WEND sentences of a record, seq from `seq`.
std::vector<std::string> write_sentences(std::span<const std::byte> rec, std::uint16_t seq) {
  std::vector<std::string> out;
  out.push_back(encoded({.seq = seq++,
                         .verb = CommandVerb::kWriteBegin,
                         .value = static_cast<std::uint32_t>(rec.size()),
                         .crc = crc32(rec)}));
  for (std::size_t off = 0; off < rec.size(); off += kRecordChunkBytes) {
    Command c{
        .seq = seq++, .verb = CommandVerb::kWriteData, .value = static_cast<std::uint32_t>(off)};
    c.data_len = static_cast<std::uint8_t>(std::min(kRecordChunkBytes, rec.size() - off));
    std::copy_n(rec.begin() + static_cast<std::ptrdiff_t>(off), c.data_len, c.data.begin());
    c.crc = crc32(std::span<const std::byte>(c.data.data(), c.data_len));
    out.push_back(encoded(c));
  }
  out.push_back(encoded({.seq = seq, .verb = CommandVerb::kWriteEnd}));
  return out;
}

TEST(AppCommands, InfoNamesFirmwareBuildUidAndRecordState) {
  fw::AppConfig cfg;
  cfg.build_id = 0x1234ABCD;
  cfg.uid = {0x00112233, 0x44556677, 0x8899AABB};
  CommandBoard cb(cfg);
  EXPECT_EQ(cb.one(sentence("GPCMD,1,INFO")),
            "$GPRSP,1,INFO,OK,0.3,1234ABCD,00112233445566778899AABB,0*4C");
}

TEST(AppCommands, RateFormAndOutputsChangeWhatTheBoardSends) {
  CommandBoard cb;
  std::string keep;
  ReplyView r = cb.reply(sentence("GPCMD,1,RATE,200"), keep);
  ASSERT_TRUE(r.valid && r.ok) << keep;
  EXPECT_EQ(cb.b.timer.rate_hz(), 200U);
  EXPECT_EQ(cb.app.config().sample_rate_hz, 200U);
  EXPECT_EQ(cb.app.board_status().sample_rate_hz, 200U);

  r = cb.reply(sentence("GPCMD,2,FORM,PAPER"), keep);
  ASSERT_TRUE(r.ok) << keep;
  EXPECT_EQ(cb.app.config().uart_form, fw::UartForm::kPaper);

  r = cb.reply(sentence("GPCMD,3,UART,OFF"), keep);
  ASSERT_TRUE(r.ok) << keep;
  const std::uint32_t sent = cb.app.counters().uart_frames_sent;
  const std::size_t text_before = cb.b.uart.written_text().size();
  cb.b.clock.advance_us(1'500'000, [&] { cb.app.poll(); });
  EXPECT_EQ(cb.app.counters().uart_frames_sent, sent);      // no frames
  EXPECT_EQ(cb.b.uart.written_text().size(), text_before);  // and no status sentence
  EXPECT_GE(cb.app.counters().samples, 300U);               // while it goes on sampling
  r = cb.reply(sentence("GPCMD,4,STATUS"), keep);           // replies still go out
  ASSERT_TRUE(r.ok) << keep;
  EXPECT_EQ(keep.substr(0, 45), "$GPRSP,4,STATUS,OK,200,PAPER,OFF,ON,0,3,0,0,0");
  // CAN,ON on a board without CAN: refused.
  r = cb.reply(sentence("GPCMD,5,CAN,ON"), keep);
  EXPECT_EQ(r.error, CommandError::kState);
}

TEST(AppCommands, EveryRejectedClassGetsItsReplyAndItsCounter) {
  CommandBoard cb;
  std::string keep;
  const auto err = [&](const std::string& text) { return cb.reply(text, keep).error; };
  EXPECT_EQ(err(sentence("GPCMD,10,STATUS")), CommandError::kNone);     // accepted 1
  EXPECT_EQ(err("$GPCMD,11,STATUS*00\r\n"), CommandError::kMalformed);  // checksum
  EXPECT_EQ(err(sentence("GPCMD,11,FLY")), CommandError::kMalformed);   // verb
  EXPECT_EQ(err("garbage\r\n"), CommandError::kMalformed);              // not a sentence
  EXPECT_EQ(err(std::string(300, 'A') + "\r\n"), CommandError::kOversized);
  EXPECT_EQ(keep.substr(0, 22), "$GPRSP,-,?,ERR,length*");
  EXPECT_EQ(err(sentence("GPCMD,10,STATUS")), CommandError::kReplayed);
  EXPECT_EQ(err(sentence("GPCMD,9,STATUS")), CommandError::kOutOfOrder);
  EXPECT_EQ(err(sentence("GPCMD,11,RATE,5")), CommandError::kRange);     // refused 1
  EXPECT_EQ(err(sentence("GPCMD,11,WEND")), CommandError::kState);       // refused 2
  EXPECT_EQ(err(sentence("GPCMD,12,READ,0")), CommandError::kNoRecord);  // refused 3
  const fw::CommandCounters c = cb.app.counters().commands;
  EXPECT_EQ(c, (fw::CommandCounters{.accepted = 1,
                                    .malformed = 3,
                                    .oversized = 1,
                                    .out_of_order = 1,
                                    .replayed = 1,
                                    .refused = 3}));
  // The board went on sampling meanwhile: nothing lost.
  EXPECT_EQ(cb.app.counters().uart_frames_dropped, 0U);
  EXPECT_EQ(cb.app.counters().sample_overruns, 0U);
}

TEST(AppCommands, ARecordWrittenInChunksIsStoredAndReadsBackByteForByte) {
  CommandBoard cb;
  const auto rec = record_of(some_calibration());
  std::string keep;
  for (const std::string& s : write_sentences(rec, 1)) {
    const ReplyView r = cb.reply(s, keep);
    ASSERT_TRUE(r.valid && r.ok) << s << " -> " << keep;
  }
  EXPECT_EQ(cb.app.calibration_state(), CalibrationState::kValid);
  EXPECT_EQ(cb.app.calibration().calibration(), some_calibration());
  EXPECT_EQ(cb.b.flash.erases(), 1U);
  std::vector<std::byte> back;
  for (std::uint32_t off = 0; off < kRecordSize; off += kRecordChunkBytes) {
    const ReplyView r = cb.reply(encoded({.seq = static_cast<std::uint16_t>(100 + off),
                                          .verb = CommandVerb::kRead,
                                          .value = off}),
                                 keep);
    ASSERT_TRUE(r.ok && r.field_count == 3) << keep;
    std::array<std::byte, kRecordChunkBytes> chunk{};
    std::size_t n = 0;
    ASSERT_TRUE(parse_hex_bytes(r.fields[1], chunk, n));
    back.insert(back.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
  }
  EXPECT_EQ(back, std::vector<std::byte>(rec.begin(), rec.end()));
}

TEST(AppCommands, ABadChunkOrABadWholeRecordNeverReachesTheFlash) {
  CommandBoard cb;
  auto rec = record_of(some_calibration());
  std::string keep;
  std::vector<std::string> s = write_sentences(rec, 1);
  // A chunk whose CRC does not match its bytes, then one out of order: refused, counted.
  Command bad{.seq = 50, .verb = CommandVerb::kWriteData, .value = 0, .crc = 1, .data_len = 4};
  ASSERT_EQ(cb.reply(s[0], keep).error, CommandError::kNone);
  EXPECT_EQ(cb.reply(encoded(bad), keep).error, CommandError::kCrc);
  bad.seq = 51;
  bad.value = 16;
  bad.crc = crc32(std::span<const std::byte>(bad.data.data(), 4));
  EXPECT_EQ(cb.reply(encoded(bad), keep).error, CommandError::kOutOfOrder);
  // The whole record with one byte changed after the CRC in WBEGIN was taken.
  const std::uint32_t good_crc = crc32(std::span<const std::byte>(rec));
  rec[20] ^= std::byte{1};
  s = write_sentences(rec, 60);
  s[0] =
      encoded({.seq = 60, .verb = CommandVerb::kWriteBegin, .value = kRecordSize, .crc = good_crc});
  for (std::size_t i = 0; i + 1 < s.size(); ++i) ASSERT_TRUE(cb.reply(s[i], keep).ok) << keep;
  EXPECT_EQ(cb.reply(s.back(), keep).error, CommandError::kCrc);
  // A record whose own CRC is wrong (the transfer CRC matches it): the record check.
  auto broken = record_of(some_calibration());
  broken[104] ^= std::byte{0xFF};
  s = write_sentences(broken, 80);
  for (std::size_t i = 0; i + 1 < s.size(); ++i) ASSERT_TRUE(cb.reply(s[i], keep).ok) << keep;
  EXPECT_EQ(cb.reply(s.back(), keep).error, CommandError::kRecord);
  EXPECT_EQ(cb.app.calibration_state(), CalibrationState::kMissing);
  EXPECT_EQ(cb.b.flash.erases(), 0U);
  const fw::CommandCounters c = cb.app.counters().commands;
  EXPECT_EQ(c.out_of_order, 1U);
  EXPECT_EQ(c.refused, 3U);
}

TEST(AppCommands, AFailingEraseIsReportedAsAFlashError) {
  CommandBoard cb;
  cb.b.flash.fail_erase(StatusCode::kDeadlineExceeded);
  std::string keep;
  const std::vector<std::string> s = write_sentences(record_of(some_calibration()), 1);
  for (std::size_t i = 0; i + 1 < s.size(); ++i) ASSERT_TRUE(cb.reply(s[i], keep).ok);
  EXPECT_EQ(cb.reply(s.back(), keep).error, CommandError::kFlash);
}

TEST(AppCommands, RebootIsAnsweredThenRequested) {
  CommandBoard cb;
  EXPECT_FALSE(cb.app.reboot_requested());
  std::string keep;
  EXPECT_TRUE(cb.reply(sentence("GPCMD,1,REBOOT"), keep).ok);
  EXPECT_TRUE(cb.app.reboot_requested());
}

TEST(AppCommands, AReplyWaitsForRoomAndTheReceiverWaitsWithIt) {
  CommandBoard cb;
  cb.b.uart.set_capacity(0);  // the TX queue is full
  const std::string two = sentence("GPCMD,1,STATUS") + sentence("GPCMD,2,STATUS");
  cb.b.uart.push_rx(std::as_bytes(std::span(two.data(), two.size())));
  for (int i = 0; i < 5; ++i) cb.app.poll();
  cb.b.uart.set_capacity(1 << 20);
  cb.b.uart.drain();
  for (int i = 0; i < 5; ++i) cb.app.poll();
  const std::string out = cb.b.uart.written_text();
  EXPECT_NE(out.find("$GPRSP,1,STATUS,OK"), std::string::npos);
  EXPECT_NE(out.find("$GPRSP,2,STATUS,OK"), std::string::npos);
  EXPECT_EQ(cb.app.counters().commands.replies_dropped, 0U);
}

}  // namespace
}  // namespace ahrs

namespace ahrs {
namespace {

/// A started app with CAN (the queue CAN of the fakes, 3 TX places like the mailboxes).
struct CanCommandBoard {
  FakeBoard b;
  fw::App app;
  CanLayout layout{0x100};
  std::uint8_t counter = 0;

  CanCommandBoard() : app(b.hal(true, true), config()) {
    b.can.set_capacity(3);
    EXPECT_TRUE(app.start().ok());
  }
  static fw::AppConfig config() {
    fw::AppConfig c;
    c.can_enabled = true;
    return c;
  }
  void push(const CanSegment& s) {
    hal::CanFrame f{};
    f.id = layout.command_request_id();
    f.dlc = s.dlc;
    for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::byte>(s.data[i]);
    b.can.push_rx(f);
  }
  std::vector<CanSegment> segs(const std::string& s) {
    std::array<CanSegment, kMaxCanSegments> seg{};
    const std::size_t n = segment_sentence(s, ++counter, seg);
    return {seg.begin(), seg.begin() + static_cast<std::ptrdiff_t>(n)};
  }
  /// Polls for 50 ms, draining the TX queue as the bus would; the reply sentences (without CR
  /// LF) put together from the response frames.
  std::vector<std::string> run() {
    std::vector<std::string> replies;
    CanSentenceAssembler as;
    for (int i = 0; i < 50; ++i) {
      b.clock.advance_us(1000, [&] { app.poll(); });
      app.poll();
      for (const hal::CanFrame& f : b.can.drain()) {
        if (f.id != layout.command_response_id()) continue;
        const ahrs::CanFrame p = hal::to_proto(f);
        if (as.push(p.dlc, std::span<const std::uint8_t, 8>(p.data)).complete) {
          replies.emplace_back(as.line());
        }
      }
    }
    return replies;
  }
  std::vector<std::string> send(const std::string& s) {
    for (const CanSegment& f : segs(s)) push(f);
    return run();
  }
};

TEST(AppCanCommands, ACommandInFramesGetsItsReplyInFramesAmongTheSampleFrames) {
  CanCommandBoard cb;
  const std::vector<std::string> r = cb.send(sentence("GPCMD,1,INFO"));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].substr(0, 22), "$GPRSP,1,INFO,OK,0.3,0");      // 10 frames through a 3-frame queue
  EXPECT_GE(cb.app.counters().can_frames_sent, 10U + 4U * 3U);  // and the sample sets of 50 ms
  EXPECT_EQ(cb.app.counters().can_sets_dropped, 0U);
  const std::vector<std::string> s = cb.send(sentence("GPCMD,2,RATE,250"));
  ASSERT_EQ(s.size(), 1U);
  EXPECT_EQ(s[0], "$GPRSP,2,RATE,OK,250*45");
  EXPECT_EQ(cb.b.timer.rate_hz(), 250U);
}

TEST(AppCanCommands, ARecordWrittenOverCanReadsBack) {
  CanCommandBoard cb;
  const auto rec = record_of(some_calibration());
  for (const std::string& s : write_sentences(rec, 1)) {
    const std::vector<std::string> r = cb.send(s);
    ASSERT_EQ(r.size(), 1U) << s;
    ASSERT_TRUE(parse_reply(r[0]).ok) << r[0];
  }
  EXPECT_EQ(cb.app.calibration().calibration(), some_calibration());
  const std::vector<std::string> r =
      cb.send(encoded({.seq = 20, .verb = CommandVerb::kRead, .value = 96}));
  ASSERT_EQ(r.size(), 1U);
  const ReplyView v = parse_reply(r[0]);
  ASSERT_TRUE(v.ok && v.field_count == 3);
  std::array<std::byte, kRecordChunkBytes> chunk{};
  std::size_t n = 0;
  ASSERT_TRUE(parse_hex_bytes(v.fields[1], chunk, n));
  ASSERT_EQ(n, 12U);
  EXPECT_TRUE(std::equal(chunk.begin(), chunk.begin() + 12, rec.begin() + 96));
}

TEST(AppCanCommands, LostReorderedAndReplayedFramesAreRefusedAndCounted) {
  CanCommandBoard cb;
  ASSERT_EQ(cb.send(sentence("GPCMD,1,STATUS")).size(), 1U);  // accepted 1
  std::vector<CanSegment> f = cb.segs(sentence("GPCMD,2,STATUS"));
  cb.push(f[0]);
  cb.push(f[2]);  // f[1] lost: out of order
  std::vector<std::string> r = cb.run();
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(parse_reply(r[0]).error, CommandError::kOutOfOrder);
  // The whole sentence again with the seq already used: a replay.
  r = cb.send(sentence("GPCMD,1,STATUS"));
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(parse_reply(r[0]).error, CommandError::kReplayed);
  // A foreign frame on another ID is counted apart and answered by nothing.
  hal::CanFrame other{};
  other.id = 0x123;
  other.dlc = 8;
  cb.b.can.push_rx(other);
  EXPECT_TRUE(cb.run().empty());
  const fw::AppCounters c = cb.app.counters();
  EXPECT_EQ(c.commands, (fw::CommandCounters{.accepted = 1, .out_of_order = 1, .replayed = 1}));
  EXPECT_EQ(c.can_rx_foreign, 1U);
}

}  // namespace
}  // namespace ahrs
