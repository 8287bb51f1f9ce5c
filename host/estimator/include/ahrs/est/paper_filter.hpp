// `paper`: the quaternion Kalman filter of Zhang, Pei, Luo (2007), section 3.2.
#pragma once

#include <string_view>

#include "ahrs/est/sample_gate.hpp"
#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// `paper`: the quaternion Kalman filter of section 3.2, equations (9)-(17).
///  - state x = q (4), eq. (4);
///  - transition Phi = exp(dt/2 Omega(w)) from eq. (9) (exact for constant rate over dt);
///  - process noise Gamma Q Gamma^T from the gyro noise density: Gamma = dt/2 Xi(q);
///  - measurement z = (phi, theta, psi): roll/pitch from the accelerometer, yaw from the
///    tilt-compensated magnetometer (+ declination); h(q) eq. (17) with arcsin; H eq. (16);
///  - update eqs (12), (13), (15); renormalise q afterwards.
/// Defect fixes: arcsin pitch; roll and yaw innovations wrapped to (-pi, pi]; near pitch +-90 deg
/// (|cos theta| < paper_singular_cos) roll and yaw are not observable from Euler angles, so only
/// the pitch row is used (R for the others made infinite), which keeps the gain bounded.
class PaperFilter {
 public:
  static constexpr std::string_view kName = "paper";

  explicit PaperFilter(const FilterConfig& cfg = {});
  const Estimate& update(const ImuSample& s);
  void reset();
  [[nodiscard]] const Estimate& estimate() const { return est_; }
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const FilterConfig& config() const { return cfg_; }

  /// h(q), eq. (17) (with arcsin): Euler angles (roll, pitch, yaw) of q, q need not be unit.
  static Eigen::Vector3d h(const Eigen::Vector4d& q);
  /// H = dh/dq, eq. (16): analytic 3 x 4 Jacobian of h at q (q = [q0 q1 q2 q3]).
  static Eigen::Matrix<double, 3, 4> jacobian(const Eigen::Vector4d& q);
  /// Omega(w) of eq. (9): q' = 1/2 Omega(w) q.
  static Eigen::Matrix4d omega(const Eigen::Vector3d& w_radps);
  /// Euler measurement (roll, pitch, yaw) from accel (roll, pitch) and the tilt-compensated
  /// magnetometer (yaw, + declination); yaw is 0 when the magnetometer is unusable.
  static Eigen::Vector3d measure_euler(const Eigen::Vector3d& f_b, const Eigen::Vector3d& m_b,
                                       bool use_mag, double declination_rad);
  /// The 4x4 quaternion covariance P.
  [[nodiscard]] const Eigen::Matrix4d& covariance() const { return p_; }

 private:
  void initialise(const ImuSample& s, bool use_mag);
  void publish();
  FilterConfig cfg_;
  SampleGate gate_;
  Estimate est_;
  Counters counters_;
  Eigen::Vector4d x_ = Eigen::Vector4d(1, 0, 0, 0);
  Eigen::Matrix4d p_ = Eigen::Matrix4d::Zero();
};

}  // namespace ahrs::est
