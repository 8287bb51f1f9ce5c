// The failure classes of the held-out BROAD trials (issue 9), reproduced with the sensor
// simulator: fast rotation with rest breaks and a gyro scale error, a magnet carried by the
// sensor while it turns, continuous motion without rest, tapping. GIVEN/THEN as elsewhere.
#include <gtest/gtest.h>

#include <vector>

#include "ahrs/est/mekf_filter.hpp"
#include "sensor_sim.hpp"

using namespace ahrs::est;
using namespace ahrs::est::sim;

namespace {

/// Rotation about a fixed body axis with a sin^2 rate envelope from 0 to `peak` and back over
/// `duration_s`: the angle turned after `tau` s of it.
double burst_angle(double tau, double duration_s, double peak_radps) {
  const double t = std::clamp(tau, 0.0, duration_s);
  return peak_radps * (t / 2.0 - duration_s / (4.0 * kPi) * std::sin(2.0 * kPi * t / duration_s));
}

struct Burst {
  double start_s;
  double duration_s;
  Eigen::Vector3d axis_b;  // unit, body frame
};

/// Rest, then rotation bursts (up to 1500 deg/s) each followed by a rest; the attitude is the
/// composition of every burst's rotation so far.
Trajectory fast_rotation(const std::vector<Burst>& bursts) {
  return [bursts](double t) {
    Eigen::Quaterniond q = quat_from_euler_zyx({2 * kDeg, -3 * kDeg, 50 * kDeg});
    for (const Burst& b : bursts) {
      const double a = burst_angle(t - b.start_s, b.duration_s, 1500 * kDeg);
      q = q * quat_exp(b.axis_b * a);
    }
    return Truth{q.normalized(), Eigen::Vector3d::Zero()};
  };
}

double heading_error(const Estimate& e, const Eigen::Quaterniond& truth) {
  double h = 0, tilt = 0;
  split_error(e.q_nb, truth, h, tilt);
  return h;
}

}  // namespace

TEST(FastRotation, GivenBurstsTo1500DegPerSecondAndScaleError_ThenHeadingBackWithin15sOfRest) {
  // GIVEN bursts to 1500 deg/s about several axes with 30 s rests between, a 0.3 % scale error of
  // the gyro's z axis and a magnetometer that lags the gyro by 10 ms (the BROAD sensor's lag)
  const std::vector<Burst> bursts = {{20.0, 10.0, Eigen::Vector3d::UnitZ()},
                                     {60.0, 10.0, Eigen::Vector3d(1, 0, 1).normalized()},
                                     {100.0, 10.0, Eigen::Vector3d(0, 1, 2).normalized()}};
  const Trajectory traj = fast_rotation(bursts);
  for (const char* name : {"mekf", "gyro"}) {
    SimConfig sc;
    sc.rate_hz = 200.0;
    sc.gyro_scale_error = Eigen::Vector3d(0, 0, 0.003);
    sc.mag_delay_s = 0.010;
    SensorSim sim(sc);
    AnyFilter f = make_filter(name);
    std::vector<double> at_15s(bursts.size(), 0.0);
    const RunStats r = run(f, sim, traj, 140.0, 0.0, [&](ImuSample& s) {
      for (std::size_t i = 0; i < bursts.size(); ++i) {
        const double rest_start = bursts[i].start_s + bursts[i].duration_s;
        if (std::abs(s.t_s - (rest_start + 15.0)) < 0.5 * sim.dt()) {
          at_15s[i] = heading_error(f.estimate(), traj(f.estimate().t_s).q_nb);
        }
      }
      return true;
    });
    EXPECT_TRUE(r.finite && r.unit && r.yaw_in_range) << name;
    // THEN 15 s into each rest the heading is back within 1 deg of the truth (the gyro alone
    // keeps the scale error's 20 deg)
    if (std::string(name) == "mekf") {
      for (std::size_t i = 0; i < bursts.size(); ++i) {
        EXPECT_LT(at_15s[i], 1.0 * kDeg) << "after burst " << i;
      }
    } else {
      EXPECT_GT(std::max({at_15s[0], at_15s[1], at_15s[2]}), 5.0 * kDeg);
    }
  }
}

