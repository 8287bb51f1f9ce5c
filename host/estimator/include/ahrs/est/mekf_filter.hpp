// `mekf`, the default filter: a multiplicative (error-state) EKF. See src/mekf.cpp for the
// equations and docs/estimator.md for the parameters and how each was chosen.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string_view>

#include "ahrs/est/butterworth.hpp"
#include "ahrs/est/sample_gate.hpp"
#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// Error state (6): attitude error e as a rotation vector in NED, gyro bias error in body.
/// Beyond the paper:
///  - gyro bias estimated at rest (low-passed rate) and in motion (from the accelerometer's tilt
///    drift, with the low-pass lag modelled, and from the magnetometer's heading drift);
///  - gyro errors that grow with the rate (scale factor, misalignment) as process noise on all
///    three axes, so the heading uncertainty grows in fast rotation and the magnetometer then
///    corrects it quickly; the white noise density is measured online at rest;
///  - vector measurement of gravity from the NED-frame low-passed accelerometer (acceleration
///    rejection, soft Mahalanobis gate); the accelerometer never changes heading;
///  - heading-only magnetometer update (never changes inclination) with disturbance rejection by
///    field-norm and dip checks against a learned reference; a new field is accepted only after
///    it stayed consistent while the sensor turned (a field carried by the sensor looks steady
///    only while it does not turn), or after a rejection timeout;
///  - Joseph-form covariance update, variance floor, symmetric P; a state that ever becomes
///    non-finite re-initialises (counted);
///  - start-up from the accelerometer and magnetometer.
class MekfFilter {
 public:
  static constexpr std::string_view kName = "mekf";

  explicit MekfFilter(const FilterConfig& cfg = {});
  const Estimate& update(const ImuSample& s);
  void reset();
  [[nodiscard]] const Estimate& estimate() const { return est_; }
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const FilterConfig& config() const { return cfg_; }

  /// Error state: attitude (NED rotation vector), gyro bias, gyro scale correction.
  static constexpr int kStates = 9;
  using Mat = Eigen::Matrix<double, kStates, kStates>;
  using Vec = Eigen::Matrix<double, kStates, 1>;
  /// Full 9x9 error covariance: rows/cols 0-2 attitude (NED rotation vector, rad), 3-5 bias
  /// (rad/s), 6-8 scale correction (relative).
  [[nodiscard]] const Mat& covariance() const { return p_; }
  /// The learned gyro scale correction k per body axis: rate = (1 - k) (gyro - bias).
  [[nodiscard]] const Eigen::Vector3d& gyro_scale_correction() const { return scale_; }
  /// Gyro white-noise density in use, rad/s/sqrt(Hz): measured at rest once a rest was seen,
  /// FilterConfig::gyro_noise_radps_rthz before.
  [[nodiscard]] double gyro_noise_radps_rthz() const;
  /// Magnetometer delay relative to the gyro in use, s (learned in motion; 0 until then).
  [[nodiscard]] double mag_delay_s() const { return mag_delay_s_; }

 private:
  void initialise(const ImuSample& s, bool use_mag, bool keep_bias);
  void initialise_mag_reference(const ImuSample& s, bool use_mag);
  void propagate(const ImuSample& s, bool use_mag, double dt);
  void detect_rest(const ImuSample& s, double dt);
  void learn_gyro_noise(const ImuSample& s, double dt);
  void measurement_update(double dt_window_s);
  void propagate_covariance(double t);
  void update_accel();
  void update_mag(const Eigen::Vector3d& m_n_mean, double window_s);
  bool mag_consistent(double norm, double dip, double yaw_innov, double yaw_std, double window_s);
  void learn_mag_delay(const Eigen::Vector3d& a, const Eigen::Vector3d& u, double t);
  void update_rest();
  void soft_gate(double d2, double& r_scale);
  void inject(const Vec& dx);
  void reset_window();
  void publish();
  bool state_finite(bool after_update) const;

