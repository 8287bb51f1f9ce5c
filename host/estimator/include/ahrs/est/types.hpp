// Value types shared by every filter of the estimator: input sample, configuration, output.
//
// Conventions:
//  - body frame: whatever frame the sensor axes define (FRD for our board: x forward, y right,
//    z down). The filters make no assumption about which body axis points down at rest.
//  - navigation frame: NED (x north, y east, z down). Use ned_to_enu() (frames.hpp) for ENU.
//  - quaternion q_nb: scalar first, Hamilton, body-to-navigation (v_n = q_nb v_b q_nb*).
//  - Euler angles ZYX (yaw psi, pitch theta, roll phi), paper eqs (5)-(7) with arcsin for pitch;
//    yaw in (-pi, pi].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "ahrs/est/frames.hpp"

namespace ahrs::est {

/// One timestamped IMU sample in the body (sensor) frame. dt is taken from successive t_s.
struct ImuSample {
  double t_s = 0.0;                                      ///< time stamp, seconds, increasing
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  ///< specific force, m/s^2 (at rest: -g
                                                         ///< along the down axis, i.e. +9.81 up)
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();  ///< angular rate, rad/s (bias included)
  Eigen::Vector3d mag = Eigen::Vector3d::Zero();         ///< magnetic field, any fixed unit
                                                         ///< (gauss, uT); all-zero = absent
  bool mag_valid = true;  ///< false: no magnetometer in this sample (6-axis operation)
};

/// Status bits of the last update.
struct Flags {
  bool initialised = false;      ///< attitude initialised from accelerometer (+ magnetometer)
  bool at_rest = false;          ///< rest detected (gyro and accelerometer steady)
  bool mag_disturbed = false;    ///< magnetometer rejected as disturbed (norm/dip off reference)
  bool accel_rejected = false;   ///< accelerometer not used (manoeuvre: |f| far from g)
  bool gated = false;            ///< a measurement failed the Mahalanobis innovation gate
  bool reinitialised = false;    ///< this sample (re)initialised the filter (start, long gap)
  bool sample_rejected = false;  ///< this sample was rejected (non-finite values, dt <= 0)
  bool mag_used = false;         ///< the magnetometer corrected heading in this sample
};

/// Running counters since construction or reset().
struct Counters {
  std::uint64_t samples = 0;             ///< update() calls
  std::uint64_t rejected_nonfinite = 0;  ///< samples with NaN/inf accel or gyro: state unchanged
  std::uint64_t rejected_range = 0;      ///< samples with finite but physically impossible accel
                                         ///< or gyro values (SampleBounds): state unchanged
  std::uint64_t rejected_time = 0;       ///< samples with dt <= 0 (or non-finite t): ignored
  std::uint64_t rejected_init = 0;       ///< samples that could not initialise the attitude (the
                                         ///< accelerometer norm below half of gravity: no "down")
  std::uint64_t reinitialisations = 0;   ///< initialisations, the first one included
  std::uint64_t gaps = 0;                ///< gaps longer than max_gap_s (each re-initialises)
  std::uint64_t state_resets = 0;        ///< the state became non-finite and was re-initialised
  std::uint64_t mag_ignored = 0;         ///< samples whose magnetometer was invalid, non-finite or
                                         ///< beyond SampleBounds (6-axis sample)
  std::uint64_t accel_rejected = 0;      ///< measurement windows whose accelerometer was not used
  std::uint64_t mag_rejected = 0;        ///< windows whose magnetometer was not used (disturbed)
  std::uint64_t gated = 0;               ///< measurement updates softened by the innovation gate
};

/// Physical bounds of a sample, per axis (absolute value). A finite value beyond them cannot come
/// from a working sensor on a vehicle (a bit error, a unit mix-up, a corrupt file): the sample is
/// rejected and counted (accelerometer, gyro) or used as 6-axis (magnetometer).
struct SampleBounds {
  /// 100 rad/s = 5730 deg/s, beyond the widest MEMS gyro ranges (4000 deg/s).
  static constexpr double kGyroRadps = 100.0;
  /// 2000 m/s^2 = 204 g, beyond the widest MEMS accelerometer ranges (200 g).
  static constexpr double kAccelMps2 = 2000.0;
  /// 1e7 in the file's unit: 10 mT (a magnet on the sensor) even in nT, absurd in gauss or uT.
  static constexpr double kMag = 1e7;
};

/// The filter output after a sample.
struct Estimate {
  double t_s = 0.0;  ///< time of the last accepted sample, s
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();  ///< body -> NED, unit, w >= 0 not
                                                             ///< enforced
  /// Roll, pitch, yaw (ZYX) of q_nb, rad; yaw in (-pi, pi]. Computed on request (three
  /// trigonometric calls), not per sample: most consumers only read the quaternion.
  [[nodiscard]] Eigen::Vector3d euler_rad() const { return euler_zyx(q_nb); }
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();  ///< estimated gyro bias, body, rad/s
                                                              ///< (zero for `paper` and `gyro`)
  /// Covariance of the attitude error as a rotation vector in the NED frame (q = exp(e) q_hat),
  /// rad^2. For `paper` it is mapped from the 4x4 quaternion covariance; `gyro` grows it from the
  /// gyro noise density alone.
  Eigen::Matrix3d attitude_cov_rad2 = Eigen::Matrix3d::Zero();
  /// Covariance of the gyro bias estimate, (rad/s)^2 (zero for filters without bias state).
  Eigen::Matrix3d gyro_bias_cov = Eigen::Matrix3d::Zero();
  Flags flags;
};

/// Configuration of all filters. Defaults work on real data (BROAD) without tuning; every field
/// documents which filters read it.
struct FilterConfig {
  // ---- all filters
  double declination_rad = 0.0;  ///< magnetic declination (east positive): true = magnetic + decl
  double max_gap_s = 0.5;        ///< a gap longer than this re-initialises from accel/mag
  double gravity_mps2 = 9.81;    ///< magnitude of gravity
  double gyro_noise_radps_rthz = 0.002;  ///< gyro white-noise density, rad/s/sqrt(Hz)

