// Start-up gyro null: still, noisy-still, moving and saturated start-ups.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "ahrs/calibration.hpp"

namespace ahrs {
namespace {

using State = GyroNullEstimator::State;

GyroNullConfig config(std::uint32_t n, std::uint16_t p2p = 64, std::uint32_t var = 100) {
  GyroNullConfig c;
  c.samples = n;
  c.max_peak_to_peak_codes = p2p;
  c.max_variance_codes2 = var;
  return c;
}

TEST(GyroNull, ConstantInputGivesExactNull) {
  GyroNullEstimator est{config(50)};
  EXPECT_EQ(est.null_q15().status().code(), StatusCode::kUnavailable);
  for (int i = 0; i < 49; ++i) EXPECT_EQ(est.add_gyro({31000, 32768, 34000}), State::kCollecting);
  EXPECT_EQ(est.null_q15().status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(est.add_gyro({31000, 32768, 34000}), State::kDone);
  auto n = est.null_q15();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ((*n)[0], 31000 << 15);
  EXPECT_EQ((*n)[1], 32768 << 15);
  EXPECT_EQ((*n)[2], 34000 << 15);
  // Further samples are ignored once done.
  EXPECT_EQ(est.add_gyro({1000, 1000, 1000}), State::kDone);
  EXPECT_EQ((*est.null_q15())[0], 31000 << 15);
}

TEST(GyroNull, NoisyStillMatchesDoubleMean) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    const std::uint32_t n = 100 + 517 * trial;  // up to ~25000 samples
    GyroNullEstimator est{config(n, 64, 100)};
    double sum[3] = {0, 0, 0}, sumsq[3] = {0, 0, 0};
    const double centre[3] = {32768.3, 30000.5 + trial, 35000.9};
    for (std::uint32_t k = 0; k < n; ++k) {
      std::array<std::uint16_t, 3> c;
      for (int i = 0; i < 3; ++i) {
        double v = std::round(centre[i] + std::clamp(noise(rng), -25.0, 25.0));
        c[i] = static_cast<std::uint16_t>(v);
        sum[i] += v;
        sumsq[i] += v * v;
      }
      est.add_gyro(c);
    }
    ASSERT_EQ(est.state(), State::kDone) << trial;
    auto null = est.null_q15();
    ASSERT_TRUE(null.ok());
    const auto st = est.stats();
    EXPECT_EQ(st.count, n);
    for (int i = 0; i < 3; ++i) {
      const double mean = sum[i] / n;
      // Q16.15 rounding: |null - mean| <= 2^-16 code.
      EXPECT_LE(std::fabs((*null)[i] / 32768.0 - mean), 1.0 / 65536 + 1e-9) << trial;
      const double var = sumsq[i] / n - mean * mean;
      EXPECT_NEAR(st.variance_q8[i] / 256.0, var, 1.0 / 256 + 1e-6 * var + 1e-6) << trial;
    }
  }
}

TEST(GyroNull, RoundsHalfAwayFromZero) {
  GyroNullEstimator up{config(2)};
  up.add_gyro({1000, 1000, 1000});
  up.add_gyro({1001, 999, 1000});
  auto n = up.null_q15();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ((*n)[0], (1000 << 15) + (1 << 14));  // exactly 1000.5
  EXPECT_EQ((*n)[1], (1000 << 15) - (1 << 14));  // 999.5
  // Mean of 3 samples with sum of deviations 1: 1/3 code = 10922.67 -> 10923 Q15 LSB.
  GyroNullEstimator third{config(3)};
  third.add_gyro({2000, 2000, 2000});
  third.add_gyro({2001, 1999, 2000});
  third.add_gyro({2000, 2000, 2000});
  n = third.null_q15();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ((*n)[0], (2000 << 15) + 10923);
  EXPECT_EQ((*n)[1], (2000 << 15) - 10923);
}

TEST(GyroNull, MovingStartupRefusedByPeakToPeak) {
  GyroNullEstimator est{config(200, 64, 1000000)};
  State s = State::kCollecting;
  int k = 0;
  for (; k < 200 && s == State::kCollecting; ++k) {
    // A slow turn: the z code ramps one code per sample.
    s = est.add_gyro({32768, 32768, static_cast<std::uint16_t>(32768 + k)});
  }
  EXPECT_EQ(s, State::kNotStill);
  EXPECT_EQ(k, 66);  // refused at the first sample with spread 65 > 64
  EXPECT_EQ(est.null_q15().status().code(), StatusCode::kFailedPrecondition);
  est.reset();
  EXPECT_EQ(est.state(), State::kCollecting);
  for (int i = 0; i < 200; ++i) est.add_gyro({32768, 32768, 32768});
  EXPECT_EQ(est.state(), State::kDone);
}

TEST(GyroNull, VibratingStartupRefusedByVariance) {
  // Alternating +-20 codes: peak-to-peak 40 passes, variance 400 > 100 fails at the end.
  GyroNullEstimator est{config(100, 64, 100)};
  for (int k = 0; k < 99; ++k) {
    EXPECT_EQ(est.add_gyro({static_cast<std::uint16_t>(k % 2 ? 32788 : 32748), 32768, 32768}),
              State::kCollecting);
  }
  EXPECT_EQ(est.add_gyro({32788, 32768, 32768}), State::kNotStill);
  EXPECT_NEAR(est.stats().variance_q8[0] / 256.0, 400.0, 0.01);
  // Same pattern, bound 400: accepted (the check is "greater than").
  GyroNullEstimator ok{config(100, 64, 400)};
  for (int k = 0; k < 100; ++k)
    ok.add_gyro({static_cast<std::uint16_t>(k % 2 ? 32788 : 32748), 1, 2});
  EXPECT_EQ(ok.state(), State::kDone);
  EXPECT_EQ((*ok.null_q15())[0], 32768 << 15);
}

TEST(GyroNull, SaturatedCodesRefused) {
  for (std::uint16_t rail : {std::uint16_t{0}, std::uint16_t{65535}}) {
    for (int axis = 0; axis < 3; ++axis) {
      GyroNullEstimator est{config(10)};
      for (int k = 0; k < 5; ++k) est.add_gyro({32768, 32768, 32768});
      std::array<std::uint16_t, 3> c{32768, 32768, 32768};
      c[axis] = rail;
      EXPECT_EQ(est.add_gyro(c), State::kSaturated);
      for (int k = 0; k < 10; ++k)
        EXPECT_EQ(est.add_gyro({32768, 32768, 32768}), State::kSaturated);
      EXPECT_EQ(est.null_q15().status().code(), StatusCode::kOutOfRange);
    }
  }
  // A RawSample with a railed gyro channel; accel/mag rails do not matter here.
  GyroNullEstimator est{config(1)};
  RawSample raw;
  raw.codes = {0, 65535, 0, 32768, 65535, 32768, 0, 0, 0};
  EXPECT_EQ(est.add(raw), State::kSaturated);
  GyroNullEstimator est2{config(1)};
  raw.codes[4] = 32768;
  EXPECT_EQ(est2.add(raw), State::kDone);
}

TEST(GyroNull, SampleCountClampedAndLargestCountExact) {
  GyroNullEstimator zero{config(0)};
  EXPECT_EQ(zero.add_gyro({100, 200, 300}), State::kDone);
  EXPECT_EQ((*zero.null_q15())[2], 300 << 15);
  // kMaxSamples samples with the largest allowed spread at the extremes of the code range:
  // the accumulators must not overflow.
  GyroNullEstimator big{config(1000000, 65535, 0xFFFFFFFFu)};
  double sum = 0;
  for (std::uint32_t k = 0; k < GyroNullConfig::kMaxSamples; ++k) {
    const std::uint16_t c = (k % 2) ? 65534 : 1;
    sum += c;
    big.add_gyro({c, 1, 65534});
  }
  ASSERT_EQ(big.state(), State::kDone);
  auto n = big.null_q15();
  ASSERT_TRUE(n.ok());
  EXPECT_NEAR((*n)[0] / 32768.0, sum / GyroNullConfig::kMaxSamples, 1.0 / 65536);
  EXPECT_NEAR(big.stats().variance_q8[0] / 256.0, 32766.5 * 32766.5, 1.0);
  EXPECT_EQ((*n)[2], 65534 << 15);
}

// A constant-rate turn: the gyro reads a steady offset (it looks like a bias), but the
// magnetometer (heading) and the accelerometer (tilt) move; the optional check catches it.
TEST(GyroNull, ConstantRateTurnCaughtByAccelMagCheck) {
  for (std::size_t moving : {0u, 1u, 2u, 6u, 7u, 8u}) {
    GyroNullConfig c = config(100);
    c.max_accel_mag_peak_to_peak_codes = 200;
    GyroNullEstimator checked{c};
    c.max_accel_mag_peak_to_peak_codes = 0;
    GyroNullEstimator unchecked{c};
    State s = State::kCollecting;
    int k = 0;
    for (; k < 100 && s == State::kCollecting; ++k) {
      RawSample raw;
      raw.codes = {32000, 32000, 40000, 33000, 32768, 32768, 30000, 33000, 33000};
      raw.codes[moving] = static_cast<std::uint16_t>(raw.codes[moving] + 3 * k);  // a slow turn
      s = checked.add(raw);
      unchecked.add(raw);
    }
    EXPECT_EQ(s, State::kNotStill) << moving;
    EXPECT_EQ(k, 68) << moving;  // 3 * 67 = 201 > 200
    for (; k < 100; ++k) {
      RawSample raw;
      raw.codes = {32000, 32000, 40000, 33000, 32768, 32768, 30000, 33000, 33000};
      unchecked.add(raw);
    }
    EXPECT_EQ(unchecked.state(), State::kDone) << moving;
    EXPECT_EQ((*unchecked.null_q15())[0], 33000 << 15);
  }
  // A still board passes the check.
  GyroNullConfig c = config(50);
  c.max_accel_mag_peak_to_peak_codes = 10;
  GyroNullEstimator est{c};
  for (int k = 0; k < 50; ++k) {
    RawSample raw;
    raw.codes = {
        32000, static_cast<std::uint16_t>(32000 + k % 5), 40000, 33000, 32768, 32768, 30000,
        33000, static_cast<std::uint16_t>(33000 - k % 7)};
    est.add(raw);
  }
  EXPECT_EQ(est.state(), State::kDone);
  est.reset();
  EXPECT_EQ(est.stats().count, 0u);
}

TEST(GyroNull, FeedsCalibration) {
  CalibrationInput in;
  in.accel_max = {40000, 40000, 40000};
  in.accel_min = {24000, 24000, 24000};
  in.mag_max = {36000, 36000, 36000};
  in.mag_min = {30000, 30000, 30000};
  in.gyro_sensitivity_nv_per_dps = {670000, 670000, 670000};
  auto cal = compute_calibration(in);
  ASSERT_TRUE(cal.ok());
  GyroNullEstimator est{config(4)};
  for (std::uint16_t c : {31000, 31001, 31001, 31002}) est.add_gyro({c, 32000, 33000});
  auto n = est.null_q15();
  ASSERT_TRUE(n.ok());
  ASSERT_TRUE(set_gyro_null(*cal, *n).ok());
  RawSample raw;
  raw.codes = {32000, 32000, 40000, 31001, 32000, 33000, 33000, 33000, 33000};
  const CalibratedSample s = calibrate(*cal, raw);
  EXPECT_TRUE(s.clean());
  EXPECT_EQ(s.value[3], 0);
  EXPECT_EQ(s.value[4], 0);
  EXPECT_EQ(s.value[5], 0);
}

}  // namespace
}  // namespace ahrs
