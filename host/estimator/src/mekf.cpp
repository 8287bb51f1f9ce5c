// `mekf`: the default filter, a multiplicative (error-state) EKF.
//
// Nominal state: q (body -> NED), b (gyro bias, body). Error state x = (e, db), 6:
//   q = exp(e) (x) q_hat   (e: rotation vector in NED),   b = b_hat + db.
// Propagation per sample: q_hat <- q_hat (x) exp((w - b_hat) dt)   (eq. 9, exact for constant w)
//   e' = -C_nb db - C_nb n_g,  db' = n_b   =>  F = [I  -C dt; 0  I].
// Because every F is unipotent, the product over a window of samples is [I  -sum(C dt); 0  I]
// exactly, so the covariance is propagated once per update window (update_period_s) with the
// accumulated sum(C dt): the per-sample cost is the quaternion step and a few sums.
// Measurements, once per window, from window averages expressed in NED with the current q_hat:
//   accelerometer: u = mean(C f)/|mean(C f)| ~ (0,0,-1) + [(0,0,-1)]x e  ->  horizontal part,
//                  g u_xy = (g e_y, -g e_x): observes tilt only; its gain on heading is zeroed.
//   magnetometer:  heading of mean(C m) in the horizontal plane vs. declination -> e_z only;
//                  its gain on tilt is zeroed, so a disturbed field can never tilt the estimate.
//   rest:          low-passed gyro = b + noise, when at rest (boosts bias learning).
// Each update: soft Mahalanobis gate (R inflated so that the normalised innovation is at the
// gate; counted), Joseph form, symmetric P with a variance floor, then error injection.
#include <algorithm>
#include <cmath>

#include "ahrs/est/filters.hpp"
#include "ahrs/est/frames.hpp"
#include "internal.hpp"

