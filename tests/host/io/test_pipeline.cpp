// The pipeline without I/O: timing from the counter, lost samples, paper-form gaps, board rate,
// the start-up gyro null, CAN reassembly, and agreement with the shared calibration code.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "ahrs/can_layout.hpp"
#include "ahrs/io/pipeline.hpp"
#include "io_test_util.hpp"

namespace ahrs::io {
namespace {

using test::frame_text;
using test::level_sample;

struct Harness {
  std::vector<AttitudeRecord> records;
  std::vector<std::string> logs;
  Outputs outputs;
  std::optional<Pipeline> p;

  explicit Harness(PipelineConfig cfg) {
    auto created = Pipeline::create(cfg);
    EXPECT_TRUE(created.ok()) << (created.ok() ? "" : created.message());
    if (created) p.emplace(std::move(*created));
    outputs.callback = [this](const AttitudeRecord& r) { records.push_back(r); };
    p->set_outputs(&outputs);
    p->set_log([this](std::string_view m) { logs.emplace_back(m); });
  }
  void bytes(std::int64_t t_us, const std::string& s) { p->on_bytes(t_us, s); }
};

PipelineConfig config_with_null() {
  PipelineConfig c;
  c.calibration = test::host_calibration(true);
  c.rate_hz = 100;
  return c;
}

constexpr std::int64_t kT0 = 1700000000000000;  // us

TEST(Pipeline, CheckedFramesGiveOneRecordEachWithCounterTime) {
  Harness h(config_with_null());
  for (std::uint16_t k = 0; k < 50; ++k) {
    h.bytes(kT0 + k * 10000 + 3000 * (k % 3),  // arrival jitter must not matter
            frame_text(level_sample(k), ahrs::FrameForm::kChecked,
                       static_cast<std::uint16_t>(1000 + k)));
  }
  ASSERT_EQ(h.records.size(), 50u);
  for (std::size_t k = 0; k < 50; ++k) {
    EXPECT_EQ(h.records[k].counter, 1000 + k);
    EXPECT_NEAR(h.records[k].t_s - 1700000000.0, 0.01 * static_cast<double>(k), 1e-6);
    EXPECT_EQ(h.records[k].lost, 0u);
    EXPECT_EQ(h.records[k].form, InputForm::kChecked);
  }
  // Level and still: roll and pitch near zero, the quaternion unit.
  const auto& last = h.records.back();
  EXPECT_NEAR(last.euler_deg[0], 0.0, 1.0);
  EXPECT_NEAR(last.euler_deg[1], 0.0, 1.0);
  const double n =
      last.q[0] * last.q[0] + last.q[1] * last.q[1] + last.q[2] * last.q[2] + last.q[3] * last.q[3];
  EXPECT_NEAR(n, 1.0, 1e-9);
  EXPECT_TRUE(last.flags & kFlagInitialised);
  EXPECT_FALSE(last.flags & kFlagNullNominal);
}

TEST(Pipeline, CounterWrapsAndGapsAreCountedAsLostSamples) {
  Harness h(config_with_null());
  std::int64_t t = kT0;
  std::uint16_t c = 65530;
  for (int k = 0; k < 10; ++k, ++c, t += 10000) {  // crosses 65535 -> 0
    h.bytes(t, frame_text(level_sample(k), ahrs::FrameForm::kChecked, c));
  }
  c = static_cast<std::uint16_t>(c + 5);  // 5 samples lost on the link
  t += 5 * 10000;
  h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, c));
  ASSERT_EQ(h.records.size(), 11u);
  EXPECT_EQ(h.records[9].counter, 65539u);  // unwrapped
  EXPECT_EQ(h.records[10].lost, 5u);
  EXPECT_TRUE(h.records[10].flags & kFlagGap);
  EXPECT_NEAR(h.records[10].t_s - h.records[9].t_s, 0.06, 1e-6);
  EXPECT_EQ(h.p->stats().lost, 5u);

  // A duplicate frame and a late frame are dropped and counted.
  h.bytes(t + 1, frame_text(level_sample(), ahrs::FrameForm::kChecked, c));
  h.bytes(t + 2,
          frame_text(level_sample(), ahrs::FrameForm::kChecked, static_cast<std::uint16_t>(c - 2)));
  EXPECT_EQ(h.records.size(), 11u);
  EXPECT_EQ(h.p->stats().duplicates, 1u);
  EXPECT_EQ(h.p->stats().late, 1u);

