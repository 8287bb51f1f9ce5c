// Scenario tests with the sensor simulator (GIVEN a trajectory and sensor errors, THEN bounds).
#include <gtest/gtest.h>

#include "sensor_sim.hpp"

using namespace ahrs::est;
using namespace ahrs::est::sim;

namespace {
const Eigen::Quaterniond kLevel = Eigen::Quaterniond::Identity();
}

TEST(Still, GivenStillNoisySensor_ThenKalmanFiltersDoNotDrift) {
  for (const char* name : {"mekf", "paper"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.3, -0.2, 0.25) * kDeg;
    };
    AnyFilter f = make_filter(name);
    const auto traj = still(quat_from_euler_zyx({5 * kDeg, -3 * kDeg, 40 * kDeg}));
    const RunStats r = run(f, sim, traj, 120.0, 20.0);
    EXPECT_TRUE(r.finite && r.unit) << name;
    // mekf estimates the bias; the paper filter has no bias state and lags by bias x its time
    // constant.
    EXPECT_LT(r.max_tilt_rad, (std::string(name) == "mekf" ? 0.5 : 1.5) * kDeg) << name;
    EXPECT_LT(r.max_heading_rad, 2.0 * kDeg) << name;
    EXPECT_TRUE(r.last.flags.initialised);
  }
}

TEST(Still, GivenWrongStart_ThenFiltersConvergeToTheTrueAttitude) {
  // The first sample comes from a very different attitude (yaw off by 120 deg, tilted 40 deg).
  for (const char* name : {"mekf", "paper"}) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const auto truth = still(quat_from_euler_zyx({2 * kDeg, 1 * kDeg, -30 * kDeg}));
    const auto wrong = still(quat_from_euler_zyx({40 * kDeg, -10 * kDeg, 90 * kDeg}));
    bool first = true;
    const RunStats r = run(f, sim, truth, 120.0, 100.0, [&](ImuSample& s) {
      if (first) {
        s = sim.sample(wrong, s.t_s);
        first = false;
      }
      return true;
    });
    EXPECT_LT(r.max_err_rad, 1.5 * kDeg) << name;
  }
}

TEST(Still, GivenGyroOnly_ThenBiasMakesItDriftLinearly) {
  SensorSim sim;
  sim.gyro_bias = [](double) -> Eigen::Vector3d { return Eigen::Vector3d(0, 0, 0.5) * kDeg; };
  AnyFilter f = make_filter("gyro");
  const RunStats r = run(f, sim, still(kLevel), 60.0, 0.0);
  EXPECT_NEAR(r.final_err_rad, 30.0 * kDeg, 2.0 * kDeg);  // 0.5 deg/s for 60 s
}

class ConstantRate : public ::testing::TestWithParam<int> {};

TEST_P(ConstantRate, GivenRotationAboutOneAxis_ThenErrorStaysSmall) {
  const int axis = GetParam();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  w(axis) = 30 * kDeg;
  const auto traj = constant_rate(quat_from_euler_zyx({0, 0, 20 * kDeg}), w);
  for (const char* name : {"mekf", "paper", "gyro"}) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const RunStats r = run(f, sim, traj, 36.0, 0.0);  // three full turns
    EXPECT_TRUE(r.finite && r.unit && r.yaw_in_range) << name << " axis " << axis;
    // gyro: an ideal noisy gyro; mekf: bias learning makes it lag a little at first.
    const double tol = std::string(name) == "paper" ? 15.0 : 3.0;
    EXPECT_LT(r.max_err_rad, tol * kDeg) << name << " axis " << axis;
  }
}

INSTANTIATE_TEST_SUITE_P(Axes, ConstantRate, ::testing::Values(0, 1, 2));

TEST(PitchSweep, GivenPitchThroughPlusMinus90_ThenNoNanUnitQuaternionNoDivergence) {
  // Pitch oscillates +-100 deg (through both singular points) for 60 s.
  const Trajectory traj = [](double t) {
    const double pitch = 100 * kDeg * std::sin(2 * kPi * t / 12.0);
    return Truth{quat_from_euler_zyx({0, pitch, 30 * kDeg}), Eigen::Vector3d::Zero()};
  };
  for (const char* name : {"mekf", "paper", "gyro"}) {
    SensorSim sim;
    AnyFilter f = make_filter(name);
    const RunStats r = run(f, sim, traj, 60.0, 0.0);
    EXPECT_TRUE(r.finite) << name;
    EXPECT_TRUE(r.unit) << name;
    EXPECT_TRUE(r.yaw_in_range) << name;
    EXPECT_LT(r.max_err_rad, (std::string(name) == "paper" ? 20.0 : 3.0) * kDeg) << name;
    EXPECT_LT(r.final_err_rad, 3.0 * kDeg) << name;
  }
}

