// The app with fake time: exact sample counts, whole-frame drops when TX is full, status
// messages, CAN sets, SPI faults, watchdog cadence.
#include <gtest/gtest.h>

#include "ahrs/can_layout.hpp"
#include "app_fixture.hpp"

namespace ahrs {
namespace {

using test::decode;
using test::FakeBoard;

class AppRate : public ::testing::TestWithParam<std::uint32_t> {};

TEST_P(AppRate, ExactSampleCountForTimeAndRate) {
  const std::uint32_t rate = GetParam();
  FakeBoard b;
  fw::AppConfig cfg;
  cfg.sample_rate_hz = rate;
  fw::App app(b.hal(), cfg);
  ASSERT_TRUE(app.start().ok());
  // N periods and a half: exactly N ticks (N = floor(2.5 s * rate)).
  const std::uint32_t expected = rate * 5 / 2;
  const std::uint64_t dt = std::uint64_t{expected} * 1'000'000 / rate + 500'000 / rate;
  b.clock.advance_us(dt, [&] { app.poll(); });
  const fw::AppCounters c = app.counters();
  EXPECT_EQ(c.ticks, expected);
  EXPECT_EQ(c.samples, expected);
  EXPECT_EQ(c.uart_frames_sent, expected);
  EXPECT_EQ(c.uart_frames_dropped, 0u);
  EXPECT_EQ(c.sample_overruns, 0u);

  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.frames.size(), expected);
  EXPECT_EQ(d.counters.rejected_total(), 0u);
  for (std::size_t i = 0; i < d.frames.size(); ++i) {
    ASSERT_TRUE(d.frames[i].has_counter);
    EXPECT_EQ(d.frames[i].counter, static_cast<std::uint16_t>(i));
  }
  for (std::size_t ch = 0; ch < kChannelCount; ++ch)
    EXPECT_EQ(d.frames.back().sample.codes[ch], b.expected_code(ch)) << "channel " << ch;
  EXPECT_EQ(d.status.size(), 2u);  // at 1 s and 2 s
}

INSTANTIATE_TEST_SUITE_P(Rates, AppRate, ::testing::Values(1u, 100u, 250u, 1000u));

TEST(App, RejectsRatesOutOfRange) {
  for (std::uint32_t r : {0u, 1001u}) {
    FakeBoard b;
    fw::AppConfig cfg;
    cfg.sample_rate_hz = r;
    fw::App app(b.hal(), cfg);
    EXPECT_EQ(app.start(), Status(StatusCode::kInvalidArgument)) << r;
    EXPECT_FALSE(b.timer.running());
  }
}

TEST(App, PaperFormIsTheBareFrame) {
  FakeBoard b;
  fw::AppConfig cfg;
  cfg.uart_form = fw::UartForm::kPaper;
  cfg.uart_status = false;
  fw::App app(b.hal(), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(30'000, [&] { app.poll(); });
  const std::string text = b.uart.written_text();
  ASSERT_EQ(text.size(), 3 * ahrs::kPaperFrameLength);
  EXPECT_EQ(text.substr(0, 7), "$GPADC,");
  EXPECT_EQ(text[ahrs::kPaperFrameLength - 1], 'N');
  const test::Decoded d = decode(text);
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_FALSE(d.frames[0].has_counter);
}

TEST(App, FullTxDropsWholeFramesAndCountsThem) {
  FakeBoard b;
  b.uart.set_capacity(3 * ahrs::kCheckedFrameLength + 10);
  fw::AppConfig cfg;
  cfg.uart_status = false;
  fw::App app(b.hal(), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(100'000, [&] { app.poll(); });  // 10 samples, room for 3 frames
  fw::AppCounters c = app.counters();
  EXPECT_EQ(c.samples, 10u);
  EXPECT_EQ(c.uart_frames_sent, 3u);
  EXPECT_EQ(c.uart_frames_dropped, 7u);
  EXPECT_EQ(b.uart.queued(), 3 * ahrs::kCheckedFrameLength);  // no torn partial frame

  // The line drains; sending resumes with the counter showing the gap.
  (void)b.uart.drain();
  b.clock.advance_us(20'000, [&] { app.poll(); });
  const test::Decoded d = decode(b.uart.written_text());
  EXPECT_EQ(d.counters.rejected_total(), 0u);
  ASSERT_EQ(d.frames.size(), 5u);
  EXPECT_EQ(d.frames[2].counter, 2);
  EXPECT_EQ(d.frames[3].counter, 10);
  EXPECT_EQ(app.board_status().uart_frames_dropped, 7u);
}

TEST(App, SamplingNeverWaitsForPoll) {
  FakeBoard b;
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(400'000);  // 40 ticks, main loop never ran
  fw::AppCounters c = app.counters();
  EXPECT_EQ(c.samples, 40u);
  EXPECT_EQ(c.sample_overruns, 40u - fw::App::kSampleQueueDepth);
  EXPECT_EQ(app.poll(), fw::App::kSampleQueueDepth);
}

TEST(App, StatusEverySecondWithCounters) {
  FakeBoard b;
  b.clock.set_source(hal::ClockSource::kInternalFallback);
  fw::AppConfig cfg;
  cfg.watchdog_resets = 3;
  fw::App app(b.hal(), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(3'500'000, [&] { app.poll(); });
  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.status.size(), 3u);
  EXPECT_EQ(app.counters().status_sent, 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const ahrs::BoardStatus& s = d.status[i];
    EXPECT_EQ(s.uptime_s, i + 1);
    EXPECT_EQ(s.samples, 100 * (i + 1));
    EXPECT_EQ(s.sample_rate_hz, 100);
    EXPECT_EQ(s.watchdog_resets, 3);
    EXPECT_TRUE(s.clock_fallback);
    EXPECT_EQ(s.calibration_state, ahrs::CalibrationState::kMissing);
    EXPECT_EQ(s.spi_faults, 0u);
    EXPECT_EQ(s.firmware_version,
              ahrs::make_firmware_version(fw::kFirmwareVersionMajor, fw::kFirmwareVersionMinor));
  }
}

TEST(App, SpiFaultsAreCountedAndSkipFrames) {
  FakeBoard b;
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(50'000, [&] { app.poll(); });
  b.adc1.set_miso_fault(sim::MisoFault::kStuckHigh);
  b.clock.advance_us(30'000, [&] { app.poll(); });
  b.adc1.set_miso_fault(sim::MisoFault::kNone);
  b.clock.advance_us(20'000, [&] { app.poll(); });
  const fw::AppCounters c = app.counters();
  EXPECT_EQ(c.ticks, 10u);
  EXPECT_EQ(c.spi_faults, 3u);
  EXPECT_EQ(c.samples, 7u);
  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.frames.size(), 7u);
  EXPECT_EQ(d.frames[4].counter, 4);
  EXPECT_EQ(d.frames[5].counter, 8);  // ticks 5, 6, 7 lost: a visible gap
}

TEST(App, RailedChannelsAreCounted) {
  FakeBoard b;
  b.adc0.set_dead_channel(1);
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(50'000, [&] { app.poll(); });
  EXPECT_EQ(app.counters().railed_samples, 5u);
  EXPECT_EQ(app.last_sample()[Channel::kAccelY], 0);
}

TEST(App, WatchdogKickedOnCadenceWhileTicking) {
  FakeBoard b;
  fw::AppConfig cfg;
  cfg.watchdog_kick_ms = 100;
  cfg.watchdog_timeout_ms = 500;
  fw::App app(b.hal(), cfg);
  ASSERT_TRUE(app.start().ok());
  EXPECT_TRUE(b.watchdog.started());
  EXPECT_EQ(b.watchdog.timeout_ms(), 500u);
  b.clock.advance_us(10'000'000, [&] { app.poll(); });
  const auto& k = b.watchdog.kicks();
  ASSERT_EQ(k.size(), 101u);  // the start kick + one per 100 ms
  for (std::size_t i = 1; i < k.size(); ++i) {
    EXPECT_GE(k[i] - k[i - 1], 100'000u);
    EXPECT_LE(k[i] - k[i - 1], 110'000u);
  }
  b.watchdog.check_now();
  EXPECT_FALSE(b.watchdog.would_have_reset());
}

TEST(App, StoppedTimerLetsTheWatchdogBite) {
  FakeBoard b;
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(1'000'000, [&] { app.poll(); });
  const std::size_t kicks = b.watchdog.kicks().size();
  b.timer.stop();  // the sample interrupt dies; the main loop keeps running
  for (int i = 0; i < 100; ++i) {
    b.clock.advance_us(10'000);
    app.poll();
  }
  EXPECT_EQ(b.watchdog.kicks().size(), kicks);
  b.watchdog.check_now();
  EXPECT_TRUE(b.watchdog.would_have_reset());
}

TEST(App, WatchdogTimeoutCoversSlowRates) {
  FakeBoard b;
  fw::AppConfig cfg;
  cfg.sample_rate_hz = 1;
  fw::App app(b.hal(), cfg);
  ASSERT_TRUE(app.start().ok());
  EXPECT_GE(b.watchdog.timeout_ms(), 3000u);
  b.clock.advance_us(20'000'000, [&] { app.poll(); });
  b.watchdog.check_now();
  EXPECT_FALSE(b.watchdog.would_have_reset());
}

TEST(App, CanSendsThreeFramesPerSetAndStatus) {
  FakeBoard b;
  fw::AppConfig cfg;
  cfg.uart_form = fw::UartForm::kOff;
  cfg.can_enabled = true;
  cfg.can_base_id = 0x200;
  fw::App app(b.hal(false, true), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(1'005'000, [&] { app.poll(); });
  const auto& sent = b.can.sent();
  ASSERT_EQ(sent.size(), 100u * 3 + ahrs::kStatusFrameCount);
  ahrs::CanReassembler re(ahrs::CanLayout{0x200});
  std::size_t sets = 0;
  ahrs::BoardStatus st;
  for (const hal::CanFrame& f : sent) {
    const ahrs::CanFrame p = hal::to_proto(f);
    if (ahrs::is_status_id(re.layout(), p.id)) {
      EXPECT_TRUE(ahrs::unpack_status(re.layout(), p, st).ok());
      continue;
    }
    if (auto s = re.push(p)) {
      EXPECT_EQ(s->counter, sets);
      for (std::size_t ch = 0; ch < kChannelCount; ++ch)
        EXPECT_EQ(s->sample.codes[ch], b.expected_code(ch));
      ++sets;
    }
  }
  EXPECT_EQ(sets, 100u);
  EXPECT_EQ(st.samples, 100u);
  EXPECT_EQ(st.sample_rate_hz, 100);
}

TEST(App, CanFullDropsWholeSets) {
  FakeBoard b;
  b.can.set_capacity(5);  // room for one set, not two
  fw::AppConfig cfg;
  cfg.uart_form = fw::UartForm::kOff;
  cfg.can_enabled = true;
  fw::App app(b.hal(false, true), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(50'000, [&] { app.poll(); });
  EXPECT_EQ(b.can.sent().size(), 3u);
  EXPECT_EQ(app.counters().can_sets_dropped, 4u);
  EXPECT_EQ(app.board_status().can_sets_dropped, 4u);
  EXPECT_EQ(app.board_status().uart_frames_dropped, 0u);  // CAN drops are CAN's own
}

TEST(App, CanBadBaseIdRefused) {
  FakeBoard b;
  fw::AppConfig cfg;
  cfg.can_enabled = true;
  cfg.can_base_id = 0x7F7;  // base + 9 > 0x7FF
  fw::App app(b.hal(false, true), cfg);
  EXPECT_EQ(app.start(), Status(StatusCode::kInvalidArgument));
}

TEST(App, VanishedUartIsCountedNotFatal) {
  FakeBoard b;
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.uart.set_unavailable(true);
  b.clock.advance_us(50'000, [&] { app.poll(); });
  const fw::AppCounters c = app.counters();
  EXPECT_EQ(c.samples, 5u);
  EXPECT_EQ(c.uart_write_errors, 5u);
  EXPECT_EQ(c.uart_frames_sent, 0u);
}

}  // namespace
}  // namespace ahrs
