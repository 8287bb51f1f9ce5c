// The pipeline's sample clock alone: counter unwrap, duplicates, late and held frames, restarts,
// the paper form's schedule and rate changes.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ahrs/io/sample_clock.hpp"

namespace ahrs::io {
namespace {

constexpr std::int64_t kT0 = 1700000000000000;  // us

struct Placed {
  std::uint16_t counter;
  SampleTime time;
};

struct Clock {
  SampleClock clock{100.0, 0.0};
  std::vector<Placed> out;
  std::vector<std::string> logs;

  void push(std::int64_t t_us, std::uint16_t counter, bool has_counter = true) {
    SampleFrame f;
    f.t_us = t_us;
    f.has_counter = has_counter;
    f.counter = counter;
    f.form = has_counter ? InputForm::kChecked : InputForm::kPaper;
    clock.push(
        f,
        [this](const SampleFrame& fr, const SampleTime& t) {
          out.push_back({fr.counter, t});
        },
        [this](std::string_view m) { logs.emplace_back(m); });
  }
};

TEST(SampleClock, CounterStepsGiveBoardTimeAndLostSamples) {
  Clock c;
  c.push(kT0, 65534);
  c.push(kT0 + 10000, 65535);
  c.push(kT0 + 20500, 0);  // wraps; arrival jitter does not matter
  c.push(kT0 + 60000, 4);  // 3 lost
  ASSERT_EQ(c.out.size(), 4u);
  EXPECT_EQ(c.out[0].time.t_rel_s, 0.0);
  EXPECT_EQ(c.out[0].time.n, 65534u);
  EXPECT_NEAR(c.out[2].time.t_rel_s, 0.02, 1e-12);
  EXPECT_EQ(c.out[2].time.n, 65536u);
  EXPECT_EQ(c.out[3].time.lost, 3u);
  EXPECT_NEAR(c.out[3].time.t_rel_s, 0.06, 1e-12);
  EXPECT_EQ(c.clock.counters().lost, 3u);
  EXPECT_DOUBLE_EQ(c.clock.origin_s(), 1700000000.0);
}

TEST(SampleClock, AnOutageLongerThanTheCounterIsCountedFromTheArrivalGap) {
  Clock c;
  c.push(kT0, 10);
  c.push(kT0 + 10000, 11);
  c.push(kT0 + 10000 + 700000000, 11 + 4);  // 700 s later: 70000 samples, counter + 70000 mod 2^16
  ASSERT_EQ(c.out.size(), 3u);
  EXPECT_EQ(c.out[2].time.lost, 4u + 65536u - 1u);
}

TEST(SampleClock, DuplicatesAndLateFramesAreDroppedAndCounted) {
  Clock c;
  c.push(kT0, 100);
  c.push(kT0 + 10000, 101);
  c.push(kT0 + 10100, 101);  // duplicate
  c.push(kT0 + 20000, 103);
  c.push(kT0 + 20100, 102);  // late (arrived after 103)
  ASSERT_EQ(c.out.size(), 3u);
  EXPECT_EQ(c.clock.counters().duplicates, 1u);
  EXPECT_EQ(c.clock.counters().late, 1u);
  EXPECT_EQ(c.out[2].counter, 103);
}

TEST(SampleClock, AnUnexpectedCounterIsHeldUntilTheNextFrameJudgesIt) {
  Clock c;
  for (std::uint16_t k = 0; k < 5; ++k) c.push(kT0 + 10000 * k, k);
  c.push(kT0 + 50000, 0x1005);  // a corrupt counter: nothing comes out yet
  EXPECT_EQ(c.out.size(), 5u);
  c.push(kT0 + 60000, 6);  // the sequence goes on: the held frame is dropped
  ASSERT_EQ(c.out.size(), 6u);
  EXPECT_EQ(c.out[5].counter, 6);
  EXPECT_EQ(c.out[5].time.lost, 1u);
  EXPECT_EQ(c.clock.counters().counter_rejected, 1u);
  ASSERT_EQ(c.logs.size(), 1u);
  EXPECT_NE(c.logs[0].find("4101"), std::string::npos) << c.logs[0];  // 0x1005

  // A real jump: the next frame continues the held one, both come out in order.
  c.push(kT0 + 61000, 600);
  c.push(kT0 + 62000, 601);
  ASSERT_EQ(c.out.size(), 8u);
  EXPECT_EQ(c.out[6].counter, 600);
  EXPECT_EQ(c.out[6].time.lost, 593u);
  EXPECT_EQ(c.out[7].counter, 601);
  EXPECT_EQ(c.clock.counters().counter_jumps, 1u);

  // Held at the end of input: rejected by finish().
  c.push(kT0 + 63000, 9000);
  c.clock.finish();
  EXPECT_EQ(c.out.size(), 8u);
  EXPECT_EQ(c.clock.counters().counter_rejected, 2u);
}

TEST(SampleClock, ABoardRestartContinuesTheTimeLineByTheArrivalGap) {
  Clock c;
  for (std::uint16_t k = 0; k < 3; ++k) c.push(kT0 + 10000 * k, 5000 + k);
  c.push(kT0 + 3000000, 0);  // 3 s later, counter from 0: held
  c.push(kT0 + 3010000, 1);  // confirmed
  ASSERT_EQ(c.out.size(), 5u);
  EXPECT_EQ(c.clock.counters().counter_resets, 1u);
  EXPECT_NEAR(c.out[3].time.t_rel_s, 3.0, 0.011);
  EXPECT_NEAR(c.out[4].time.t_rel_s - c.out[3].time.t_rel_s, 0.01, 1e-9);
  ASSERT_FALSE(c.logs.empty());
  EXPECT_NE(c.logs[0].find("board restarted"), std::string::npos);
}

TEST(SampleClock, PaperFramesFollowTheScheduleNotTheBursts) {
  Clock c;
  std::int64_t t = kT0;
  for (int burst = 0; burst < 4; ++burst, t += 50000) {
    for (int i = 0; i < 5; ++i) c.push(t, 0, /*has_counter=*/false);
  }
  ASSERT_EQ(c.out.size(), 20u);
  EXPECT_EQ(c.clock.counters().lost, 0u);
  EXPECT_NEAR(c.out[19].time.t_rel_s, 0.19, 1e-12);
  c.push(t + 300000, 0, false);  // a silence of 0.35 s after the schedule's last 0.15 s
  EXPECT_GE(c.out.back().time.lost, 33u);
  EXPECT_LE(c.out.back().time.lost, 35u);
}

TEST(SampleClock, ARateChangeKeepsTheTimeLineContinuous) {
  Clock c;
  c.push(kT0, 0);
  c.push(kT0 + 10000, 1);
  c.clock.set_rate(200.0);
  c.push(kT0 + 15000, 2);
  ASSERT_EQ(c.out.size(), 3u);
  EXPECT_NEAR(c.out[2].time.t_rel_s, 0.01 + 0.005, 1e-12);
  EXPECT_EQ(c.clock.rate_hz(), 200.0);
}

}  // namespace
}  // namespace ahrs::io
