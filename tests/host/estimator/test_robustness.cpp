// Input robustness: NaN/inf, non-increasing time, lost samples, long gaps, missing magnetometer.
#include <gtest/gtest.h>

#include <limits>

#include "sensor_sim.hpp"

using namespace ahrs::est;
using namespace ahrs::est::sim;

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const char* const kAll[] = {"mekf", "paper", "gyro"};
}  // namespace

TEST(BadInput, GivenNanOrInfInAccelOrGyro_ThenSampleRejectedCountedAndStateUnchanged) {
  for (const char* name : kAll) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const auto traj = constant_rate(Eigen::Quaterniond::Identity(), {0, 0, 0.2});
    run(f, sim, traj, 5.0, 0.0);
    const Estimate before = f.estimate();
    ImuSample bad = sim.sample(traj, 5.01);
    bad.accel_mps2.x() = kNan;
    const Estimate& e1 = f.update(bad);
    EXPECT_TRUE(e1.flags.sample_rejected) << name;
    EXPECT_EQ(e1.q_nb.coeffs(), before.q_nb.coeffs()) << name;
    EXPECT_EQ(e1.t_s, before.t_s) << name;
    bad = sim.sample(traj, 5.02);
    bad.gyro_radps.z() = kInf;
    EXPECT_TRUE(f.update(bad).flags.sample_rejected) << name;
    EXPECT_EQ(f.counters().rejected_nonfinite, 2u) << name;
    // The next good sample integrates over the whole step since the last good one.
    const Estimate& e2 = f.update(sim.sample(traj, 5.03));
    EXPECT_FALSE(e2.flags.sample_rejected);
    EXPECT_LT(angle_between(e2.q_nb, traj(5.03).q_nb), 2.0 * kDeg) << name;
    EXPECT_TRUE(e2.q_nb.coeffs().allFinite());
  }
}

TEST(BadInput, GivenNonIncreasingOrNanTime_ThenSampleIgnoredAndCounted) {
  for (const char* name : kAll) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const auto traj = still(Eigen::Quaterniond::Identity());
    run(f, sim, traj, 1.0, 0.0);
    const Eigen::Quaterniond q = f.estimate().q_nb;
    ImuSample s = sim.sample(traj, 1.0);  // same time again: dt = 0
    s.gyro_radps = {5, 5, 5};             // would turn the attitude a lot if integrated
    EXPECT_TRUE(f.update(s).flags.sample_rejected) << name;
    s.t_s = 0.5;  // back in time
    EXPECT_TRUE(f.update(s).flags.sample_rejected) << name;
    s.t_s = kNan;
    EXPECT_TRUE(f.update(s).flags.sample_rejected) << name;
    EXPECT_EQ(f.counters().rejected_time, 3u) << name;
    EXPECT_EQ(f.estimate().q_nb.coeffs(), q.coeffs()) << name;
  }
}

TEST(BadInput, GivenNanOrZeroOrInvalidMagnetometer_ThenSixAxisSampleAndTiltKept) {
  for (const char* name : {"mekf", "paper"}) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const auto traj = still(quat_from_euler_zyx({4 * kDeg, -6 * kDeg, 70 * kDeg}));
    int i = 0;
    const RunStats r = run(f, sim, traj, 30.0, 10.0, [&](ImuSample& s) {
      switch (i++ % 3) {
        case 0:
          s.mag.x() = kNan;
          break;
        case 1:
          s.mag.setZero();
          break;
        default:
          s.mag_valid = false;
          break;
      }
      return true;
    });
    EXPECT_TRUE(r.finite) << name;
    EXPECT_LT(r.max_tilt_rad, 1.0 * kDeg) << name;
    EXPECT_GT(f.counters().mag_ignored, 2900u) << name;
  }
}

TEST(BadInput, GivenNoMagnetometerFromTheStart_ThenYawStartsAtZeroAndTiltIsRight) {
  SensorSim sim;
  AnyFilter f = make_filter("mekf");
  const auto traj = still(quat_from_euler_zyx({10 * kDeg, 5 * kDeg, 0}));
  const RunStats r = run(f, sim, traj, 20.0, 5.0, [](ImuSample& s) {
    s.mag_valid = false;
    return true;
  });
  EXPECT_LT(r.max_err_rad, 1.0 * kDeg);  // truth has yaw 0
}

TEST(LostSamples, GivenThirtyPercentDroppedSamples_ThenAccuracyIsKept) {
  const auto traj = [](double t) {
    return Truth{quat_from_euler_zyx({20 * kDeg * std::sin(t), 10 * kDeg * std::cos(0.7 * t),
                                      kPi * std::sin(0.2 * t)}),
                 Eigen::Vector3d::Zero()};
  };
  for (const char* name : {"mekf", "gyro"}) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    // A dropped sample is a step twice as long; the gyro rate of the next sample is the rate over
    // its own (last) interval, so the integration error grows with the step only slightly.
    const RunStats r = run(f, sim, traj, 60.0, 5.0, [&](ImuSample&) { return u(rng) > 0.3; });
    EXPECT_LT(r.max_err_rad, 3.0 * kDeg) << name;
    EXPECT_EQ(f.counters().gaps, 0u) << name;
  }
}

TEST(TimeGap, GivenGapLongerThanMaxGap_ThenFilterReinitialisesFromAccelAndMag) {
  for (const char* name : kAll) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const auto a = still(quat_from_euler_zyx({0, 0, 10 * kDeg}));
    const auto b = still(quat_from_euler_zyx({20 * kDeg, -15 * kDeg, -100 * kDeg}));
    run(f, sim, a, 10.0, 0.0);
    // 3 s without samples (max_gap_s = 0.5), during which the sensor was turned over.
    const Estimate& e = f.update(sim.sample(b, 13.0));
    EXPECT_TRUE(e.flags.reinitialised) << name;
    EXPECT_EQ(f.counters().gaps, 1u) << name;
    EXPECT_EQ(f.counters().reinitialisations, 2u) << name;
    EXPECT_LT(angle_between(e.q_nb, b(13.0).q_nb), 4.0 * kDeg) << name;  // one noisy sample
    // A gap below max_gap_s is integrated, not re-initialised.
    const Estimate& e2 = f.update(sim.sample(b, 13.4));
    EXPECT_FALSE(e2.flags.reinitialised) << name;
    EXPECT_EQ(f.counters().gaps, 1u) << name;
  }
}

TEST(Reset, GivenRunningFilter_ThenResetReturnsToUninitialised) {
  for (const char* name : kAll) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    run(f, sim, still(Eigen::Quaterniond::Identity()), 2.0, 0.0);
    f.reset();
    EXPECT_FALSE(f.estimate().flags.initialised) << name;
    EXPECT_EQ(f.counters().samples, 0u) << name;
    f.update(sim.sample(still(Eigen::Quaterniond::Identity()), 0.0));
    EXPECT_TRUE(f.estimate().flags.reinitialised) << name;
  }
}