  // An outage longer than 2^16 samples (15 minutes at 100 Hz): the arrival gap resolves the wrap.
  const std::int64_t outage_samples = 90000;
  t += outage_samples * 10000;
  c = static_cast<std::uint16_t>(c + outage_samples);
  h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, c));
  ASSERT_EQ(h.records.size(), 12u);
  EXPECT_EQ(h.records[11].lost, static_cast<std::uint32_t>(outage_samples - 1));
}

TEST(Pipeline, BoardRestartIsCountedAndTimeGoesOn) {
  Harness h(config_with_null());
  std::int64_t t = kT0;
  for (std::uint16_t c = 5000; c < 5010; ++c, t += 10000) {
    h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, c));
  }
  t += 2000000;  // the board reboots: 2 s later its counter starts again at 0
  h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, 0));
  // An unexpected counter waits for the next frame to confirm it.
  EXPECT_EQ(h.records.size(), 10u);
  h.bytes(t + 10000, frame_text(level_sample(), ahrs::FrameForm::kChecked, 1));
  ASSERT_EQ(h.records.size(), 12u);
  EXPECT_EQ(h.p->stats().counter_resets, 1u);
  EXPECT_EQ(h.p->stats().counter_rejected, 0u);
  EXPECT_GT(h.records[10].t_s, h.records[9].t_s + 1.9);
  EXPECT_NEAR(h.records[11].t_s - h.records[10].t_s, 0.01, 1e-6);
}

// Two equal bit flips in two characters (or two swapped digits) leave the XOR checksum right: the
// frame arrives "valid" with a wrong counter. Here: frames encoded with such a counter.
TEST(Pipeline, ACounterTheChecksumMissedIsDroppedAndTheTimeLineKept) {
  Harness h(config_with_null());
  std::int64_t t = kT0;
  std::vector<std::uint16_t> sent;
  for (std::uint16_t c = 0x0120; c <= 0x0150; ++c, t += 10000) {
    std::uint16_t on_wire = c;
    if (c == 0x0134) on_wire = 0x1034;  // forward by 3840
    if (c == 0x0141) on_wire = 0x0041;  // backward by 256
    h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, on_wire));
  }
  const std::size_t total = 0x0150 - 0x0120 + 1;
  ASSERT_EQ(h.records.size(), total - 2);
  EXPECT_EQ(h.p->stats().counter_rejected, 2u);
  EXPECT_EQ(h.p->stats().counter_resets, 0u);
  EXPECT_EQ(h.p->stats().counter_jumps, 0u);
  EXPECT_EQ(h.p->stats().lost, 2u);  // the two dropped samples
  for (const auto& r : h.records) {
    EXPECT_NE(r.counter, 0x1034u);
    EXPECT_NE(r.counter, 0x0041u);
    // Every time stamp still follows the board counter.
    EXPECT_NEAR(r.t_s - 1700000000.0, 0.01 * static_cast<double>(r.counter - 0x0120), 1e-6);
  }
  // A last frame with an unexpected counter that nothing confirms is counted at the end.
  h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, 0x7151));
  h.p->finish();
  EXPECT_EQ(h.records.size(), total - 2);
  EXPECT_EQ(h.p->stats().counter_rejected, 3u);
}

TEST(Pipeline, AForwardJumpTheNextFrameContinuesIsReal) {
  Harness h(config_with_null());
  std::int64_t t = kT0;
  std::uint16_t c = 100;
  for (int k = 0; k < 20; ++k, ++c, t += 10000) {
    h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, c));
  }
  // 500 samples were lost in a buffer; the frames after the loss arrive in a burst right after the
  // previous ones, so the arrival gap does not show it. The counter is right.
  c = static_cast<std::uint16_t>(c + 500);
  h.bytes(t - 9000, frame_text(level_sample(), ahrs::FrameForm::kChecked, c));
  EXPECT_EQ(h.records.size(), 20u);  // held
  h.bytes(t - 8000,
          frame_text(level_sample(), ahrs::FrameForm::kChecked, static_cast<std::uint16_t>(c + 1)));
  ASSERT_EQ(h.records.size(), 22u);
  EXPECT_EQ(h.records[20].counter, c);
  EXPECT_EQ(h.records[20].lost, 500u);
  EXPECT_NEAR(h.records[20].t_s - h.records[19].t_s, 5.01, 1e-6);
  EXPECT_EQ(h.records[21].counter, c + 1u);
  EXPECT_EQ(h.records[21].lost, 0u);
  EXPECT_EQ(h.p->stats().lost, 500u);
  EXPECT_EQ(h.p->stats().counter_jumps, 1u);
  EXPECT_EQ(h.p->stats().counter_rejected, 0u);

  // Without any arrival times (plain bytes: time 0 throughout) a confirmed jump is taken too.
  Harness plain(config_with_null());
  for (std::uint16_t k : {7, 8, 9, 400, 401, 402}) {
    plain.bytes(0, frame_text(level_sample(), ahrs::FrameForm::kChecked, k));
  }
  ASSERT_EQ(plain.records.size(), 6u);
  EXPECT_EQ(plain.records[3].lost, 390u);
  EXPECT_EQ(plain.p->stats().counter_rejected, 0u);
}

