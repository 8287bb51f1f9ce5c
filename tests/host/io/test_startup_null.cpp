// The start-up gyro null alone: a still start-up measures it, a moving one is refused and then
// times out to the nominal null, a calibration file's null is used as it is.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ahrs/io/startup_null.hpp"
#include "io_test_util.hpp"

namespace ahrs::io {
namespace {

using test::level_sample;

struct Null {
  cal::HostCalibration cal = test::host_calibration(false);
  StartupNull null;
  std::vector<std::string> logs;

  Null(double still_s, double timeout_s, double rate_hz)
      : null({still_s, timeout_s, 500, 4000}, rate_hz, cal.needs_gyro_null()) {}
  bool feed(double t_s, const RawSample& raw) {
    return null.consume(t_s, raw, cal, [this](std::string_view m) { logs.emplace_back(m); });
  }
};

// Gyro codes swinging by `amplitude` (a board that is not still).
RawSample moving(std::uint32_t k, int amplitude) {
  RawSample r = level_sample();
  r[Channel::kGyroZ] = static_cast<std::uint16_t>(32768 + ((k % 2) == 0 ? amplitude : -amplitude));
  return r;
}

TEST(StartupNull, AStillStartUpMeasuresTheNullAndInstallsIt) {
  Null n(2.0, 10.0, 100.0);
  ASSERT_TRUE(n.cal.needs_gyro_null());
  EXPECT_EQ(n.null.state(), NullState::kCollecting);
  int consumed = 0;
  for (std::uint32_t k = 0; k < 300; ++k) consumed += n.feed(k * 0.01, level_sample(k)) ? 1 : 0;
  EXPECT_EQ(consumed, 200);  // 2 s at 100 Hz, then every sample goes on
  EXPECT_EQ(n.null.state(), NullState::kMeasured);
  EXPECT_FALSE(n.cal.needs_gyro_null());
  EXPECT_EQ(n.null.counters().null_samples, 200u);
  ASSERT_EQ(n.logs.size(), 2u);
  EXPECT_NE(n.logs[1].find("gyro null measured"), std::string::npos) << n.logs[1];
}

TEST(StartupNull, AtAHigherRateBlocksOfSamplesAreJudged) {
  Null n(2.0, 10.0, 1000.0);
  int consumed = 0;
  for (std::uint32_t k = 0; k < 2500; ++k) consumed += n.feed(k * 0.001, level_sample(k)) ? 1 : 0;
  EXPECT_EQ(consumed, 2000);
  EXPECT_EQ(n.null.state(), NullState::kMeasured);
}

TEST(StartupNull, AMovingStartUpIsRefusedThenRunsNominal) {
  // Codes 4000 apart: every second sample breaks the 500-code bound and is refused, so 150
  // refusals in the 3 s before the timeout, reported at 0.01 s, 1.01 s and 2.01 s (the first,
  // then at most one a second); nominal at 3 s.
  Null n(1.5, 3.0, 100.0);
  std::uint32_t k = 0;
  bool consumed = true;
  for (; k < 1000 && consumed; ++k) consumed = n.feed(k * 0.01, moving(k, 2000));
  // The first sample at or after the timeout goes on, flagged by the calibration as nominal.
  EXPECT_FALSE(consumed);
  EXPECT_EQ(k, 301u);
  EXPECT_EQ(n.null.state(), NullState::kNominal);
  EXPECT_EQ(n.null.counters().null_attempts_failed, 150u);
  EXPECT_TRUE(n.cal.needs_gyro_null());
  int refusals_logged = 0;
  for (const auto& m : n.logs) refusals_logged += m.find("not still") != std::string::npos;
  EXPECT_EQ(refusals_logged, 3);
  EXPECT_NE(n.logs.back().find("nominal gyro null"), std::string::npos);
  EXPECT_FALSE(n.feed(k * 0.01, moving(k, 2000)));
}

TEST(StartupNull, NoTimeoutWaitsForever) {
  Null n(1.0, 0.0, 100.0);
  for (std::uint32_t k = 0; k < 5000; ++k) ASSERT_TRUE(n.feed(k * 0.01, moving(k, 2000)));
  EXPECT_EQ(n.null.state(), NullState::kCollecting);
}

TEST(StartupNull, ANullFromTheFileIsUsedAsItIs) {
  cal::HostCalibration cal = test::host_calibration(true);
  StartupNull null({2.0, 10.0, 500, 4000}, 100.0, cal.needs_gyro_null());
  EXPECT_EQ(null.state(), NullState::kFromFile);
  EXPECT_FALSE(null.consume(0.0, level_sample(), cal, [](std::string_view) {}));
  EXPECT_EQ(null.counters().null_samples, 0u);
}

TEST(StartupNull, ARateChangeStartsTheMeasurementAgain) {
  Null n(1.0, 10.0, 100.0);
  int consumed = 0;
  for (std::uint32_t k = 0; k < 50; ++k) consumed += n.feed(k * 0.01, level_sample(k)) ? 1 : 0;
  n.null.set_rate(200.0);  // 1 s is now 200 samples, in blocks of 2
  for (std::uint32_t k = 50; k < 400 && n.null.state() == NullState::kCollecting; ++k) {
    consumed += n.feed(0.5 + (k - 50) * 0.005, level_sample(k)) ? 1 : 0;
  }
  EXPECT_EQ(consumed, 50 + 200);
  EXPECT_EQ(n.null.state(), NullState::kMeasured);
}

}  // namespace
}  // namespace ahrs::io
