// The offline smoother `mekf-smooth` (mekf_smoother.hpp) with the sensor simulator.
#include <gtest/gtest.h>

#include <limits>

#include "ahrs/est/mekf_smoother.hpp"
#include "sensor_sim.hpp"

using namespace ahrs::est;
using namespace ahrs::est::sim;

namespace {

struct Errors {
  double causal_max = 0, smooth_max = 0;
};

/// The causal mekf and the smoother over the same samples; maximum heading errors after `from_s`.
Errors run_both(SensorSim& sim, const Trajectory& traj, double duration_s, double from_s,
                MekfSmoother& sm) {
  MekfFilter causal;
  std::vector<double> t;
  Errors e;
  const int n = static_cast<int>(duration_s / sim.dt());
  for (int i = 0; i <= n; ++i) {
    const ImuSample s = sim.sample(traj, i * sim.dt());
    double h = 0, tilt = 0;
    split_error(causal.update(s).q_nb, traj(s.t_s).q_nb, h, tilt);
    if (s.t_s >= from_s) e.causal_max = std::max(e.causal_max, h);
    sm.add(s);
    t.push_back(s.t_s);
  }
  sm.smooth();
  for (std::size_t i = 0; i < sm.size(); ++i) {
    double h = 0, tilt = 0;
    split_error(sm.estimate(i).q_nb, traj(t[i]).q_nb, h, tilt);
    if (t[i] >= from_s) e.smooth_max = std::max(e.smooth_max, h);
  }
  return e;
}

}  // namespace

TEST(Smoother, GivenADisturbedFieldWhileTheBiasIsUnknown_ThenTheFutureCorrectsThePast) {
  // GIVEN a sensor that turns from the first sample (no rest to learn the bias), a 0.4 deg/s bias
  // about the vertical, a magnet carried from 10 s to 50 s, then 25 s of rest
  const Trajectory traj = [](double t) {
    const double m = t < 50 ? 1.0 : 0.0;
    return Truth{quat_from_euler_zyx({10 * kDeg * m * std::sin(t), 8 * kDeg * m * std::cos(0.7 * t),
                                      60 * kDeg * m * std::sin(0.25 * t)}),
                 Eigen::Vector3d::Zero()};
  };
  SensorSim sim;
  sim.gyro_bias = [](double) -> Eigen::Vector3d { return Eigen::Vector3d(0, 0, 0.4) * kDeg; };
  sim.mag_disturbance_b = [](double t) -> Eigen::Vector3d {
    return t >= 10 && t < 50 ? Eigen::Vector3d(0.15, -0.1, 0.05) : Eigen::Vector3d::Zero();
  };
  MekfSmoother sm;
  const Errors e = run_both(sim, traj, 75.0, 2.0, sm);
  // THEN the smoother's worst heading error is at most half the causal filter's, which drifted
  // with the unknown bias while the field was rejected
  EXPECT_GT(e.causal_max, 2.0 * kDeg);
  EXPECT_LT(e.smooth_max, 0.5 * e.causal_max)
      << e.smooth_max / kDeg << " vs " << e.causal_max / kDeg << " deg";
}

TEST(Smoother, GivenRejectedSamples_ThenOneEstimatePerSampleCarryingThePrevious) {
  SensorSim sim;
  MekfSmoother sm;
  const auto traj = constant_rate(Eigen::Quaterniond::Identity(), {0, 0, 0.3});
  for (int i = 0; i < 1000; ++i) {
    ImuSample s = sim.sample(traj, i * 0.01);
    if (i == 500) s.gyro_radps.x() = std::numeric_limits<double>::quiet_NaN();
    sm.add(s);
  }
  EXPECT_EQ(sm.size(), 1000u);
  EXPECT_EQ(sm.counters().rejected_nonfinite, 1u);
  const Estimate before = sm.estimate(700);  // before smooth(): the forward estimate
  sm.smooth();
  EXPECT_TRUE(sm.estimate(500).flags.sample_rejected);
  EXPECT_EQ(sm.estimate(500).q_nb.coeffs(), sm.estimate(499).q_nb.coeffs());
  EXPECT_LT(angle_between(sm.estimate(700).q_nb, traj(7.0).q_nb), 1.0 * kDeg);
  EXPECT_LT(angle_between(before.q_nb, traj(7.0).q_nb), 3.0 * kDeg);
  for (std::size_t i = 0; i < sm.size(); ++i) {
    ASSERT_TRUE(sm.estimate(i).q_nb.coeffs().allFinite()) << i;
  }
}