TEST(Pipeline, PaperFramesUseTheRateAndArrivalGaps) {
  Harness h(config_with_null());
  std::int64_t t = kT0;
  // Bursts of five frames with one arrival time each (USB buffering): no losses.
  for (int burst = 0; burst < 6; ++burst, t += 50000) {
    std::string five;
    for (int i = 0; i < 5; ++i) five += frame_text(level_sample(), ahrs::FrameForm::kPaper, 0);
    h.bytes(t, five);
  }
  ASSERT_EQ(h.records.size(), 30u);
  EXPECT_EQ(h.p->stats().lost, 0u);
  EXPECT_NEAR(h.records[29].t_s - h.records[0].t_s, 0.29, 1e-6);  // 1 / rate per frame
  // A 300 ms silence: about 25 samples lost (the schedule was 5 frames ahead).
  t += 300000;
  h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kPaper, 0));
  ASSERT_EQ(h.records.size(), 31u);
  EXPECT_EQ(h.records[30].form, InputForm::kPaper);
  EXPECT_GE(h.records[30].lost, 24u);
  EXPECT_LE(h.records[30].lost, 35u);
}

// A 1 kHz capture replayed without --rate: the pipeline starts at the nominal 100 Hz, so the
// start-up null would judge 1 kHz noise at 100 Hz bounds and refuse it again and again (then the
// nominal null). Waiting for the board's rate, the samples before its first status are held and
// then measured at 1 kHz: the null is measured at once, no refusal, no sample lost.
TEST(Pipeline, TheStartUpNullWaitsForTheBoardsRate) {
  PipelineConfig c;
  c.calibration = test::host_calibration(false);
  c.still_s = 0.5;
  c.wait_for_board_rate = true;
  Harness h(c);
  ahrs::BoardStatus st;
  st.sample_rate_hz = 1000;
  char buf[ahrs::kMaxStatusLength];
  for (std::uint16_t k = 0; k < 600; ++k) {
    RawSample s = level_sample();
    s[Channel::kGyroX] = static_cast<std::uint16_t>(k % 2 ? 32768 + 300 : 32768 - 300);
    h.bytes(kT0 + k * 1000, frame_text(s, ahrs::FrameForm::kChecked, k));
    if (k == 299) h.bytes(kT0 + k * 1000, std::string(buf, ahrs::encode_status(st, buf)));
  }
  EXPECT_EQ(h.p->rate_hz(), 1000.0);
  EXPECT_EQ(h.p->null_state(), NullState::kMeasured);
  EXPECT_EQ(h.p->stats().null_attempts_failed, 0u);
  EXPECT_EQ(h.p->stats().null_samples, 500u);
  EXPECT_EQ(h.records.size(), 100u);
}

TEST(Pipeline, BoardStatusRateIsAdopted) {
  Harness h(config_with_null());
  ahrs::BoardStatus st;
  st.sample_rate_hz = 200;
  char buf[ahrs::kMaxStatusLength];
  const std::size_t n = ahrs::encode_status(st, buf);
  h.bytes(kT0, std::string(buf, n));
  EXPECT_EQ(h.p->rate_hz(), 200.0);
  ASSERT_FALSE(h.logs.empty());
  EXPECT_NE(h.logs.back().find("200 Hz"), std::string::npos);
  h.bytes(kT0, frame_text(level_sample(), ahrs::FrameForm::kChecked, 1));
  h.bytes(kT0 + 5000, frame_text(level_sample(), ahrs::FrameForm::kChecked, 2));
  ASSERT_EQ(h.records.size(), 2u);
  EXPECT_NEAR(h.records[1].t_s - h.records[0].t_s, 0.005, 1e-6);
}

