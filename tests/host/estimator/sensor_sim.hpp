// Sensor-simulator fixture for the estimator tests: ideal + noisy IMU samples from a trajectory.
//
// A trajectory gives the true body->NED attitude q(t) and the NED acceleration a_n(t). The gyro
// sample at t is the constant body rate that carries q(t - dt) into q(t) (the filters' own
// discretisation, so an ideal gyro integrates without error), the accelerometer is the specific
// force C^T (a_n - g_n) and the magnetometer C^T m_n, each with optional white noise, a gyro bias
// and a magnetic disturbance.
#pragma once

#include <functional>
#include <random>
#include <vector>

#include "ahrs/est/filters.hpp"
#include "ahrs/est/frames.hpp"

namespace ahrs::est::sim {

inline constexpr double kDeg = kPi / 180.0;

struct Truth {
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  Eigen::Vector3d accel_n_mps2 = Eigen::Vector3d::Zero();  ///< kinematic acceleration, NED
};

using Trajectory = std::function<Truth(double t_s)>;

struct SimConfig {
  double rate_hz = 100.0;
  Eigen::Vector3d gyro_scale_error = Eigen::Vector3d::Zero();  ///< per axis, 0.003 = +0.3 %
  double mag_delay_s = 0.0;         ///< the magnetometer reports the field this long ago
  double gyro_noise_radps = 0.002;  ///< per-sample std dev
  double accel_noise_mps2 = 0.05;   ///< per-sample std dev
  double mag_noise = 0.005;         ///< per-sample std dev, gauss
  double field_gauss = 0.5;
  double dip_rad = 60.0 * kDeg;
  double declination_rad = 0.0;
  unsigned seed = 1;
};

class SensorSim {
 public:
  explicit SensorSim(SimConfig c = {}) : c_(c), rng_(c.seed) {}

  /// Gyro bias as a function of time (body, rad/s); default zero.
  std::function<Eigen::Vector3d(double)> gyro_bias = [](double) -> Eigen::Vector3d {
    return Eigen::Vector3d::Zero();
  };
  /// Additional magnetic field in NED (a nearby magnet) as a function of time; default zero.
  std::function<Eigen::Vector3d(double)> mag_disturbance_n = [](double) -> Eigen::Vector3d {
    return Eigen::Vector3d::Zero();
  };
  /// Additional magnetic field in the body frame (a magnet carried by the sensor); default zero.
  std::function<Eigen::Vector3d(double)> mag_disturbance_b = [](double) -> Eigen::Vector3d {
    return Eigen::Vector3d::Zero();
  };
  /// Additional specific force in the body frame (tapping impulses); default zero.
  std::function<Eigen::Vector3d(double)> accel_impulse_b = [](double) -> Eigen::Vector3d {
    return Eigen::Vector3d::Zero();
  };

  [[nodiscard]] Eigen::Vector3d field_n() const {
    return c_.field_gauss * Eigen::Vector3d(std::cos(c_.dip_rad) * std::cos(c_.declination_rad),
                                            std::cos(c_.dip_rad) * std::sin(c_.declination_rad),
                                            std::sin(c_.dip_rad));
  }

  /// The sample at time t, given the trajectory (dt = 1 / rate_hz).
  ImuSample sample(const Trajectory& traj, double t) {
    const double dt = 1.0 / c_.rate_hz;
    const Truth now = traj(t), before = traj(t - dt);
    const Eigen::Matrix3d ct = now.q_nb.toRotationMatrix().transpose();
    ImuSample s;
    s.t_s = t;
    const Eigen::Vector3d rate = rotation_vector(before.q_nb.conjugate() * now.q_nb) / dt;
    s.gyro_radps =
        rate + rate.cwiseProduct(c_.gyro_scale_error) + gyro_bias(t) + noise3(c_.gyro_noise_radps);
    s.accel_mps2 = ct * (now.accel_n_mps2 - Eigen::Vector3d(0, 0, 9.81)) + accel_impulse_b(t) +
                   noise3(c_.accel_noise_mps2);
    const double tm = t - c_.mag_delay_s;
    const Eigen::Matrix3d ctm = traj(tm).q_nb.toRotationMatrix().transpose();
    s.mag =
        ctm * (field_n() + mag_disturbance_n(tm)) + mag_disturbance_b(tm) + noise3(c_.mag_noise);
    return s;
  }