  // ---- `paper` (section 3.2): measurement noise of the Euler-angle observation z = (phi,th,psi)
  double paper_roll_pitch_std_rad = 0.05;  ///< std dev of accelerometer roll/pitch
  double paper_yaw_std_rad = 0.10;         ///< std dev of magnetometer yaw
  double paper_singular_cos = 0.2;  ///< |cos(pitch)| below this: roll and yaw rows are dropped

  // ---- default filter ("mekf"); docs/estimator.md says how each default was chosen
  bool gyro_noise_learning = true;  ///< measure the gyro white noise at rest (gyro_noise_radps_rthz
                                    ///< is the value until 300 rest samples were seen)
  /// Gyro error proportional to the rate that the scale state leaves (misalignment) as process
  /// noise, relative, per sqrt(s): the attitude variance grows by C diag(s^2 w^2 dt) C^T.
  double gyro_scale_noise = 0.0015;
  bool gyro_scale_estimation = true;       ///< learn a scale correction per gyro axis (a state)
  double gyro_scale_init_std = 0.0014;     ///< its initial uncertainty (1 sigma), relative
  double gyro_scale_rw_rthz = 1.7e-4;      ///< its random walk, relative per sqrt(s)
  double gyro_bias_rw_radps2_rthz = 5e-6;  ///< bias random walk, rad/s^2/sqrt(Hz)
  double gyro_bias_init_std_radps = 0.02;  ///< initial bias uncertainty (1 sigma), rad/s
  double accel_std_mps2 = 0.0707;  ///< noise of the low-passed NED specific force per update,
                                   ///< m/s^2
  double accel_lp_tau_s = 2.2;  ///< time constant of the NED-frame accelerometer low-pass, s (the
                                ///< mean of a bounded motion's acceleration is zero)
  /// Heading noise of the magnetometer per update in motion, rad (place-to-place field errors
  /// included), and the same at rest.
  double mag_heading_std_rad = 0.675;
  double mag_heading_rest_std_rad = 0.4;
  /// The offline smoother's (`mekf-smooth`) mag_heading_std_rad, mag_heading_rest_std_rad,
  /// gyro_scale_noise and gyro_scale_estimation for its backward pass, which by default has no
  /// scale state (with it the backward pass is worse; docs/evaluation.md). Its forward pass is the
  /// causal mekf with the keys above.
  double smooth_mag_heading_std_rad = 1.6;
  double smooth_mag_heading_rest_std_rad = 0.28;
  double smooth_gyro_scale_noise = 0.012;
  bool smooth_gyro_scale_estimation = false;  ///< the scale state in the smoother's backward pass
  /// The gyro's samples lag the true motion by this (its filter's group delay, or the data's
  /// timing), s: the attitude output is predicted over it with the last rate; the state is not.
  double gyro_delay_s = 0.0025;
  bool mag_delay_learning = true;  ///< learn the magnetometer's delay behind the gyro in motion
  double mag_delay_tau_s = 300.0;  ///< memory of the magnetometer-delay fit, s
  double accel_reject_mps2 = 2.0;  ///< | |f| - g | above this: accelerometer not used
  double gate_sigma = 5.0;         ///< Mahalanobis gate (sqrt of chi^2), in sigmas
  double mag_norm_tol = 0.1;       ///< relative field-norm deviation tolerated
  double mag_dip_tol_rad = 0.175;  ///< dip deviation tolerated (10 deg)
  /// The field's azimuth may differ from the filter's heading by this plus 3 sigma of the heading
  /// (and a new field's offset from it stay within this through its turn); 0: no such check.
  /// 0.5 rad (29 deg): a magnet carried by the sensor turns the field 20-30 deg off.
  double mag_heading_tol_rad = 0.5;
  double mag_reject_timeout_s = 60;    ///< after this long disturbed, the field is used anyway,
                                       ///< with 4 times the measurement variance
  double mag_new_turn_rad = 6.2832;    ///< a new field must stay consistent through this much
                                       ///< rotation (one turn) to replace the reference
  double mag_min_clean_s = 0.5;        ///< after a disturbance the field must match the reference
                                       ///< this long before it is used again
  double mag_ref_tau_s = 30;           ///< time constant of the slow reference (norm, dip) tracking
  double update_period_s = 0.02;       ///< measurement updates run at this period (samples between
                                       ///< are averaged in the NED frame); 0: every sample
  double rest_gyro_th_radps = 0.035;   ///< rest: gyro deviation from its low-pass, and low-passed
                                       ///< rate minus bias estimate, below this (2 deg/s)
  double rest_rate_th_radps = 0.0035;  ///< rest: the low-passed rate stays within this of its value
                                       ///< at the start of the rest (0.2 deg/s): a slow swing's
                                       ///< turning point is not a rest
  double mag_init_time_s = 5.0;     ///< after (re)initialisation the magnetic reference is learned
                                    ///< afresh for this long (every field accepted)
  double rest_accel_th_mps2 = 0.5;  ///< rest: accelerometer deviation from its low-pass below this
  double rest_min_time_s = 1.5;     ///< rest declared after the conditions hold this long
  double rest_bias_reopen_std_radps = 0.01;  ///< at the onset of each rest the bias variance grows
                                             ///< by this squared: a rest re-learns the bias
  double rest_bias_std_radps = 0.002;  ///< noise of the "rate is zero" bias measurement at rest
  bool mag_enabled = true;      ///< false: 6-axis operation even when a magnetometer is given
  bool bias_estimation = true;  ///< false: bias state frozen at zero
  bool rest_detection = true;   ///< rest detection (bias at rest, noise measurement)
};

}  // namespace ahrs::est