// A flash erase on the board: the ticks of 0.4 s are skipped, the counter jumps by them, and the
// next status says sample_gap = 1. The host counts the jump as lost samples and the gap once.
TEST(Pipeline, ABoardGapIsCountedOnceWithItsCounterJump) {
  Harness h(config_with_null());
  std::int64_t t = kT0;
  for (std::uint16_t k = 0; k < 50; ++k, t += 10000) {
    h.bytes(t, frame_text(level_sample(k), ahrs::FrameForm::kChecked, k));
  }
  t += 390000;  // the UART was quiet during the erase too
  ahrs::BoardStatus st;
  st.sample_rate_hz = 100;
  st.sample_gap = true;
  char buf[ahrs::kMaxStatusLength];
  h.bytes(t, std::string(buf, ahrs::encode_status(st, buf)));
  h.bytes(t, frame_text(level_sample(), ahrs::FrameForm::kChecked, 90));  // 40 ticks skipped
  h.bytes(t + 10000, frame_text(level_sample(), ahrs::FrameForm::kChecked, 91));
  st.sample_gap = false;
  h.bytes(t + 10000, std::string(buf, ahrs::encode_status(st, buf)));
  ASSERT_EQ(h.records.size(), 52u);
  EXPECT_EQ(h.records[50].lost, 40u);
  EXPECT_TRUE(h.records[50].flags & kFlagGap);
  EXPECT_NEAR(h.records[50].t_s - h.records[49].t_s, 0.41, 1e-6);  // the board's clock
  EXPECT_EQ(h.p->stats().lost, 40u);
  EXPECT_EQ(h.p->stats().board_gaps, 1u);
  EXPECT_EQ(h.p->stats().counter_rejected, 0u);

  // On CAN the flags travel in status frame 2 only: five frames, one gap.
  PipelineConfig c = config_with_null();
  Harness hc(c);
  st.sample_gap = true;
  for (const auto& f : ahrs::pack_status(c.can_layout, st)) hc.p->on_can(t, hal::to_hal(f), false);
  EXPECT_EQ(hc.p->stats().board_gaps, 1u);
  EXPECT_EQ(hc.p->stats().status_messages, ahrs::kStatusFrameCount);
  hal::CanFrame command;
  command.id = c.can_layout.command_request_id();
  command.dlc = 8;
  hc.p->on_can(t, command, false);
  EXPECT_EQ(hc.p->stats().can_command, 1u);
  EXPECT_EQ(hc.p->stats().can_foreign, 0u);
}

TEST(Pipeline, GyroNullIsMeasuredFromAStillStartUp) {
  PipelineConfig c;
  c.calibration = test::host_calibration(false);
  c.still_s = 0.5;
  Harness h(c);
  EXPECT_EQ(h.p->null_state(), NullState::kCollecting);
  for (std::uint16_t k = 0; k < 80; ++k) {
    h.bytes(kT0 + k * 10000, frame_text(level_sample(k), ahrs::FrameForm::kChecked, k));
  }
  EXPECT_EQ(h.p->null_state(), NullState::kMeasured);
  EXPECT_EQ(h.p->stats().null_samples, 50u);
  ASSERT_EQ(h.records.size(), 30u);  // no output during the still period
  EXPECT_EQ(h.records.front().counter, 50u);
  EXPECT_FALSE(h.records.back().flags & kFlagNullNominal);
  // The measured null is the mean of the wobble (32768 + mean of (k%7)-3, ...) to 1/100 code.
  EXPECT_NEAR(h.p->calibration().fixed().channel[3].null_codes(), 32768.0, 0.1);
}

TEST(Pipeline, AtOneKilohertzStillnessIsJudgedAtTheSameBandwidth) {
  // 1 kHz noise swings +-300 codes sample to sample (600 peak-to-peak): white noise grows with the
  // rate; the means of 10 samples are still, so the null is measured.
  PipelineConfig c;
  c.calibration = test::host_calibration(false);
  c.rate_hz = 1000;
  c.still_s = 0.5;
  Harness h(c);
  for (std::uint16_t k = 0; k < 600; ++k) {
    RawSample s = level_sample();
    s[Channel::kGyroX] = static_cast<std::uint16_t>(k % 2 ? 32768 + 300 : 32768 - 300);
    h.bytes(kT0 + k * 1000, frame_text(s, ahrs::FrameForm::kChecked, k));
  }
  EXPECT_EQ(h.p->null_state(), NullState::kMeasured);
  EXPECT_EQ(h.p->stats().null_samples, 500u);
  EXPECT_EQ(h.records.size(), 100u);
  EXPECT_NEAR(h.p->calibration().fixed().channel[3].null_codes(), 32768.0, 0.01);
}