TEST(GyroScale, GivenAScaleErrorWhileTurning_ThenTheScaleStateLearnsItAndTheHeadingHolds) {
  // GIVEN a gyro whose z axis reads 0.4 % high and a level sensor that turns about it in bursts
  // to 180 deg/s (450 deg each, 5 s) with 5 s rests between, for three minutes: 8100 deg, which
  // the scale error alone turns into 32 deg of heading. (At a constant rate a scale error looks
  // like a bias; the rests pin the bias.)
  const double peak = 180 * kDeg;
  const Trajectory traj = [=](double t) {
    const double cycle = std::floor(t / 10.0), tau = std::min(t - 10.0 * cycle, 5.0);
    const double per_burst = peak * 2.5;  // the integral of peak sin^2(pi tau / 5) over 5 s
    const double yaw =
        cycle * per_burst + peak * (tau / 2 - 5.0 / (4 * kPi) * std::sin(2 * kPi * tau / 5.0));
    return Truth{quat_from_euler_zyx({0, 0, yaw}), Eigen::Vector3d::Zero()};
  };
  double max_head[2] = {0, 0};
  double learned_z = 0;
  for (const bool with_scale : {true, false}) {
    SimConfig sc;
    sc.gyro_scale_error = Eigen::Vector3d(0, 0, 0.004);
    SensorSim sim(sc);
    FilterConfig cfg;
    cfg.gyro_scale_estimation = with_scale;
    MekfFilter f(cfg);
    const int n = static_cast<int>(180.0 / sim.dt());
    for (int i = 0; i <= n; ++i) {
      const double t = i * sim.dt();
      const Estimate& e = f.update(sim.sample(traj, t));
      if (t > 60.0) {
        max_head[with_scale ? 0 : 1] =
            std::max(max_head[with_scale ? 0 : 1], heading_error(e, traj(t).q_nb));
      }
    }
    if (with_scale) learned_z = f.gyro_scale_correction().z();
  }
  std::printf("scale learned %.5f (true %.5f); heading after 60 s: %.2f deg, %.2f deg without\n",
              learned_z, 0.004 / 1.004, max_head[0] / kDeg, max_head[1] / kDeg);
  // THEN the state learns the correction (rate = (1 - k) gyro, so k = 0.004 / 1.004) and the
  // heading holds better than with the rate-proportional noise alone
  EXPECT_NEAR(learned_z, 0.004 / 1.004, 0.0005);
  EXPECT_LT(max_head[0], 0.5 * max_head[1]);
}

