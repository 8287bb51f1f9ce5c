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

/// A sensor turning at 0.2 rad/s about its vertical, with a filter run over its first 5 s.
struct Turning {
  explicit Turning(const char* name) : f(make_filter(name)) { run(f, sim, traj, 5.0, 0.0); }
  SensorSim sim;
  Trajectory traj = constant_rate(Eigen::Quaterniond::Identity(), {0, 0, 0.2});
  AnyFilter f;
};
}  // namespace

TEST(BadInput, GivenNanOrInfInAccelOrGyro_ThenSampleRejectedCountedAndStateUnchanged) {
  for (const char* name : kAll) {
    Turning turning(name);
    auto& [sim, traj, f] = turning;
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
  // A horizontal gyro bias (0.3 deg/s) that only the accelerometer holds: 9 deg of tilt in 30 s
  // for the gyro alone.
  for (const char* name : {"mekf", "paper", "gyro"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.3, -0.3, 0.0) * kDeg;
    };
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
    if (std::string(name) == "gyro") {  // uses no magnetometer after its start: nothing to count
      EXPECT_GT(r.max_tilt_rad, 5.0 * kDeg);
    } else {
      EXPECT_GT(f.counters().mag_ignored, 2900u) << name;
      EXPECT_LT(r.max_tilt_rad, (std::string(name) == "paper" ? 1.5 : 1.0) * kDeg) << name;
    }
  }
}

TEST(BadInput, GivenNoMagnetometerFromTheStart_ThenYawStartsAtZeroAndTiltIsRight) {
  // With a gyro bias of 0.3 deg/s on every axis, which the rest detection learns (the gyro alone
  // is 7 deg off after 20 s).
  for (const char* name : {"mekf", "gyro"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.3, -0.3, 0.3) * kDeg;
    };
    AnyFilter f = make_filter(name);
    const auto traj = still(quat_from_euler_zyx({10 * kDeg, 5 * kDeg, 0}));
    const RunStats r = run(f, sim, traj, 20.0, 5.0, [](ImuSample& s) {
      s.mag_valid = false;
      return true;
    });
    if (std::string(name) == "gyro") {
      EXPECT_GT(r.max_err_rad, 5.0 * kDeg);
    } else {
      EXPECT_LT(r.max_err_rad, 1.0 * kDeg);  // truth has yaw 0
      EXPECT_TRUE(r.last.flags.at_rest);
    }
  }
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

TEST(BadInput, GivenAbsurdFiniteValues_ThenRejectedCountedAndStateStaysFinite) {
  // A bit error or a unit mix-up: finite but physically impossible values (SampleBounds).
  for (const char* name : kAll) {
    Turning turning(name);
    auto& [sim, traj, f] = turning;
    const Estimate before = f.estimate();
    ImuSample bad = sim.sample(traj, 5.01);
    bad.gyro_radps.x() = 1e155;  // the repro of issue 9: one such row poisoned every later one
    EXPECT_TRUE(f.update(bad).flags.sample_rejected) << name;
    EXPECT_EQ(f.estimate().q_nb.coeffs(), before.q_nb.coeffs()) << name;
    bad = sim.sample(traj, 5.02);
    bad.accel_mps2.z() = -1e30;
    EXPECT_TRUE(f.update(bad).flags.sample_rejected) << name;
    bad = sim.sample(traj, 5.03);
    bad.gyro_radps.z() = -(SampleBounds::kGyroRadps * 1.01);
    EXPECT_TRUE(f.update(bad).flags.sample_rejected) << name;
    EXPECT_EQ(f.counters().rejected_range, 3u) << name;
    EXPECT_EQ(f.counters().rejected_nonfinite, 0u) << name;
    // A magnetometer beyond its bound is a 6-axis sample, not a rejected one.
    bad = sim.sample(traj, 5.04);
    bad.mag.y() = 1e300;
    const std::uint64_t ignored = f.counters().mag_ignored;
    EXPECT_FALSE(f.update(bad).flags.sample_rejected) << name;
    if (std::string(name) != "gyro") {
      EXPECT_EQ(f.counters().mag_ignored, ignored + 1) << name;
    }
    // Five more seconds, the samples' time continuing after 5.04 s.
    const RunStats r = run(
        f, sim, [&turning](double t) { return turning.traj(t + 5.05); }, 5.0, 0.0,
        [](ImuSample& s) {
          s.t_s += 5.05;
          return true;
        });
    EXPECT_TRUE(r.finite && r.unit) << name;
    EXPECT_LT(angle_between(f.estimate().q_nb, traj(10.05).q_nb), 3.0 * kDeg) << name;
  }
}

TEST(BadInput, GivenAllZeroAccelerometer_ThenNotAcceptedForInitialisation) {
  for (const char* name : kAll) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const auto traj = still(quat_from_euler_zyx({10 * kDeg, -20 * kDeg, 60 * kDeg}));
    for (int i = 0; i < 5; ++i) {
      ImuSample s = sim.sample(traj, 0.01 * i);
      s.accel_mps2.setZero();  // a stuck or unpowered accelerometer: no "down"
      const Estimate& e = f.update(s);
      EXPECT_FALSE(e.flags.initialised) << name;
      EXPECT_TRUE(e.flags.sample_rejected) << name;
    }
    EXPECT_EQ(f.counters().rejected_init, 5u) << name;
    EXPECT_EQ(f.counters().reinitialisations, 0u) << name;
    const Estimate& e = f.update(sim.sample(traj, 0.05));
    EXPECT_TRUE(e.flags.initialised && e.flags.reinitialised) << name;
    EXPECT_LT(angle_between(e.q_nb, traj(0.05).q_nb), 3.0 * kDeg) << name;
  }
}

TEST(BadInput, GivenAStateThatOverflows_ThenReinitialisedCountedAndNeverNonFinite) {
  // A process noise of 1e200 overflows every covariance to infinity within a few updates: the
  // filters must notice, re-initialise and count it rather than emit NaN.
  for (const char* name : kAll) {
    FilterConfig cfg;
    cfg.gyro_noise_radps_rthz = 1e200;
    cfg.gyro_noise_learning = false;
    SensorSim sim;
    AnyFilter f = make_filter(name, cfg);
    const RunStats r =
        run(f, sim, constant_rate(Eigen::Quaterniond::Identity(), {0.1, 0, 0.2}), 5.0, 0.0);
    EXPECT_TRUE(r.finite && r.unit) << name;
    EXPECT_TRUE(f.estimate().attitude_cov_rad2.allFinite()) << name;
    EXPECT_GT(f.counters().state_resets, 0u) << name;
  }
}