  [[nodiscard]] double dt() const { return 1.0 / c_.rate_hz; }
  [[nodiscard]] const SimConfig& config() const { return c_; }

 private:
  Eigen::Vector3d noise3(double sd) {
    if (sd <= 0.0) return Eigen::Vector3d::Zero();
    std::normal_distribution<double> n(0.0, sd);
    return {n(rng_), n(rng_), n(rng_)};
  }
  SimConfig c_;
  std::mt19937 rng_;
};

/// Total attitude error between two body->nav quaternions, rad. atan2 of the difference
/// rotation's vector and scalar parts, not acos of the dot product: acos cannot resolve angles
/// below about 3e-8 rad (one ulp of a dot product near 1), which made a 1e-9 rad check pass on
/// amd64 and fail on arm64, where FMA contraction changes the dot product's last bit.
inline double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

/// Heading and inclination parts of the error (BROAD's split, in NED: vertical axis z).
inline void split_error(const Eigen::Quaterniond& est, const Eigen::Quaterniond& truth,
                        double& heading_rad, double& tilt_rad) {
  const Eigen::Quaterniond d = est.normalized() * truth.normalized().conjugate();
  const double w = std::abs(d.w()), z = std::abs(d.z());
  heading_rad = 2.0 * std::atan2(z, w);
  tilt_rad = 2.0 * std::acos(std::min(1.0, std::sqrt(w * w + z * z)));
}

/// Statistics of one run.
struct RunStats {
  double max_err_rad = 0, max_heading_rad = 0, max_tilt_rad = 0;  ///< after settle_s
  double final_err_rad = 0;
  bool finite = true;        ///< every output finite
  bool unit = true;          ///< every output quaternion unit within 1e-9
  bool yaw_in_range = true;  ///< every yaw in (-pi, pi]
  Estimate last;
};

/// Runs `f` over the trajectory for `duration_s`; errors are collected after `settle_s`.
/// `hook(sample)` may modify (or drop, returning false) each sample.
inline RunStats run(AnyFilter& f, SensorSim& sim, const Trajectory& traj, double duration_s,
                    double settle_s, const std::function<bool(ImuSample&)>& hook = nullptr) {
  RunStats r;
  const int n = static_cast<int>(duration_s / sim.dt());
  for (int i = 0; i <= n; ++i) {
    const double t = i * sim.dt();
    ImuSample s = sim.sample(traj, t);
    if (hook && !hook(s)) continue;
    const Estimate& e = f.update(s);
    if (!e.q_nb.coeffs().allFinite() || !e.euler_rad().allFinite()) r.finite = false;
    if (std::abs(e.q_nb.norm() - 1.0) > 1e-9) r.unit = false;
    if (!(e.euler_rad().z() > -kPi && e.euler_rad().z() <= kPi)) r.yaw_in_range = false;
    const Eigen::Quaterniond qt = traj(t).q_nb;
    const double err = angle_between(e.q_nb, qt);
    if (t >= settle_s) {
      double h = 0, tl = 0;
      split_error(e.q_nb, qt, h, tl);
      r.max_err_rad = std::max(r.max_err_rad, err);
      r.max_heading_rad = std::max(r.max_heading_rad, h);
      r.max_tilt_rad = std::max(r.max_tilt_rad, tl);
    }
    r.final_err_rad = err;
    r.last = e;
  }
  return r;
}

inline AnyFilter make_filter(std::string_view name, const FilterConfig& c = {}) {
  auto f = AnyFilter::make(name, c);
  if (!f) std::abort();
  return *f;
}

/// Constant attitude.
inline Trajectory still(const Eigen::Quaterniond& q) {
  return [q](double) { return Truth{q, Eigen::Vector3d::Zero()}; };
}

/// Constant body rate w_b from attitude q0 at t = 0.
inline Trajectory constant_rate(const Eigen::Quaterniond& q0, const Eigen::Vector3d& w_b) {
  return [q0, w_b](double t) {
    return Truth{(q0 * quat_exp(w_b * t)).normalized(), Eigen::Vector3d::Zero()};
  };
}

}  // namespace ahrs::est::sim