  FilterConfig cfg_;
  SampleGate gate_;
  Estimate est_;
  Counters counters_;
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();  // body -> NED
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();         // gyro bias, body, rad/s
  Eigen::Vector3d scale_ = Eigen::Vector3d::Zero();        // gyro scale correction k, body
  Eigen::Vector3d rate_ = Eigen::Vector3d::Zero();         // the last corrected rate, body
  Mat p_ = Mat::Zero();                                    // error covariance
  // Error-state correction accumulated over the sequential updates of one window, injected once.
  Vec dx_ = Vec::Zero();
  // Accumulators over the current update window (reset after each measurement update).
  Eigen::Matrix3d sum_c_dt_ = Eigen::Matrix3d::Zero();   // sum of C_nb dt (bias -> attitude)
  Eigen::Matrix3d sum_cw_dt_ = Eigen::Matrix3d::Zero();  // sum of C_nb diag(u) dt (scale -> att.)
  Eigen::Vector3d sum_w2_dt_ = Eigen::Vector3d::Zero();  // sum of w_b^2 dt per body axis
  Eigen::Vector3d sum_m_n_ = Eigen::Vector3d::Zero();    // sum of C_nb m_b
  Eigen::Vector3d sum_u_n_ = Eigen::Vector3d::Zero();    // sum of C_nb (w x m_b)
  double window_s_ = 0.0;
  int n_f_ = 0;
  int n_m_ = 0;
  // NED-frame accelerometer low-pass (per sample) and the lag model of the bias observation (per
  // window): phi = integral of C_nb dt and phib = integral of C_nb b_hat dt, both low-passed with
  // the accelerometer's time constant. All are rotated with every attitude correction.
  Butterworth2 acc_coeffs_, win_coeffs_;
  bool acc_started_ = false, win_started_ = false;
  Butterworth2::State<Eigen::Vector3d> acc_lp_n_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero()};
  Eigen::Matrix3d phi_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d phib_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d phis_ = Eigen::Matrix3d::Zero();   // integral of C diag(u) dt
  Eigen::Vector3d phisk_ = Eigen::Vector3d::Zero();  // integral of C diag(u) k_hat dt
  Butterworth2::State<Eigen::Matrix3d> phi_lp_{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(),
                                               Eigen::Matrix3d::Zero()};
  Butterworth2::State<Eigen::Vector3d> phib_lp_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                Eigen::Vector3d::Zero()};
  Butterworth2::State<Eigen::Matrix3d> phis_lp_{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(),
                                                Eigen::Matrix3d::Zero()};
  Butterworth2::State<Eigen::Vector3d> phisk_lp_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero()};
  // Rest detection (body frame low-pass of gyro and accelerometer).
  Eigen::Vector3d gyro_lp_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_lp_ = Eigen::Vector3d::Zero();
  double rest_time_s_ = 0.0;
  Eigen::Vector3d rest_anchor_ = Eigen::Vector3d::Zero();  // gyro_lp_ when the rest candidate began
  double time_since_init_s_ = 0.0;
  // Gyro white noise measured at rest: sum of squared deviations from the low-pass, and samples.
  double noise_sum_sq_ = 0.0;
  double noise_sum_dt_ = 0.0;
  double noise_n_ = 0.0;
  // Magnetic reference (norm and dip) and disturbance state.
  double mag_ref_norm_ = 0.0;
  double mag_ref_dip_rad_ = 0.0;
  bool mag_ref_valid_ = false;
  double mag_cand_norm_ = 0.0;
  double mag_cand_dip_rad_ = 0.0;
  double mag_cand_turn_rad_ = 0.0;  // rotation while a disturbed field stayed consistent
  double mag_cand_yaw_rad_ = 0.0;   // its azimuth's offset from the filter's heading
  double mag_reject_time_s_ = 0.0;  // time rejected since the last accepted field
  double mag_clean_time_s_ = 0.0;   // time the field has matched the reference
  // Magnetometer delay relative to the gyro, learned in motion (learn_mag_delay).
  double mag_delay_s_ = 0.0;
  double delay_suu_ = 0.0, delay_sur_ = 0.0;
  Eigen::Vector3d mag_mean_n_ = Eigen::Vector3d::Zero();  // running mean of the NED field
  bool mag_mean_valid_ = false;
};

}  // namespace ahrs::est