TEST(YawWrap, GivenYawCrossingPlusMinus180_ThenHeadingStaysCorrect) {
  // Slow turn through +-180 and back: yaw 170 -> -170 (wrapped) -> 170.
  const Trajectory traj = [](double t) {
    const double yaw = 180 * kDeg + 25 * kDeg * std::sin(2 * kPi * t / 20.0);
    return Truth{quat_from_euler_zyx({3 * kDeg, -2 * kDeg, yaw}), Eigen::Vector3d::Zero()};
  };
  // A gyro bias of 0.4 deg/s about the vertical: only the magnetometer keeps the heading (the
  // gyro alone drifts by 24 deg in the minute).
  for (const char* name : {"mekf", "paper", "gyro"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d { return Eigen::Vector3d(0, 0, 0.4) * kDeg; };
    AnyFilter f = make_filter(name);
    const RunStats r = run(f, sim, traj, 60.0, 5.0);
    EXPECT_TRUE(r.yaw_in_range && r.finite) << name;
    if (std::string(name) == "gyro") {
      EXPECT_GT(r.max_heading_rad, 10.0 * kDeg);
    } else {
      EXPECT_LT(r.max_heading_rad, 3.0 * kDeg) << name;
    }
  }
}

TEST(GyroBias, GivenBiasStep_ThenMekfEstimatesItAndPaperKeepsRollPitch) {
  const Eigen::Vector3d step(1.0 * kDeg, -0.7 * kDeg, 0.5 * kDeg);
  // Slow manoeuvre with pauses: 20 s still, then gentle yaw/pitch motion.
  const Trajectory traj = [](double t) {
    const double m = t < 20 ? 0.0 : std::sin(2 * kPi * (t - 20) / 30.0);
    return Truth{quat_from_euler_zyx({10 * kDeg * m, 15 * kDeg * m, 60 * kDeg * m}),
                 Eigen::Vector3d::Zero()};
  };
  {
    SensorSim sim;
    sim.gyro_bias = [&](double t) -> Eigen::Vector3d {
      return t < 10 ? Eigen::Vector3d::Zero() : step;
    };
    AnyFilter f = make_filter("mekf");
    const RunStats r = run(f, sim, traj, 180.0, 120.0);
    EXPECT_LT((r.last.gyro_bias_radps - step).norm(), 0.1 * kDeg)
        << r.last.gyro_bias_radps.transpose() / kDeg;
    // The field in motion is trusted less (mag_heading_std_rad, chosen 2-fold on BROAD, where the
    // field differs from place to place) than in this clean simulation, so the transient of the
    // vertical bias step decays slowly (2.3 deg at worst with 1.7 rad; 1.5 deg with 0.8 rad).
    EXPECT_LT(r.max_err_rad, 2.5 * kDeg);
  }
  {
    SensorSim sim;
    sim.gyro_bias = [&](double t) -> Eigen::Vector3d {
      return t < 10 ? Eigen::Vector3d::Zero() : step;
    };
    AnyFilter f = make_filter("paper");
    const RunStats r = run(f, sim, traj, 180.0, 30.0);
    EXPECT_LT(r.max_tilt_rad, 4.0 * kDeg);  // no bias state: lags by bias x time constant
  }
}

TEST(MagDisturbance, GivenMagnetNearby_ThenMekfHeadingStaysBoundedAndFlagsIt) {
  // From 30 s to 60 s a magnet adds a field of 60 % of the earth's, pointing east.
  const Trajectory traj = [](double t) {
    return Truth{quat_from_euler_zyx({0, 0, 40 * kDeg * std::sin(2 * kPi * t / 25.0)}),
                 Eigen::Vector3d::Zero()};
  };
  auto disturb = [](double t) -> Eigen::Vector3d {
    return (t >= 30 && t < 60) ? Eigen::Vector3d(0, 0.3, 0) : Eigen::Vector3d::Zero();
  };
  SensorSim sim;
  sim.mag_disturbance_n = disturb;
  AnyFilter f = make_filter("mekf");
  bool flagged = false;
  double max_head = 0;
  run(f, sim, traj, 90.0, 0.0, [&](ImuSample& s) {
    const Estimate& e = f.estimate();
    if (s.t_s > 31 && s.t_s < 60 && e.flags.mag_disturbed) flagged = true;
    if (s.t_s > 10) {
      double h, tl;
      split_error(e.q_nb, traj(e.t_s).q_nb, h, tl);
      max_head = std::max(max_head, h);
    }
    return true;
  });
  EXPECT_TRUE(flagged);
  EXPECT_LT(max_head, 3.0 * kDeg);
  EXPECT_GT(f.counters().mag_rejected, 1000u);
  // The paper filter, with no rejection, is pulled off by the magnet (shows the test can fail).
  SensorSim sim2;
  sim2.mag_disturbance_n = disturb;
  AnyFilter p = make_filter("paper");
  const RunStats rp = run(p, sim2, traj, 60.0, 10.0);
  EXPECT_GT(rp.max_heading_rad, 15.0 * kDeg);
}

TEST(AccelPulses, GivenHorizontalAccelerationPulses_ThenMekfTiltStaysSmall) {
  // After 3 s at rest, 0.5 s pulses of 4 m/s^2 north then south every 4 s (a cart starting and
  // braking).
  const Trajectory traj = [](double t) {
    const double ph = std::fmod(t + 1.0, 4.0);
    const double a = t < 3.0 ? 0.0 : (ph < 0.5 ? 4.0 : (ph >= 2.0 && ph < 2.5 ? -4.0 : 0.0));
    return Truth{quat_from_euler_zyx({0, 0, 30 * kDeg}), Eigen::Vector3d(a, 0, 0)};
  };
  // A horizontal gyro bias (0.4 deg/s) that only the accelerometer can hold: the gyro alone
  // tilts by 20 deg in the minute.
  for (const char* name : {"mekf", "gyro"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.4, -0.3, 0.0) * kDeg;
    };
    AnyFilter f = make_filter(name);
    const RunStats r = run(f, sim, traj, 60.0, 5.0);
    if (std::string(name) == "gyro") {
      EXPECT_GT(r.max_tilt_rad, 10.0 * kDeg);
      continue;
    }
    EXPECT_LT(r.max_tilt_rad, 3.5 * kDeg);
    EXPECT_LT(r.max_heading_rad, 2.0 * kDeg);  // the accelerometer never moves heading
  }
}