TEST(CarriedMagnet, GivenMagnetOnTheSensorFor60sWhileTurning_ThenHeadingErrorStaysBelow3Deg) {
  // GIVEN a sensor that rests 10 s, then turns (yaw +-120 deg at up to 60 deg/s, tilts of
  // +-20 deg), a gyro bias, and from 40 s to 100 s a magnet fixed to the sensor: a body-frame
  // field of 35 % of the earth's, which changes the measured norm by up to +-30 % and its
  // direction by up to 20-30 deg as the sensor turns
  const Trajectory traj = [](double t) {
    const double m = t < 10 ? 0.0 : 1.0 - std::exp(-(t - 10) / 2.0);
    const double yaw = 120 * kDeg * std::sin(2 * kPi * (t - 10) / 25.0);
    const double roll = 20 * kDeg * std::sin(2 * kPi * t / 9.0);
    const double pitch = 15 * kDeg * std::sin(2 * kPi * t / 13.0 + 0.5);
    return Truth{quat_from_euler_zyx({m * roll, m * pitch, 30 * kDeg + m * yaw}),
                 Eigen::Vector3d::Zero()};
  };
  const auto magnet = [](double t) -> Eigen::Vector3d {
    return (t >= 40 && t < 100) ? Eigen::Vector3d(0.12, -0.10, 0.08) : Eigen::Vector3d::Zero();
  };
  for (const char* name : {"mekf", "gyro", "paper"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.2, -0.3, 0.4) * kDeg;
    };
    sim.mag_disturbance_b = magnet;
    AnyFilter f = make_filter(name);
    double max_head = 0, max_norm_dev = 0, max_dir_dev = 0;
    bool flagged = false;
    run(f, sim, traj, 110.0, 0.0, [&](ImuSample& s) {
      const Estimate& e = f.estimate();
      if (s.t_s >= 40 && s.t_s < 100) {
        // The scenario as specified: norm and direction of the measured field against the earth's.
        const Eigen::Vector3d earth_b = traj(s.t_s).q_nb.conjugate() * sim.field_n();
        const Eigen::Vector3d total = earth_b + magnet(s.t_s);
        max_norm_dev = std::max(max_norm_dev, std::abs(total.norm() / earth_b.norm() - 1.0));
        max_dir_dev =
            std::max(max_dir_dev, angle_between(Eigen::Quaterniond::FromTwoVectors(earth_b, total),
                                                Eigen::Quaterniond::Identity()));
        flagged = flagged || e.flags.mag_disturbed;
      }
      if (s.t_s > 10) max_head = std::max(max_head, heading_error(e, traj(e.t_s).q_nb));
      return true;
    });
    EXPECT_GT(max_norm_dev, 0.25);
    EXPECT_GT(max_dir_dev, 20.0 * kDeg);
    // THEN the default filter flags the field and its heading error stays below 3 deg through
    // the 60 s and after; the gyro alone drifts with the bias, the paper filter follows the magnet
    if (std::string(name) == "mekf") {
      EXPECT_TRUE(flagged);
      EXPECT_LT(max_head, 3.0 * kDeg);
      EXPECT_GT(f.counters().mag_rejected, 1000u);
    } else {
      EXPECT_GT(max_head, 5.0 * kDeg) << name;
    }
  }
}

namespace {
/// Continuous motion from the first sample on: roll, pitch and yaw oscillations, never at rest.
Trajectory continuous_motion() {
  return [](double t) {
    const double roll = 25 * kDeg * std::sin(2 * kPi * t / 7.0);
    const double pitch = 20 * kDeg * std::sin(2 * kPi * t / 11.0 + 1.0);
    const double yaw = 90 * kDeg * std::sin(2 * kPi * t / 23.0);
    return Truth{quat_from_euler_zyx({roll, pitch, yaw}), Eigen::Vector3d::Zero()};
  };
}
}  // namespace

TEST(MotionBias, GivenContinuousMotionWithNoRest_ThenBiasConverges) {
  // GIVEN a gyro bias of 0.3-0.5 deg/s and a sensor that never rests
  const Eigen::Vector3d bias(0.5 * kDeg, -0.3 * kDeg, 0.4 * kDeg);
  for (const bool with_mag : {true, false}) {
    SimConfig sc;
    sc.gyro_noise_radps = 0.0005;
    SensorSim sim(sc);
    sim.gyro_bias = [&](double) -> Eigen::Vector3d { return bias; };
    FilterConfig cfg;
    cfg.mag_enabled = with_mag;
    AnyFilter f = make_filter("mekf", cfg);
    bool rested = false;
    const RunStats r = run(f, sim, continuous_motion(), 120.0, 60.0, [&](ImuSample&) {
      rested = rested || f.estimate().flags.at_rest;
      return true;
    });
    EXPECT_FALSE(rested);
    // THEN after two minutes every axis of the bias is known to 0.02 deg/s (9-axis; 0.04 deg/s
    // 6-axis, from the accelerometer alone as the sensor turns all axes through the horizontal)
    const Eigen::Vector3d err = r.last.gyro_bias_radps - bias;
    EXPECT_LT(err.cwiseAbs().maxCoeff(), (with_mag ? 0.02 : 0.04) * kDeg)
        << (with_mag ? "9-axis " : "6-axis ") << err.transpose() / kDeg;
    EXPECT_LT(r.max_tilt_rad, 1.0 * kDeg);
  }
}