TEST(Pipeline, AMovingStartUpIsRefusedThenFlaggedNominal) {
  PipelineConfig c;
  c.calibration = test::host_calibration(false);
  c.still_s = 0.5;
  c.still_timeout_s = 2.0;
  Harness h(c);
  for (std::uint16_t k = 0; k < 300; ++k) {
    RawSample s = level_sample();
    s[Channel::kGyroZ] = static_cast<std::uint16_t>(32768 + 20 * k);  // turning faster and faster
    h.bytes(kT0 + k * 10000, frame_text(s, ahrs::FrameForm::kChecked, k));
  }
  EXPECT_EQ(h.p->null_state(), NullState::kNominal);
  EXPECT_GT(h.p->stats().null_attempts_failed, 0u);
  ASSERT_FALSE(h.records.empty());
  for (const auto& r : h.records) EXPECT_TRUE(r.flags & kFlagNullNominal);
  bool refused_logged = false;
  for (const auto& m : h.logs) refused_logged |= m.find("not still") != std::string::npos;
  EXPECT_TRUE(refused_logged);
}

TEST(Pipeline, RailedCodesAreFlagged) {
  Harness h(config_with_null());
  RawSample s = level_sample();
  s[Channel::kAccelX] = 65535;
  h.bytes(kT0, frame_text(s, ahrs::FrameForm::kChecked, 1));
  ASSERT_EQ(h.records.size(), 1u);
  EXPECT_TRUE(h.records[0].flags & kFlagRailed);
  EXPECT_EQ(h.p->stats().railed, 1u);
}

TEST(Pipeline, CanSetsAreReassembledAndForeignFramesIgnored) {
  PipelineConfig c = config_with_null();
  c.can_layout.base_id = 0x200;
  Harness h(c);
  const ahrs::CanLayout layout{0x200};
  std::int64_t t = kT0;
  for (std::uint16_t k = 0; k < 20; ++k, t += 10000) {
    const auto frames = ahrs::pack_sample(layout, level_sample(k), k);
    for (const auto& f : frames) {
      hal::CanFrame hf;
      hf.id = f.id;
      hf.dlc = f.dlc;
      for (int i = 0; i < 8; ++i) hf.data[i] = static_cast<std::byte>(f.data[i]);
      h.p->on_can(t, hf, false);
      hal::CanFrame foreign = hf;
      foreign.id = 0x100;  // someone else's traffic in between
      h.p->on_can(t, foreign, false);
    }
  }
  hal::CanFrame err;
  err.id = 0x4;
  h.p->on_can(t, err, true);
  ASSERT_EQ(h.records.size(), 20u);
  EXPECT_EQ(h.records[19].counter, 19u);
  EXPECT_EQ(h.records[19].form, InputForm::kCan);
  EXPECT_EQ(h.p->stats().can_foreign, 60u);
  EXPECT_EQ(h.p->stats().can_error_frames, 1u);
  EXPECT_EQ(h.p->stats().lost, 0u);
}

TEST(Pipeline, EnuFrameRotatesTheOutput) {
  PipelineConfig ned = config_with_null();
  PipelineConfig enu = config_with_null();
  enu.frame = NavFrame::kEnu;
  Harness a(ned), b(enu);
  for (std::uint16_t k = 0; k < 20; ++k) {
    const auto f = frame_text(level_sample(k), ahrs::FrameForm::kChecked, k);
    a.bytes(kT0 + k * 10000, f);
    b.bytes(kT0 + k * 10000, f);
  }
  // Heading north in NED (yaw ~ 0) is yaw ~ +90 deg (north from east) in ENU terms of euler_zyx,
  // and the body z axis (down) maps to -up: |roll| ~ 180.
  EXPECT_NEAR(a.records.back().euler_deg[0], 0.0, 5.0);
  EXPECT_NEAR(a.records.back().euler_deg[1], 0.0, 5.0);
  EXPECT_NEAR(a.records.back().euler_deg[2], 0.0, 5.0);
  EXPECT_NEAR(std::abs(b.records.back().euler_deg[0]), 180.0, 5.0);
  EXPECT_NEAR(b.records.back().euler_deg[1], 0.0, 5.0);
  EXPECT_NEAR(b.records.back().euler_deg[2], 90.0, 5.0);
}

TEST(Pipeline, UnknownFilterAndBadRateAreErrors) {
  PipelineConfig c = config_with_null();
  c.filter = "kalman9000";
  const auto e = Pipeline::create(c);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.message().find("kalman9000"), std::string::npos);
  c.filter = "paper";
  c.rate_hz = 0;
  EXPECT_FALSE(Pipeline::create(c).ok());
}

}  // namespace
}  // namespace ahrs::io
