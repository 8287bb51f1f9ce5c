// BROAD's error metric (ahrs/eval/broad_metric.hpp) on constructed quaternions.
#include "ahrs/eval/broad_metric.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "ahrs/eval/broad.hpp"

namespace ahrs::eval {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle_deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized()));
}

/// Uniformly random attitudes, from a fixed seed (Shoemake's method).
std::vector<Eigen::Quaterniond> random_attitudes(int n) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Quaterniond> out;
  for (int i = 0; i < n; ++i) {
    const double u1 = u(rng), u2 = u(rng) * 2 * std::numbers::pi,
                 u3 = u(rng) * 2 * std::numbers::pi;
    out.emplace_back(std::sqrt(1 - u1) * std::sin(u2), std::sqrt(1 - u1) * std::cos(u2),
                     std::sqrt(u1) * std::sin(u3), std::sqrt(u1) * std::cos(u3));
  }
  return out;
}

TEST(BroadMetric, IdenticalAttitudesHaveZeroError) {
  for (const Eigen::Quaterniond& q : random_attitudes(20)) {
    const AttitudeError e = attitude_error(q, q);
    EXPECT_NEAR(e.total_rad, 0.0, 1e-7);
    EXPECT_NEAR(e.heading_rad, 0.0, 1e-7);
    EXPECT_NEAR(e.inclination_rad, 0.0, 1e-7);
  }
}

TEST(BroadMetric, YawErrorAboutEarthVerticalIsPureHeading) {
  // GIVEN q_est = rotation of 10 deg about the earth z axis applied after the truth
  for (const Eigen::Quaterniond& gt : random_attitudes(20)) {
    const Eigen::Quaterniond est = about(Eigen::Vector3d::UnitZ(), 10.0) * gt;
    const AttitudeError e = attitude_error(est, gt);
    // THEN heading = total = 10 deg, inclination 0
    EXPECT_NEAR(e.heading_rad / kDeg, 10.0, 1e-9);
    EXPECT_NEAR(e.total_rad / kDeg, 10.0, 1e-9);
    EXPECT_NEAR(e.inclination_rad / kDeg, 0.0, 1e-6);
  }
}

TEST(BroadMetric, TiltErrorAboutHorizontalAxisIsPureInclination) {
  for (const Eigen::Quaterniond& gt : random_attitudes(20)) {
    const Eigen::Quaterniond est = about(Eigen::Vector3d(1.0, -2.0, 0.0), 5.0) * gt;
    const AttitudeError e = attitude_error(est, gt);
    EXPECT_NEAR(e.inclination_rad / kDeg, 5.0, 1e-9);
    EXPECT_NEAR(e.total_rad / kDeg, 5.0, 1e-9);
    EXPECT_NEAR(e.heading_rad / kDeg, 0.0, 1e-9);
  }
}

TEST(BroadMetric, CombinedErrorSplitsIntoHeadingAndInclination) {
  // q_diff = qz(h) (x) q_horizontal(i): w^2 + z^2 = cos^2(i/2), z/w = tan(h/2) exactly.
  const double h = 25.0, i = 7.0;
  const Eigen::Quaterniond diff =
      about(Eigen::Vector3d::UnitZ(), h) * about(Eigen::Vector3d(0.3, 1.0, 0.0), i);
  for (const Eigen::Quaterniond& gt : random_attitudes(10)) {
    const AttitudeError e = attitude_error(diff * gt, gt);
    EXPECT_NEAR(e.heading_rad / kDeg, h, 1e-9);
    EXPECT_NEAR(e.inclination_rad / kDeg, i, 1e-9);
    const double total = 2.0 * std::acos(std::cos(h * kDeg / 2) * std::cos(i * kDeg / 2));
    EXPECT_NEAR(e.total_rad, total, 1e-12);
    EXPECT_GT(e.total_rad / kDeg, h);  // a combined error is larger than either part
  }
}

TEST(BroadMetric, ErrorIsExpressedInTheEarthFrameNotTheBody) {
  // GIVEN the truth pitched so that the body z axis lies horizontal (rotated 90 deg about
  // earth x), and an estimate off by 10 deg about the BODY z axis
  const Eigen::Quaterniond gt = about(Eigen::Vector3d::UnitX(), 90.0);
  const Eigen::Quaterniond est = gt * about(Eigen::Vector3d::UnitZ(), 10.0);
  const AttitudeError e = attitude_error(est, gt);
  // THEN the error axis is horizontal in the earth frame: pure inclination, no heading
  EXPECT_NEAR(e.inclination_rad / kDeg, 10.0, 1e-9);
  EXPECT_NEAR(e.heading_rad / kDeg, 0.0, 1e-9);
}