namespace ahrs::est {

namespace {
using Mat6 = MekfFilter::Mat6;
using Vec6 = Eigen::Matrix<double, 6, 1>;
constexpr double kVarFloor = 1e-14;

/// Joseph-form update P = (I - K H) P (I - K H)^T + K R K^T for an M-row measurement, expanded
/// as P - K (HP) - (HP)^T K^T + K S K^T with S = H P H^T + R (exact for any gain K, so it stays
/// valid for the partly zeroed gains below). H is sparse here, so HP costs next to nothing.
template <int M>
void joseph(Mat6& p, const Eigen::Matrix<double, 6, M>& k, const Eigen::Matrix<double, M, 6>& hp,
            const Eigen::Matrix<double, M, M>& s) {
  const Mat6 khp = k * hp;
  p += k * s * k.transpose() - khp - khp.transpose();
  p = 0.5 * (p + p.transpose());
  for (int i = 0; i < 6; ++i) p(i, i) = std::max(p(i, i), kVarFloor);
}

/// Quaternion of a small rotation vector: the exponential map by its series (error below 1e-12
/// for angles up to 0.05 rad, 2.9 deg per sample); the exact form beyond.
Eigen::Quaterniond small_exp(const Eigen::Vector3d& r) {
  const double a2 = r.squaredNorm();
  if (a2 > 0.0025) return quat_exp(r);
  const double c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0;     // cos(a/2)
  const double sk = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0;  // sin(a/2)/a
  return {c, sk * r.x(), sk * r.y(), sk * r.z()};
}
}  // namespace

MekfFilter::MekfFilter(const FilterConfig& cfg) : cfg_(cfg) { reset(); }

void MekfFilter::reset() {
  gate_.reset();
  est_ = Estimate{};
  counters_ = Counters{};
  q_ = Eigen::Quaterniond::Identity();
  bias_.setZero();
  p_.setZero();
  dx_.setZero();
  sum_c_dt_.setZero();
  sum_m_n_.setZero();
  sum_w2_dt_ = 0.0;
  window_s_ = 0.0;
  n_f_ = n_m_ = 0;
  gyro_lp_.setZero();
  acc_lp_.setZero();
  acc_lp_n_.setZero();
  rest_time_s_ = 0.0;
  rest_anchor_.setZero();
  time_since_init_s_ = 0.0;
  mag_ref_valid_ = false;
  mag_ref_norm_ = mag_ref_dip_rad_ = 0.0;
  mag_cand_norm_ = mag_cand_dip_rad_ = 0.0;
  mag_cand_time_s_ = mag_reject_time_s_ = 0.0;
}

void MekfFilter::initialise(const ImuSample& s, bool use_mag, bool keep_bias) {
  q_ = attitude_from_accel_mag(s.accel_mps2, s.mag, use_mag, cfg_.declination_rad);
  const double tilt0 = 0.05, head0 = use_mag ? 0.2 : 1.0;  // rad, 1 sigma
  const Eigen::Matrix3d bias_cov = p_.block<3, 3>(3, 3);
  p_.setZero();
  p_.diagonal().head<3>() << tilt0 * tilt0, tilt0 * tilt0, head0 * head0;
  if (keep_bias && bias_cov.allFinite() && bias_cov.trace() > 0.0) {
    p_.block<3, 3>(3, 3) = bias_cov;
  } else {
    bias_.setZero();
    const double b0 = cfg_.bias_estimation ? cfg_.gyro_bias_init_std_radps : 0.0;
    p_.diagonal().tail<3>().setConstant(std::max(b0 * b0, kVarFloor));
  }
  sum_c_dt_.setZero();
  sum_m_n_.setZero();
  sum_w2_dt_ = 0.0;
  window_s_ = 0.0;
  n_f_ = n_m_ = 0;
  gyro_lp_ = s.gyro_radps;
  acc_lp_ = s.accel_mps2;
  acc_lp_n_ = q_ * s.accel_mps2;
  lp_dt_ = -1.0;  // steady state at the first filtered sample
  rest_time_s_ = 0.0;
  if (use_mag) {
    const Eigen::Vector3d m_n = q_ * s.mag;
    mag_ref_norm_ = m_n.norm();
    mag_ref_dip_rad_ = std::atan2(m_n.z(), std::hypot(m_n.x(), m_n.y()));
    mag_ref_valid_ = true;
  } else {
    mag_ref_valid_ = false;
  }
  mag_cand_norm_ = mag_ref_norm_;
  mag_cand_dip_rad_ = mag_ref_dip_rad_;
  mag_cand_time_s_ = mag_reject_time_s_ = 0.0;
  time_since_init_s_ = 0.0;
  rest_anchor_ = s.gyro_radps;
  est_.flags.initialised = true;
  est_.flags.mag_disturbed = false;
}

const Estimate& MekfFilter::update(const ImuSample& s) {
  double dt = 0.0;
  const auto action = gate_.classify(s, counters_, est_.flags, cfg_.max_gap_s, dt);
  if (action == SampleGate::Action::kReject) return est_;
  const bool use_mag = cfg_.mag_enabled && detail::mag_usable(s);
  if (!use_mag) ++counters_.mag_ignored;
  if (action == SampleGate::Action::kInitialise) {
    initialise(s, use_mag, counters_.reinitialisations > 1);
    est_.flags.gated = est_.flags.accel_rejected = est_.flags.mag_used = false;
    est_.t_s = s.t_s;
    publish();
    return est_;
  }

  // --- strapdown step, eq. (9) with the bias removed ----------------------------------------
  q_ = q_ * small_exp((s.gyro_radps - bias_) * dt);
  q_.normalize();
  const Eigen::Matrix3d c = q_.toRotationMatrix();  // C_nb: body -> NED
  sum_c_dt_.noalias() += c * dt;
  window_s_ += dt;
  time_since_init_s_ += dt;
  lowpass_accel(c * s.accel_mps2, dt);
  sum_w2_dt_ += s.gyro_radps.squaredNorm() * dt;
  ++n_f_;
  if (use_mag) {
    sum_m_n_.noalias() += c * s.mag;
    ++n_m_;
  }

  // --- rest detection: raw deviation from a 0.5 s low-pass, and a small mean rate -----------
  if (cfg_.rest_detection) {
    const double a = std::min(1.0, dt / 0.5);
    gyro_lp_ += a * (s.gyro_radps - gyro_lp_);
    acc_lp_ += a * (s.accel_mps2 - acc_lp_);
    // Rest: the raw rate and the specific force stay close to their low-passes, the low-passed
    // rate stays constant since the rest began (a slow swing's turning point has a small but
    // changing rate) and lies near the bias estimate (or within 3 sigma of it while the bias is
    // still uncertain).
    // All comparisons on squared norms (no square root per sample).
    const double gyro_th2 = cfg_.rest_gyro_th_radps * cfg_.rest_gyro_th_radps;
    const double rate_th2 = std::max(gyro_th2, 3.0 * p_.block<3, 3>(3, 3).trace());  // (3 sigma)^2
    const bool still =
        (s.gyro_radps - gyro_lp_).squaredNorm() < gyro_th2 &&
        (gyro_lp_ - bias_).squaredNorm() < rate_th2 &&
        (s.accel_mps2 - acc_lp_).squaredNorm() < cfg_.rest_accel_th_mps2 * cfg_.rest_accel_th_mps2;
    if (!still || rest_time_s_ == 0.0 ||
        (gyro_lp_ - rest_anchor_).squaredNorm() >
            cfg_.rest_rate_th_radps * cfg_.rest_rate_th_radps) {
      rest_anchor_ = gyro_lp_;
      rest_time_s_ = still ? dt : 0.0;
    } else {
      rest_time_s_ += dt;
    }
    const bool was_at_rest = est_.flags.at_rest;
    est_.flags.at_rest = rest_time_s_ >= cfg_.rest_min_time_s;
    if (est_.flags.at_rest && !was_at_rest && cfg_.bias_estimation) {
      p_.block<3, 3>(3, 3).diagonal().array() +=
          cfg_.rest_bias_reopen_std_radps * cfg_.rest_bias_reopen_std_radps;
    }
  }

  if (window_s_ >= cfg_.update_period_s) measurement_update(window_s_);
  est_.t_s = s.t_s;
  publish();
  return est_;
}

void MekfFilter::lowpass_accel(const Eigen::Vector3d& f_n, double dt) {
  // Second-order Butterworth, cut-off sqrt(2)/(2 pi tau), bilinear transform. A first-order
  // low-pass leaks too much of the manoeuvre acceleration (at 1 Hz with tau = 3 s: 5 % against
  // 0.3 % here), and the mean acceleration of a bounded motion is zero.
  if (std::abs(dt - lp_dt_) > 1e-9 * dt) {
    const bool first = lp_dt_ < 0.0;
    const double fc = std::sqrt(2.0) / (2.0 * kPi * cfg_.accel_lp_tau_s);
    const double k = std::tan(kPi * std::min(fc * dt, 0.45));
    const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
    lp_b0_ = k * k * norm;
    lp_b1_ = 2.0 * lp_b0_;
    lp_b2_ = lp_b0_;
    lp_a1_ = 2.0 * (k * k - 1.0) * norm;
    lp_a2_ = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
    lp_dt_ = dt;
    if (first) {  // start in steady state at the current value
      lp_z1_ = acc_lp_n_ * (1.0 - lp_b0_);
      lp_z2_ = acc_lp_n_ * (lp_b2_ - lp_a2_);
    }
  }
  const Eigen::Vector3d y = lp_b0_ * f_n + lp_z1_;
  lp_z1_ = lp_b1_ * f_n - lp_a1_ * y + lp_z2_;
  lp_z2_ = lp_b2_ * f_n - lp_a2_ * y;
  acc_lp_n_ = y;
}

void MekfFilter::measurement_update(double t) {
  // --- covariance propagation over the window (see the header comment) ----------------------
  const Eigen::Matrix3d g = -sum_c_dt_;
  const Eigen::Matrix3d a = p_.block<3, 3>(0, 0), b = p_.block<3, 3>(0, 3),
                        d = p_.block<3, 3>(3, 3);
  const Eigen::Matrix3d gd = g * d;
  const double sg2 = cfg_.gyro_noise_radps_rthz * cfg_.gyro_noise_radps_rthz;
  const double sb2 =
      cfg_.bias_estimation ? cfg_.gyro_bias_rw_radps2_rthz * cfg_.gyro_bias_rw_radps2_rthz : 0.0;
  Eigen::Matrix3d a2 = a + g * b.transpose() + b * g.transpose() + gd * g.transpose();
  a2.diagonal().array() += sg2 * t;
  a2.diagonal().head<2>().array() += cfg_.gyro_scale_noise * cfg_.gyro_scale_noise * sum_w2_dt_;
  p_.block<3, 3>(0, 0) = 0.5 * (a2 + a2.transpose());
  p_.block<3, 3>(0, 3) = b + gd;
  p_.block<3, 3>(3, 0) = p_.block<3, 3>(0, 3).transpose();
  p_.block<3, 3>(3, 3).diagonal().array() += sb2 * t;

  est_.flags.gated = false;
  est_.flags.accel_rejected = false;
  est_.flags.mag_used = false;
  if (n_f_ > 0) update_accel(acc_lp_n_);
  if (n_m_ > 0) update_mag(sum_m_n_ / n_m_, t);
  if (cfg_.bias_estimation && est_.flags.at_rest) update_rest();
  // Sequential updates: each one's innovation is taken relative to the corrections before it
  // (y - H dx), and the sum is injected once per window.
  if (!dx_.isZero(0.0)) inject(dx_);
  dx_.setZero();

  sum_c_dt_.setZero();
  sum_m_n_.setZero();
  sum_w2_dt_ = 0.0;
  window_s_ = 0.0;
  n_f_ = n_m_ = 0;
}

void MekfFilter::update_accel(const Eigen::Vector3d& f_n) {
  const double fn = f_n.norm();
  if (!(fn > 0.0) || std::abs(fn - cfg_.gravity_mps2) > cfg_.accel_reject_mps2) {
    est_.flags.accel_rejected = true;
    ++counters_.accel_rejected;
    return;
  }
  const double gm = cfg_.gravity_mps2;
  // Innovation (prediction is 0, minus H dx of the corrections already made this window).
  const Eigen::Vector2d y = gm * f_n.head<2>() / fn - Eigen::Vector2d(gm * dx_(1), -gm * dx_(0));
  Eigen::Matrix<double, 2, 6> h = Eigen::Matrix<double, 2, 6>::Zero();
  h(0, 1) = gm;
  h(1, 0) = -gm;
  const double sa = cfg_.accel_std_mps2;
  Eigen::Matrix2d r = Eigen::Matrix2d::Identity() * (sa * sa);
  Eigen::Matrix2d s = h * p_ * h.transpose() + r;
  const double d2 = y.dot(s.ldlt().solve(y));
  const double gate2 = cfg_.gate_sigma * cfg_.gate_sigma;
  if (d2 > gate2) {  // soft gate: the measurement is trusted only as far as the gate allows
    r *= d2 / gate2;
    s = h * p_ * h.transpose() + r;
    est_.flags.gated = true;
    ++counters_.gated;
  }
  Eigen::Matrix<double, 6, 2> k = p_ * h.transpose() * s.inverse();
  k.row(2).setZero();  // the accelerometer never changes heading
  // The low-passed measurement lags the state by about the filter's delay; with the full Kalman
  // gain the bias (an integrator) would oscillate. A reduced gain is still a valid (suboptimal)
  // gain: the Joseph form keeps P consistent with it.
  k.bottomRows<3>() *= cfg_.accel_bias_gain;
  const Vec6 dx = k * y;
  joseph<2>(p_, k, Eigen::Matrix<double, 2, 6>(h * p_), s);
  dx_ += dx;
}

void MekfFilter::update_mag(const Eigen::Vector3d& m_n, double t) {
  const double norm = m_n.norm();
  const double hnorm = std::hypot(m_n.x(), m_n.y());
  if (!(norm > 0.0) || hnorm < 1e-3 * norm) return;
  const double dip = std::atan2(m_n.z(), hnorm);
  if (!mag_ref_valid_) {
    mag_ref_norm_ = mag_cand_norm_ = norm;
    mag_ref_dip_rad_ = mag_cand_dip_rad_ = dip;
    mag_ref_valid_ = true;
  }
  if (time_since_init_s_ < cfg_.mag_init_time_s) {
    // Start-up: the reference follows the field (the first dip was taken with the first,
    // uncorrected tilt).
    const double a = std::min(1.0, t / 1.0);
    mag_ref_norm_ += a * (norm - mag_ref_norm_);
    mag_ref_dip_rad_ += a * (dip - mag_ref_dip_rad_);
    mag_cand_norm_ = mag_ref_norm_;
    mag_cand_dip_rad_ = mag_ref_dip_rad_;
  }
  // Disturbance check against the learned reference.
  const bool ok = std::abs(norm - mag_ref_norm_) < cfg_.mag_norm_tol * mag_ref_norm_ &&
                  std::abs(dip - mag_ref_dip_rad_) < cfg_.mag_dip_tol_rad;
  // Candidate for a new reference: a field that stays steady.
  const bool cand_ok = std::abs(norm - mag_cand_norm_) < cfg_.mag_norm_tol * mag_cand_norm_ &&
                       std::abs(dip - mag_cand_dip_rad_) < cfg_.mag_dip_tol_rad;
  if (cand_ok) {
    const double a = std::min(1.0, t / 2.0);
    mag_cand_norm_ += a * (norm - mag_cand_norm_);
    mag_cand_dip_rad_ += a * (dip - mag_cand_dip_rad_);
    mag_cand_time_s_ += t;
  } else {
    mag_cand_norm_ = norm;
    mag_cand_dip_rad_ = dip;
    mag_cand_time_s_ = 0.0;
  }
  if (ok) {
    mag_reject_time_s_ = 0.0;
    const double a = std::min(1.0, t / cfg_.mag_ref_tau_s);
    mag_ref_norm_ += a * (norm - mag_ref_norm_);
    mag_ref_dip_rad_ += a * (dip - mag_ref_dip_rad_);
  } else {
    mag_reject_time_s_ += t;
    if (mag_reject_time_s_ > cfg_.mag_reject_timeout_s &&
        mag_cand_time_s_ > cfg_.mag_new_time_s) {  // re-acquire: accept the new steady field
      mag_ref_norm_ = mag_cand_norm_;
      mag_ref_dip_rad_ = mag_cand_dip_rad_;
      mag_reject_time_s_ = 0.0;
    } else {
      est_.flags.mag_disturbed = true;
      ++counters_.mag_rejected;
      return;
    }
  }
  est_.flags.mag_disturbed = false;

  // Heading-only update: measured azimuth of the horizontal field vs. the declination.
  const double y = wrap_pi(cfg_.declination_rad - std::atan2(m_n.y(), m_n.x()) - dx_(2));
  const double sh = cfg_.mag_heading_std_rad;
  double r = sh * sh;
  double s = p_(2, 2) + r;
  const double d2 = y * y / s;
  const double gate2 = cfg_.gate_sigma * cfg_.gate_sigma;
  if (d2 > gate2) {
    r *= d2 / gate2;
    s = p_(2, 2) + r;
    est_.flags.gated = true;
    ++counters_.gated;
  }
  // H = [0 0 1 0 0 0]: HP is row 2 of P.
  Vec6 k = p_.col(2) / s;
  k(0) = 0.0;  // the magnetometer never changes inclination
  k(1) = 0.0;
  const Vec6 dx = k * y;
  joseph<1>(p_, k, Eigen::Matrix<double, 1, 6>(p_.row(2)), Eigen::Matrix<double, 1, 1>(s));
  dx_ += dx;
  est_.flags.mag_used = true;
}

void MekfFilter::update_rest() {
  // At rest the low-passed gyro measures the bias: z = gyro_lp - b_hat = db + v.
  const Eigen::Vector3d y = gyro_lp_ - bias_ - dx_.tail<3>();
  // H = [0 I]: HP is the bottom rows of P.
  const double sr = cfg_.rest_bias_std_radps;
  const Eigen::Matrix3d r = Eigen::Matrix3d::Identity() * (sr * sr);
  const Eigen::Matrix3d s = p_.block<3, 3>(3, 3) + r;
  const Eigen::Matrix<double, 6, 3> k = p_.rightCols<3>() * s.inverse();
  const Vec6 dx = k * y;
  joseph<3>(p_, k, Eigen::Matrix<double, 3, 6>(p_.bottomRows<3>()), s);
  dx_ += dx;
}

void MekfFilter::inject(const Eigen::Matrix<double, 6, 1>& dx) {
  // Error injection: q <- exp(e) q, b <- b + db. The NED-frame accelerometer low-pass was
  // accumulated with the old attitude, so it is rotated by the same correction.
  const Eigen::Quaterniond dq = quat_exp(dx.head<3>());
  q_ = (dq * q_).normalized();
  acc_lp_n_ = dq * acc_lp_n_;
  lp_z1_ = dq * lp_z1_;
  lp_z2_ = dq * lp_z2_;
  bias_ += dx.tail<3>();
}

void MekfFilter::publish() {
  est_.q_nb = q_;
  est_.gyro_bias_radps = bias_;
  est_.attitude_cov_rad2 = p_.block<3, 3>(0, 0);
  est_.attitude_cov_rad2.diagonal().array() +=
      cfg_.gyro_noise_radps_rthz * cfg_.gyro_noise_radps_rthz * window_s_;
  est_.gyro_bias_cov = p_.block<3, 3>(3, 3);
}

}  // namespace ahrs::est
