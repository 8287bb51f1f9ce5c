// Frame conventions: Euler ZYX (paper eqs 5-7, arcsin), NED <-> ENU (BROAD), accel/mag start-up.
#include <gtest/gtest.h>

#include <random>

#include "ahrs/est/filters.hpp"
#include "ahrs/est/frames.hpp"
#include "sensor_sim.hpp"

using namespace ahrs::est;
using ahrs::est::sim::kDeg;

TEST(Frames, GivenAnglesOutsideRange_ThenWrapPiMapsToHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_pi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_pi(-kPi), kPi);
  EXPECT_NEAR(wrap_pi(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(wrap_pi(-7.0), -7.0 + 2 * kPi, 1e-12);
  EXPECT_NEAR(wrap_pi(0.3), 0.3, 1e-15);
}

TEST(Frames, GivenEulerAngles_ThenQuaternionRoundTripsAndMatchesZyxRotation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d rpy(u(rng) * kPi, u(rng) * 1.5, u(rng) * kPi);
    const Eigen::Quaterniond q = quat_from_euler_zyx(rpy);
    const Eigen::Vector3d back = euler_zyx(q);
    EXPECT_NEAR(wrap_pi(back.x() - rpy.x()), 0.0, 1e-9);
    EXPECT_NEAR(back.y(), rpy.y(), 1e-9);
    EXPECT_NEAR(wrap_pi(back.z() - rpy.z()), 0.0, 1e-9);
  }
  // Yaw 90 deg (nose east): body x maps to NED east.
  const Eigen::Vector3d x_n = quat_from_euler_zyx({0, 0, 90 * kDeg}) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x_n - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  // Pitch up 30 deg: the nose points up, i.e. negative NED z.
  const Eigen::Vector3d nose = quat_from_euler_zyx({0, 30 * kDeg, 0}) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(nose.z(), -0.5, 1e-12);
}

TEST(Frames, GivenLevelNorthFacingBody_ThenEnuQuaternionMapsForwardToNorthAndDownToMinusUp) {
  const Eigen::Quaterniond q_enu = ned_to_enu(Eigen::Quaterniond::Identity());
  EXPECT_NEAR((q_enu * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  EXPECT_NEAR((q_enu * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  EXPECT_NEAR((q_enu * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX()).norm(), 0, 1e-12);
}

TEST(Frames, GivenRandomAttitudes_ThenEnuConversionEqualsBroadFormulaAndRoundTrips) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = std::sqrt(0.5);
  const Eigen::Quaterniond c(0, h, h, 0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Quaterniond q_ned =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Eigen::Quaterniond q_enu = ned_to_enu(q_ned);
    const Eigen::Quaterniond broad = c.inverse() * q_ned;  // README: [0,1/sqrt2,1/sqrt2,0]^-1 (x) q
    EXPECT_NEAR(sim::angle_between(q_enu, broad), 0.0, 1e-6);
    EXPECT_GE(q_enu.w(), 0.0);
    // A NED vector and its ENU image agree: v_enu = (v_e, v_n, -v_d).
    const Eigen::Vector3d v_b(u(rng), u(rng), u(rng));
    const Eigen::Vector3d v_n = q_ned * v_b, v_e = q_enu * v_b;
    EXPECT_NEAR((v_e - Eigen::Vector3d(v_n.y(), v_n.x(), -v_n.z())).norm(), 0.0, 1e-12);
    EXPECT_NEAR(sim::angle_between(enu_to_ned(q_enu), q_ned), 0.0, 1e-6);  // acos near 1
  }
}

TEST(Frames, GivenAccelAndMagAtAnyAttitude_ThenStartUpAttitudeIsRecovered) {
  // No assumption about which body axis is down: random attitudes over the whole sphere.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d m_n(0.25, 0.0, 0.43);  // north and down, dip 60 deg
  for (int i = 0; i < 200; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d ct = q.toRotationMatrix().transpose();
    const Eigen::Vector3d f_b = ct * Eigen::Vector3d(0, 0, -9.81), m_b = ct * m_n;
    EXPECT_LT(sim::angle_between(attitude_from_accel_mag(f_b, m_b, true, 0.0), q), 1e-9);
    // Without a magnetometer, the tilt is right and the yaw is 0.
    const Eigen::Quaterniond q6 = attitude_from_accel_mag(f_b, m_b, false, 0.0);
    EXPECT_LT(((q6 * f_b) - Eigen::Vector3d(0, 0, -9.81)).norm(), 1e-9);
    if (std::abs(euler_zyx(q6).y()) < 80 * kDeg) {
      EXPECT_NEAR(euler_zyx(q6).z(), 0.0, 1e-9);
    }
  }
  // Declination: true heading = magnetic heading + declination.
  const Eigen::Quaterniond qd = attitude_from_accel_mag({0, 0, -9.81}, m_n, true, 10 * kDeg);
  EXPECT_NEAR(euler_zyx(qd).z(), 10 * kDeg, 1e-12);
  // Degenerate input gives identity, not NaN.
  EXPECT_TRUE(attitude_from_accel_mag(Eigen::Vector3d::Zero(), m_n, true, 0).coeffs().allFinite());
}

TEST(AnyFilterNames, GivenNames_ThenKnownOnesAreMadeAndUnknownRefused) {
  const auto names = AnyFilter::names();
  ASSERT_EQ(names.size(), 3u);
  EXPECT_EQ(names[0], AnyFilter::kDefaultName);
  for (auto n : names) {
    auto f = AnyFilter::make(n);
    ASSERT_TRUE(f.has_value()) << n;
    EXPECT_EQ(f->name(), n);
  }
  EXPECT_FALSE(AnyFilter::make("kalman").has_value());
  EXPECT_FALSE(AnyFilter::make("").has_value());
}