TEST(BroadMetric, SignAndScaleOfQuaternionsDoNotMatter) {
  const Eigen::Quaterniond gt = random_attitudes(1)[0];
  const Eigen::Quaterniond est = about(Eigen::Vector3d(1, 1, 1), 30.0) * gt;
  const AttitudeError ref = attitude_error(est, gt);
  Eigen::Quaterniond neg(-est.w(), -est.x(), -est.y(), -est.z());
  Eigen::Quaterniond scaled(3 * gt.w(), 3 * gt.x(), 3 * gt.y(), 3 * gt.z());
  const AttitudeError e = attitude_error(neg, scaled);
  EXPECT_NEAR(e.total_rad, ref.total_rad, 1e-12);
  EXPECT_NEAR(e.heading_rad, ref.heading_rad, 1e-12);
  EXPECT_NEAR(e.inclination_rad, ref.inclination_rad, 1e-12);
  EXPECT_NEAR(ref.total_rad / kDeg, 30.0, 1e-9);
}

TEST(BroadMetric, HalfTurnHeadingIsDefined) {
  const Eigen::Quaterniond gt = Eigen::Quaterniond::Identity();
  // A half turn about the vertical with w = 0 exactly: all heading.
  const AttitudeError about_z = attitude_error(Eigen::Quaterniond(0.0, 0.0, 0.0, 1.0), gt);
  EXPECT_NEAR(about_z.heading_rad / kDeg, 180.0, 1e-9);
  EXPECT_NEAR(about_z.inclination_rad, 0.0, 1e-9);
  // A half turn about a horizontal axis, w = z = 0 exactly: no heading at all, all inclination
  // (atan(z / w) would give NaN here, 0 / 0).
  const AttitudeError about_x = attitude_error(Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0), gt);
  EXPECT_EQ(about_x.heading_rad, 0.0);
  EXPECT_NEAR(about_x.inclination_rad / kDeg, 180.0, 1e-9);
  EXPECT_NEAR(about_x.total_rad / kDeg, 180.0, 1e-9);
}

TEST(BroadMetric, NonFiniteOrZeroQuaternionGivesNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(
      attitude_error(Eigen::Quaterniond(nan, 0, 0, 0), Eigen::Quaterniond::Identity()).total_rad));
  EXPECT_TRUE(std::isnan(
      attitude_error(Eigen::Quaterniond::Identity(), Eigen::Quaterniond(0, 0, 0, 0)).heading_rad));
}

TEST(RmseAccumulator, RootMeanSquareInDegreesRefusingNaN) {
  RmseAccumulator acc;
  EXPECT_TRUE(std::isnan(acc.result().total));
  EXPECT_TRUE(acc.add({3 * kDeg, 0.0, 3 * kDeg}));
  EXPECT_TRUE(acc.add({4 * kDeg, 4 * kDeg, 0.0}));
  EXPECT_FALSE(acc.add({std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}));
  const RmseDeg r = acc.result();
  EXPECT_EQ(r.samples, 2u);
  EXPECT_EQ(acc.rejected(), 1u);
  EXPECT_NEAR(r.total, std::sqrt((9.0 + 16.0) / 2.0), 1e-12);
  EXPECT_NEAR(r.heading, std::sqrt(16.0 / 2.0), 1e-12);
  EXPECT_NEAR(r.inclination, std::sqrt(9.0 / 2.0), 1e-12);
}

TEST(MeanRmse, PlainMeanOfTrials) {
  std::vector<TrialScore> s(2);
  s[0].rmse = {1.0, 2.0, 3.0, 10};
  s[1].rmse = {3.0, 4.0, 5.0, 30};
  const RmseDeg m = mean_rmse(s);
  EXPECT_DOUBLE_EQ(m.total, 2.0);
  EXPECT_DOUBLE_EQ(m.heading, 3.0);
  EXPECT_DOUBLE_EQ(m.inclination, 4.0);
  EXPECT_TRUE(std::isnan(mean_rmse(std::span<const TrialScore>{}).total));
}

TEST(PublishedResults, TheReadmeFigures) {
  const auto p = published_results();
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[0].filter, "VQF");
  EXPECT_DOUBLE_EQ(p[0].mean.total, 3.03);
  EXPECT_DOUBLE_EQ(p[0].mean.heading, 2.89);
  EXPECT_DOUBLE_EQ(p[0].mean.inclination, 0.76);
  EXPECT_EQ(p[4].filter, "Fusion");
  EXPECT_DOUBLE_EQ(p[4].mean.total, 13.63);
}

}  // namespace
}  // namespace ahrs::eval