// The paper's experiment (section 3.3, Fig. 6): a cart pushed once around a round flower bed on
// uneven ground. Radius 3 m, one loop in 60 s (yaw through +-180 deg), roll/pitch jitter of a few
// degrees from the ground, centripetal acceleration, gyro zero drift (bias 0.6 deg/s growing by
// 0.01 deg/s per s). Tolerances (total error after 5 s): mekf 3 deg, paper 8 deg (it has no
// bias state, so the drift drags it behind by bias x time constant); gyro-only beyond 20 deg at
// the end.
Trajectory cart_trajectory() {
  return [](double t) {
    const double period = 60.0, radius = 3.0;
    const double wz = 2 * kPi / period;
    const double yaw = -kPi / 2 + wz * t;
    const double roll =
        2.0 * kDeg * std::sin(2 * kPi * 0.7 * t) + 1.0 * kDeg * std::sin(2 * kPi * 1.9 * t);
    const double pitch =
        1.5 * kDeg * std::sin(2 * kPi * 0.5 * t + 1.0) + 0.8 * kDeg * std::sin(2 * kPi * 2.3 * t);
    // Centripetal acceleration v^2 / r toward the bed's centre: yaw grows, so the cart turns
    // right and the centre lies to its right, (-sin yaw, cos yaw, 0) in NED.
    const double ac = wz * wz * radius;
    const Eigen::Vector3d a_n(-ac * std::sin(yaw), ac * std::cos(yaw), 0);
    return Truth{quat_from_euler_zyx({roll, pitch, yaw}), a_n};
  };
}

TEST(CartExperiment, GivenFlowerBedLoop_ThenGyroDivergesAndKalmanFiltersDoNot) {
  const auto traj = cart_trajectory();
  auto drift = [](double t) -> Eigen::Vector3d {
    return Eigen::Vector3d(0.6, -0.5, 0.6) * kDeg * (1.0 + t / 60.0);
  };
  double gyro_final = 0;
  for (const char* name : {"gyro", "paper", "mekf"}) {
    SensorSim sim;
    sim.gyro_bias = drift;
    AnyFilter f = make_filter(name);
    const RunStats r = run(f, sim, traj, 60.0, 5.0);
    EXPECT_TRUE(r.finite && r.unit && r.yaw_in_range) << name;
    if (std::string(name) == "gyro") {
      gyro_final = r.final_err_rad;
      EXPECT_GT(r.final_err_rad, 20.0 * kDeg);
    } else {
      EXPECT_LT(r.max_err_rad, (std::string(name) == "mekf" ? 3.0 : 8.0) * kDeg) << name;
    }
  }
  EXPECT_GT(gyro_final, 0.0);
}
