// The pipeline's record builder alone: calibrated input and its flags, estimate flags, the
// attitude in the output frame.
#include <gtest/gtest.h>

#include <cmath>

#include "ahrs/io/record_builder.hpp"
#include "io_test_util.hpp"

namespace ahrs::io {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(RecordBuilder, FilterInputIsTheCalibratedSampleWithItsFlags) {
  const cal::HostCalibration cal = test::host_calibration(true);
  const FilterInput level = filter_input(cal, test::level_sample(), 12.5);
  EXPECT_EQ(level.sample.t_s, 12.5);
  EXPECT_NEAR(level.sample.accel_mps2.z(), -9.81, 0.01);  // FRD, at rest: -g along z
  EXPECT_TRUE(level.sample.mag_valid);
  EXPECT_EQ(level.flags, 0u);

  RawSample railed = test::level_sample();
  railed[Channel::kMagY] = 65535;
  const FilterInput r = filter_input(cal, railed, 0.0);
  EXPECT_FALSE(r.sample.mag_valid);  // a railed magnetometer is not used
  EXPECT_TRUE(r.flags & kFlagRailed);

  RawSample accel_railed = test::level_sample();
  accel_railed[Channel::kAccelX] = 0;
  EXPECT_TRUE(filter_input(cal, accel_railed, 0.0).sample.mag_valid);

  const cal::HostCalibration no_null = test::host_calibration(false);
  EXPECT_TRUE(filter_input(no_null, test::level_sample(), 0.0).flags & kFlagNullNominal);
}

TEST(RecordBuilder, EveryEstimateFlagHasItsRecordBit) {
  const struct {
    bool est::Flags::*member;
    std::uint32_t bit;
  } map[] = {
      {&est::Flags::initialised, kFlagInitialised},
      {&est::Flags::at_rest, kFlagAtRest},
      {&est::Flags::mag_disturbed, kFlagMagDisturbed},
      {&est::Flags::accel_rejected, kFlagAccelRejected},
      {&est::Flags::gated, kFlagGated},
      {&est::Flags::reinitialised, kFlagReinitialised},
      {&est::Flags::sample_rejected, kFlagSampleRejected},
      {&est::Flags::mag_used, kFlagMagUsed},
  };
  EXPECT_EQ(estimate_flags(est::Flags{}), 0u);
  for (const auto& m : map) {
    est::Flags f;
    f.*(m.member) = true;
    EXPECT_EQ(estimate_flags(f), m.bit);
  }
}

TEST(RecordBuilder, AttitudeIsNormalisedWithPositiveWInTheOutputFrame) {
  est::Estimate e;
  // Yaw 30 deg (NED), given with w < 0 and not normalised.
  const double h = 30.0 * kPi / 360.0;
  e.q_nb = Eigen::Quaterniond(-2.0 * std::cos(h), 0, 0, -2.0 * std::sin(h));
  e.gyro_bias_radps = Eigen::Vector3d(0.1, 0.2, 0.3);
  e.attitude_cov_rad2 = Eigen::Matrix3d::Identity() * 1e-4;
  AttitudeRecord ned;
  set_attitude(e, NavFrame::kNed, ned);
  EXPECT_GT(ned.q[0], 0.0);
  EXPECT_NEAR(ned.q[0] * ned.q[0] + ned.q[3] * ned.q[3], 1.0, 1e-12);
  EXPECT_NEAR(ned.euler_deg[2], 30.0, 1e-9);
  EXPECT_EQ(ned.gyro_bias_radps[2], 0.3);
  EXPECT_NEAR(ned.attitude_std_deg, std::sqrt(3e-4) * 180.0 / kPi, 1e-12);

  AttitudeRecord enu;
  set_attitude(e, NavFrame::kEnu, enu);
  EXPECT_NEAR(enu.euler_deg[2], 60.0, 1e-9);  // heading 30 deg east of north: 60 deg from east
  EXPECT_GE(enu.q[0], 0.0);
}

}  // namespace
}  // namespace ahrs::io