TEST(Tapping, GivenTapsDuringSlowMotionAndRest_ThenAttitudeHolds) {
  // GIVEN taps on the sensor every 0.7 s (10 ms half-sine impulses of 40 m/s^2 along a body axis,
  // with a short angular jolt of 30 deg/s) during slow motion and rest, and a gyro bias
  // (The motion starts and ends with the attitude continuous: sin(t - 30) and sin(0.6 (t - 30)),
  // 0 at t = 30 and at its end, where sin(t) jumped the roll by 5 deg within one sample: a 500
  // deg/s spike.)
  const Trajectory traj = [](double t) {
    const double m = t > 30 && t < 30 + 20 * kPi ? 1.0 : 0.0;  // 62.8 s, every sine back at 0
    const double tm = t - 30;
    return Truth{
        quat_from_euler_zyx({5 * kDeg * m * std::sin(tm), 8 * kDeg * m * std::sin(0.6 * tm),
                             40 * kDeg + 30 * kDeg * m * std::sin(0.3 * tm)}),
        Eigen::Vector3d::Zero()};
  };
  const auto tap_phase = [](double t) { return std::fmod(t, 0.7); };
  for (const char* name : {"mekf", "gyro"}) {
    SensorSim sim;
    sim.gyro_bias = [](double) -> Eigen::Vector3d {
      return Eigen::Vector3d(0.4, -0.3, 0.2) * kDeg;
    };
    sim.accel_impulse_b = [&](double t) -> Eigen::Vector3d {
      const double p = tap_phase(t);
      return t > 10 && p < 0.01 ? Eigen::Vector3d(0, 40.0 * std::sin(kPi * p / 0.01), 0)
                                : Eigen::Vector3d::Zero();
    };
    const auto jolt = [&](double t) -> Eigen::Vector3d {
      const double p = tap_phase(t);
      return t > 10 && p < 0.01 ? Eigen::Vector3d(30 * kDeg, 0, 0) : Eigen::Vector3d::Zero();
    };
    AnyFilter f = make_filter(name);
    const RunStats r = run(f, sim, traj, 120.0, 20.0, [&](ImuSample& s) {
      s.gyro_radps += jolt(s.t_s) - jolt(s.t_s - sim.dt() * 2.0);  // a jolt and its return
      return true;
    });
    // THEN tilt and heading hold (the gyro alone drifts with the bias)
    if (std::string(name) == "mekf") {
      EXPECT_LT(r.max_tilt_rad, 1.5 * kDeg);
      EXPECT_LT(r.max_heading_rad, 2.0 * kDeg);
    } else {
      EXPECT_GT(r.max_err_rad, 10.0 * kDeg);
    }
  }
}

TEST(GyroDelay, GivenAGyroThatLagsTheMotion_ThenTheOutputIsPredictedOverTheLag) {
  // GIVEN a gyro whose samples lag the motion by two samples (5 ms at 400 Hz, a digital filter's
  // group delay) while the sensor swings about the vertical at up to 180 deg/s
  const Trajectory traj = [](double t) {
    const double yaw = t > 10 ? kPi / 2 * std::sin(2.0 * (t - 10)) : 0.0;
    return Truth{quat_from_euler_zyx({0.0, 0.0, yaw}), Eigen::Vector3d::Zero()};
  };
  double rms[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    SimConfig sc;
    sc.rate_hz = 400.0;
    SensorSim sim(sc);
    FilterConfig c;
    c.gyro_delay_s = k == 0 ? 0.0 : 0.005;
    AnyFilter f = make_filter("mekf", c);
    std::vector<Eigen::Vector3d> gyro;
    double sum = 0;
    int n = 0;
    run(f, sim, traj, 40.0, 0.0, [&](ImuSample& s) {
      gyro.push_back(s.gyro_radps);
      s.gyro_radps = gyro[gyro.size() > 2 ? gyro.size() - 3 : 0];
      if (s.t_s > 20) {
        const double e = heading_error(f.estimate(), traj(f.estimate().t_s).q_nb);
        sum += e * e;
        ++n;
      }
      return true;
    });
    rms[k] = std::sqrt(sum / n);
  }
  std::printf("heading RMSE while swinging: %.3f deg without the prediction, %.3f with it\n",
              rms[0] / kDeg, rms[1] / kDeg);
  // THEN the output predicted over the lag follows the motion far closer (the lag alone is
  // 180 deg/s x 5 ms = 0.9 deg at the fastest)
  EXPECT_LT(rms[1], 0.5 * rms[0]);
}
