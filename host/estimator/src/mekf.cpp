// `mekf`: the default filter, a multiplicative (error-state) EKF.
//
// Nominal state: q (body -> NED), b (gyro bias, body), k (gyro scale correction per body axis).
// Error state x = (e, db, dk), 9:
//   q = exp(e) (x) q_hat   (e: rotation vector in NED),   b = b_hat + db,   k = k_hat + dk.
// Propagation per sample, with the rate w = (1 - k_hat) (gyro - b_hat) per axis:
//   q_hat <- q_hat (x) exp(w dt)   (eq. 9, exact for constant w)
//   e' = -C_nb (db + diag(u) dk) - C_nb n,  db' = n_b,  dk' = n_k   (u = gyro - b_hat)
//   =>  F = [I  -C dt  -C diag(u) dt; 0  I  0; 0  0  I].
// Because every F is unipotent of this form, the product over a window of samples is
// [I  -sum(C dt)  -sum(C diag(u) dt); 0 I 0; 0 0 I] exactly, so the covariance is propagated once
// per update window (update_period_s) with the accumulated sums: the per-sample cost is the
// quaternion step and a few sums. A scale error turns the heading by the scale times the angle
// turned about each axis (BROAD's slow rotation turns 3830 deg about the vertical), which neither
// the bias nor white noise describes; the field and the accelerometer observe it through e.
// Process noise n: white noise (density measured at rest) and an error proportional to the rate
// that the scale state leaves (misalignment: relative density gyro_scale_noise),
// C diag(w^2) C^T dt; the scale's random walk n_k (gyro_scale_rw_rthz).
// Measurements, once per window, expressed in NED with the current q_hat:
//   accelerometer: a = LP(C f), the NED specific force low-passed (2nd-order Butterworth, time
//                  constant tau): the mean acceleration of a bounded motion is zero, so a is
//                  gravity. g a_xy/|a| ~ H_e LP(e), H_e = [0 g 0; -g 0 0] (tilt only; its gain on
//                  heading is zeroed). The low-pass sees the error of the last tau seconds, which
//                  a bias error made grow: LP(e) = e + M db + c with M = Phi - LP(Phi),
//                  Phi = integral of C dt, and c = M b_hat - (Phib - LP(Phib)), Phib = integral
//                  of C b_hat dt (the bias actually used). So H = [H_e, H_e M]: the bias is
//                  observed in motion on the two horizontal earth axes, with the lag modelled.
//   magnetometer:  heading of mean(C m) in the horizontal plane vs. declination: e_z and, by
//                  tan(dip), the tilt about the field's horizontal direction (update_mag); its
//                  gain on tilt is zeroed, so a disturbed field can never tilt the estimate.
//   rest:          low-passed gyro = b + noise, when at rest.
// Each update: soft Mahalanobis gate (R inflated so that the normalised innovation is at the
// gate; counted), Joseph form, symmetric P with a variance floor, then one error injection.
#include <algorithm>
#include <cmath>

#include "ahrs/est/frames.hpp"
#include "ahrs/est/mekf_filter.hpp"

namespace ahrs::est {

namespace {
using Mat = MekfFilter::Mat;
using Vec = MekfFilter::Vec;
constexpr int kN = MekfFilter::kStates;
constexpr double kVarFloor = 1e-14;
constexpr double kMinNoiseSamples = 300.0;  // rest samples before the measured noise is used
constexpr double kMaxMagDelayS = 0.05;      // bound of the learned magnetometer delay
// Innovations beyond this angle (20 deg; sin and angle differ by 2 %) are outside the linear
// range of the measurement models: they correct the attitude but teach nothing about the bias.
constexpr double kLinearRad = 0.35;

/// Joseph-form update P = (I - K H) P (I - K H)^T + K R K^T for an M-row measurement, expanded
/// as P - K (HP) - (HP)^T K^T + K S K^T with S = H P H^T + R (exact for any gain K, so it stays
/// valid for the partly zeroed gains below).
template <int M>
void joseph(Mat& p, const Eigen::Matrix<double, kN, M>& k, const Eigen::Matrix<double, M, kN>& hp,
            const Eigen::Matrix<double, M, M>& s) {
  // Coefficient-based products: at this size Eigen's default (blocked GEMM) costs more.
  const Mat khp = k.lazyProduct(hp);
  const Eigen::Matrix<double, kN, M> ks = k.lazyProduct(s);
  p += ks.lazyProduct(k.transpose()) - khp - khp.transpose();  // symmetric but for rounding:
                                                               // measurement_update restores it
  for (int i = 0; i < kN; ++i) p(i, i) = std::max(p(i, i), kVarFloor);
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

template <typename T>
void rotate_state(const Eigen::Matrix3d& r, Butterworth2::State<T>& s) {
  s.y = r * s.y;
  s.z1 = r * s.z1;
  s.z2 = r * s.z2;
}
}  // namespace

MekfFilter::MekfFilter(const FilterConfig& cfg) : cfg_(cfg) {}

void MekfFilter::reset() {
  const FilterConfig cfg = cfg_;
  *this = MekfFilter(cfg);
}

double MekfFilter::gyro_noise_radps_rthz() const {
  if (noise_n_ < kMinNoiseSamples) return cfg_.gyro_noise_radps_rthz;
  // Per axis: variance per sample sigma^2 = density^2 / dt.
  return std::max(std::sqrt(noise_sum_sq_ / (3.0 * noise_n_) * (noise_sum_dt_ / noise_n_)), 1e-7);
}

void MekfFilter::initialise(const ImuSample& s, bool use_mag, bool keep_bias) {
  q_ = attitude_from_accel_mag(s.accel_mps2, s.mag, use_mag, cfg_.declination_rad);
  rate_ = Eigen::Vector3d::Zero();
  const double tilt0 = 0.05, head0 = use_mag ? 0.2 : 1.0;  // rad, 1 sigma
  const Eigen::Matrix3d bias_cov = p_.block<3, 3>(3, 3);
  const Eigen::Matrix3d scale_cov = p_.block<3, 3>(6, 6);
  p_.setZero();
  p_.diagonal().head<3>() << tilt0 * tilt0, tilt0 * tilt0, head0 * head0;
  if (keep_bias && bias_cov.allFinite() && bias_cov.trace() > 0.0 && bias_.allFinite()) {
    p_.block<3, 3>(3, 3) = bias_cov;
  } else {
    bias_.setZero();
    const double b0 = cfg_.bias_estimation ? cfg_.gyro_bias_init_std_radps : 0.0;
    p_.diagonal().segment<3>(3).setConstant(std::max(b0 * b0, kVarFloor));
  }
  if (keep_bias && scale_cov.allFinite() && scale_cov.trace() > 0.0 && scale_.allFinite()) {
    p_.block<3, 3>(6, 6) = scale_cov;
  } else {
    scale_.setZero();
    const double k0 = cfg_.gyro_scale_estimation ? cfg_.gyro_scale_init_std : 0.0;
    p_.diagonal().tail<3>().setConstant(std::max(k0 * k0, kVarFloor));
  }
  reset_window();
  mag_mean_valid_ = false;
  gyro_lp_ = s.gyro_radps;
  acc_lp_ = s.accel_mps2;
  acc_started_ = win_started_ = false;  // steady state at the first filtered sample
  acc_lp_n_.y = q_ * s.accel_mps2;
  phi_.setZero();
  phib_.setZero();
  phis_.setZero();
  phisk_.setZero();
  rest_time_s_ = 0.0;
  rest_anchor_ = s.gyro_radps;
  time_since_init_s_ = 0.0;
  initialise_mag_reference(s, use_mag);
  est_.flags.initialised = true;
  est_.flags.mag_disturbed = false;
  est_.flags.at_rest = false;
}

void MekfFilter::initialise_mag_reference(const ImuSample& s, bool use_mag) {
  mag_ref_valid_ = use_mag;
  if (use_mag) {
    const Eigen::Vector3d m_n = q_ * s.mag;
    mag_ref_norm_ = m_n.norm();
    mag_ref_dip_rad_ = std::atan2(m_n.z(), std::hypot(m_n.x(), m_n.y()));
  }
  mag_cand_norm_ = mag_ref_norm_;
  mag_cand_dip_rad_ = mag_ref_dip_rad_;
  mag_cand_turn_rad_ = 0.0;
  mag_cand_yaw_rad_ = 0.0;
  mag_reject_time_s_ = 0.0;
  mag_clean_time_s_ = 0.0;
}

const Estimate& MekfFilter::update(const ImuSample& s) {
  double dt = 0.0;
  const auto action = gate_.classify(s, counters_, est_.flags, cfg_, dt);
  if (action == SampleGate::Action::kReject) return est_;
  const bool use_mag = cfg_.mag_enabled && mag_usable(s);
  if (!use_mag) ++counters_.mag_ignored;
  bool updated = false;
  if (action == SampleGate::Action::kInitialise) {
    initialise(s, use_mag, counters_.reinitialisations > 1);
    est_.flags.gated = est_.flags.accel_rejected = est_.flags.mag_used = false;
  } else {
    propagate(s, use_mag, dt);
    if (cfg_.rest_detection) detect_rest(s, dt);
    if (window_s_ >= cfg_.update_period_s) {
      measurement_update(window_s_);
      updated = true;
    }
  }
  est_.t_s = s.t_s;
  publish();
  // Cannot happen with bounded input; never emit NaN. What the measurement update changes is
  // checked after it, the rest after every sample.
  if (!state_finite(updated)) {
    ++counters_.state_resets;
    initialise(s, use_mag, false);
    publish();
  }
  return est_;
}

bool MekfFilter::state_finite(bool after_update) const {
  if (!q_.coeffs().allFinite() || !acc_lp_n_.y.allFinite()) return false;
  if (!after_update) return est_.attitude_cov_rad2.diagonal().allFinite();
  return bias_.allFinite() && scale_.allFinite() && p_.allFinite() && phi_.allFinite() &&
         phib_.allFinite() && phis_.allFinite() && phisk_.allFinite() &&
         est_.attitude_cov_rad2.allFinite();
}

void MekfFilter::propagate(const ImuSample& s, bool use_mag, double dt) {
  // Strapdown step, eq. (9) with the bias removed and the scale corrected.
  const Eigen::Vector3d u = s.gyro_radps - bias_;
  const Eigen::Vector3d w = u - scale_.cwiseProduct(u);
  rate_ = w;
  // small_exp is unit within 1e-12, so the product stays unit to well within 1e-9 over 16
  // samples: normalised every 16th sample of a window and once per window (measurement_update).
  q_ = q_ * small_exp(w * dt);
  const Eigen::Matrix3d c = q_.toRotationMatrix();  // C_nb: body -> NED
  sum_c_dt_.noalias() += c * dt;
  sum_cw_dt_.noalias() += c * (u * dt).asDiagonal();
  sum_w2_dt_ += w.cwiseAbs2() * dt;
  window_s_ += dt;
  time_since_init_s_ += dt;
  const Eigen::Vector3d f_n = c * s.accel_mps2;
  acc_coeffs_.set(cfg_.accel_lp_tau_s, dt);
  if (!acc_started_) {  // steady state at the start-up attitude's specific force
    acc_coeffs_.start(acc_lp_n_, acc_lp_n_.y);
    acc_started_ = true;
  }
  acc_coeffs_.step(acc_lp_n_, f_n);
  ++n_f_;
  if ((n_f_ & 15) == 0) q_.normalize();
  if (use_mag) {
    // The magnetometer sample may describe the field some delay d ago (its own filter or sample
    // timing): m_b(t) = m - d w x m. Both sums are kept so that d can be learned (learn_mag_delay).
    sum_m_n_.noalias() += c * s.mag;
    sum_u_n_.noalias() += c * w.cross(s.mag);
    ++n_m_;
  }
}

void MekfFilter::detect_rest(const ImuSample& s, double dt) {
  // Rest: the raw rate and the specific force stay close to their 0.5 s low-passes, the
  // low-passed rate stays constant since the rest began (a slow swing's turning point has a small
  // but changing rate) and lies near the bias estimate (or within 3 sigma of it while the bias is
  // still uncertain). All comparisons on squared norms (no square root per sample).
  const double a = std::min(1.0, dt / 0.5);
  gyro_lp_ += a * (s.gyro_radps - gyro_lp_);
  acc_lp_ += a * (s.accel_mps2 - acc_lp_);
  const double gyro_th2 = cfg_.rest_gyro_th_radps * cfg_.rest_gyro_th_radps;
  const double rate_th2 = std::max(gyro_th2, 3.0 * p_.block<3, 3>(3, 3).trace());  // (3 sigma)^2
  const double dev2 = (s.gyro_radps - gyro_lp_).squaredNorm();
  const bool still =
      dev2 < gyro_th2 && (gyro_lp_ - bias_).squaredNorm() < rate_th2 &&
      (s.accel_mps2 - acc_lp_).squaredNorm() < cfg_.rest_accel_th_mps2 * cfg_.rest_accel_th_mps2;
  if (!still || rest_time_s_ == 0.0 ||
      (gyro_lp_ - rest_anchor_).squaredNorm() > cfg_.rest_rate_th_radps * cfg_.rest_rate_th_radps) {
    rest_anchor_ = gyro_lp_;
    rest_time_s_ = still ? dt : 0.0;
  } else {
    rest_time_s_ += dt;
  }
  const bool was_at_rest = est_.flags.at_rest;
  est_.flags.at_rest = rest_time_s_ >= cfg_.rest_min_time_s;
  if (!est_.flags.at_rest) return;
  if (!was_at_rest && cfg_.bias_estimation) {
    p_.block<3, 3>(3, 3).diagonal().array() +=
        cfg_.rest_bias_reopen_std_radps * cfg_.rest_bias_reopen_std_radps;
  }
  if (cfg_.gyro_noise_learning) {
    noise_sum_sq_ += dev2;
    noise_sum_dt_ += dt;
    noise_n_ += 1.0;
  }
}

void MekfFilter::measurement_update(double t) {
  propagate_covariance(t);
  // Lag model of the accelerometer's bias observation, low-passed at the window rate.
  phi_ += sum_c_dt_;
  phib_.noalias() += sum_c_dt_ * bias_;
  phis_ += sum_cw_dt_;
  phisk_.noalias() += sum_cw_dt_ * scale_;
  win_coeffs_.set(cfg_.accel_lp_tau_s, t);
  if (!win_started_) {
    win_coeffs_.start(phi_lp_, Eigen::Matrix3d(phi_ - sum_c_dt_));
    win_coeffs_.start(phib_lp_, Eigen::Vector3d(phib_ - sum_c_dt_ * bias_));
    win_coeffs_.start(phis_lp_, Eigen::Matrix3d(phis_ - sum_cw_dt_));
    win_coeffs_.start(phisk_lp_, Eigen::Vector3d(phisk_ - sum_cw_dt_ * scale_));
    win_started_ = true;
  }
  win_coeffs_.step(phi_lp_, phi_);
  win_coeffs_.step(phib_lp_, phib_);
  win_coeffs_.step(phis_lp_, phis_);
  win_coeffs_.step(phisk_lp_, phisk_);

  est_.flags.gated = false;
  est_.flags.accel_rejected = false;
  est_.flags.mag_used = false;
  if (n_f_ > 0) update_accel();
  if (n_m_ > 0) {
    const Eigen::Vector3d a = sum_m_n_ / n_m_, u = sum_u_n_ / n_m_;
    update_mag(a - mag_delay_s_ * u, t);
    if (cfg_.mag_delay_learning && est_.flags.mag_used && !est_.flags.mag_disturbed) {
      learn_mag_delay(a, u, t);
    }
  }
  if (cfg_.bias_estimation && est_.flags.at_rest) update_rest();
  // Sequential updates: each one's innovation is taken relative to the corrections before it
  // (y - H dx), and the sum is injected once per window.
  p_ = 0.5 * (p_ + p_.transpose());
  if (!dx_.isZero(0.0)) inject(dx_);
  q_.normalize();
  reset_window();
}

// The correction and the sums of one update window start from zero.
void MekfFilter::reset_window() {
  dx_.setZero();
  sum_c_dt_.setZero();
  sum_cw_dt_.setZero();
  sum_w2_dt_.setZero();
  sum_m_n_.setZero();
  sum_u_n_.setZero();
  window_s_ = 0.0;
  n_f_ = n_m_ = 0;
}

void MekfFilter::learn_mag_delay(const Eigen::Vector3d& a, const Eigen::Vector3d& u, double t) {
  // A delay d shifts the NED field by -d u, u = mean(C (w x m)), a term that turns with the
  // motion, while the earth's field stays put: d is the least-squares fit of the window fields'
  // deviations from their running mean onto u (sums forgotten over mag_delay_tau_s). Learned
  // only from undisturbed fields; used once the motion seen is enough to pin it down.
  if (!mag_mean_valid_) {
    mag_mean_n_ = a - mag_delay_s_ * u;
    mag_mean_valid_ = true;
    return;
  }
  const double keep = std::exp(-t / cfg_.mag_delay_tau_s);
  delay_suu_ = keep * delay_suu_ + u.squaredNorm() * t;
  delay_sur_ = keep * delay_sur_ + u.dot(a - mag_mean_n_) * t;
  // Enough information: the sums of (|w| |m_h| t)^2 equivalent to 10 s at 1 rad/s.
  if (delay_suu_ > 10.0 * mag_mean_n_.squaredNorm()) {
    mag_delay_s_ = std::clamp(delay_sur_ / delay_suu_, -kMaxMagDelayS, kMaxMagDelayS);
  }
  const double k = std::min(1.0, t / cfg_.mag_ref_tau_s);
  mag_mean_n_ += k * (a - mag_delay_s_ * u - mag_mean_n_);
}

void MekfFilter::propagate_covariance(double t) {
  // P <- F P F^T + Q with F = [I G Gs; 0 I 0; 0 0 I], G = -sum(C dt), Gs = -sum(C diag(u) dt)
  // (see the header comment). With P = [A B E; B' D F; E' F' K] only the first block row and
  // column change: X1 = B + G D + Gs F', X2 = E + G F + Gs K, A <- A + G B' + Gs E' + X1 G' +
  // X2 Gs'.
  const Eigen::Matrix3d g = -sum_c_dt_, gs = -sum_cw_dt_;
  const Eigen::Matrix3d a = p_.block<3, 3>(0, 0), b = p_.block<3, 3>(0, 3),
                        d = p_.block<3, 3>(3, 3), e = p_.block<3, 3>(0, 6),
                        f = p_.block<3, 3>(3, 6), kk = p_.block<3, 3>(6, 6);
  const Eigen::Matrix3d x1 = b + g * d + gs * f.transpose();
  const Eigen::Matrix3d x2 = e + g * f + gs * kk;
  const double sg = gyro_noise_radps_rthz();
  const double sb2 =
      cfg_.bias_estimation ? cfg_.gyro_bias_rw_radps2_rthz * cfg_.gyro_bias_rw_radps2_rthz : 0.0;
  Eigen::Matrix3d a2 =
      a + g * b.transpose() + gs * e.transpose() + x1 * g.transpose() + x2 * gs.transpose();
  a2.diagonal().array() += sg * sg * t;
  // Rate-proportional gyro error: body noise diag(s^2 w^2 dt), rotated into NED.
  const Eigen::Matrix3d c = q_.toRotationMatrix();
  const double ss2 = cfg_.gyro_scale_noise * cfg_.gyro_scale_noise;
  a2.noalias() += c * (ss2 * sum_w2_dt_).asDiagonal() * c.transpose();
  p_.block<3, 3>(0, 0) = 0.5 * (a2 + a2.transpose());
  p_.block<3, 3>(0, 3) = x1;
  p_.block<3, 3>(3, 0) = x1.transpose();
  p_.block<3, 3>(0, 6) = x2;
  p_.block<3, 3>(6, 0) = x2.transpose();
  p_.block<3, 3>(3, 3).diagonal().array() += sb2 * t;
  if (cfg_.gyro_scale_estimation) {
    p_.block<3, 3>(6, 6).diagonal().array() +=
        cfg_.gyro_scale_rw_rthz * cfg_.gyro_scale_rw_rthz * t;
  }
}

void MekfFilter::soft_gate(double d2, double& r_scale) {
  // Soft gate: beyond gate_sigma the measurement is trusted only as far as the gate allows.
  const double gate2 = cfg_.gate_sigma * cfg_.gate_sigma;
  r_scale = 1.0;
  if (d2 > gate2) {
    r_scale = d2 / gate2;
    est_.flags.gated = true;
    ++counters_.gated;
  }
}

void MekfFilter::update_accel() {
  const Eigen::Vector3d& f_n = acc_lp_n_.y;
  const double fn = f_n.norm();
  if (!(fn > 0.0) || std::abs(fn - cfg_.gravity_mps2) > cfg_.accel_reject_mps2) {
    est_.flags.accel_rejected = true;
    ++counters_.accel_rejected;
    return;
  }
  const double gm = cfg_.gravity_mps2;
  Eigen::Matrix<double, 2, 3> he;
  he << 0, gm, 0, -gm, 0, 0;
  Eigen::Matrix<double, 2, kN> h;
  h.leftCols<3>() = he;
  // The lag model of the bias, and the same for the scale correction (its rate term C diag(u)).
  const Eigen::Matrix3d m = phi_ - phi_lp_.y;
  const Eigen::Matrix3d ms = phis_ - phis_lp_.y;
  const Eigen::Vector3d known =
      m * bias_ - (phib_ - phib_lp_.y) + ms * scale_ - (phisk_ - phisk_lp_.y);
  h.middleCols<3>(3) = cfg_.bias_estimation ? Eigen::Matrix<double, 2, 3>(he * m)
                                            : Eigen::Matrix<double, 2, 3>::Zero();
  h.rightCols<3>() = cfg_.gyro_scale_estimation ? Eigen::Matrix<double, 2, 3>(he * ms)
                                                : Eigen::Matrix<double, 2, 3>::Zero();
  // Innovation: measured minus predicted (the known lag term and the corrections so far).
  const Eigen::Vector2d y = gm * f_n.head<2>() / fn - he * known - h * dx_;
  const Eigen::Matrix<double, 2, kN> hp = h.lazyProduct(p_);
  const double sa = cfg_.accel_std_mps2;
  Eigen::Matrix2d s = hp.lazyProduct(h.transpose());
  s.diagonal().array() += sa * sa;
  double r_scale = 1.0;
  Eigen::Matrix2d s_inv = s.inverse();  // closed form at 2 x 2
  soft_gate(y.dot(s_inv * y), r_scale);
  if (r_scale > 1.0) {
    s.diagonal().array() += (r_scale - 1.0) * sa * sa;
    s_inv = s.inverse();
  }
  Eigen::Matrix<double, kN, 2> k = hp.transpose().lazyProduct(s_inv);
  k.row(2).setZero();  // the accelerometer never changes heading
  // A gated innovation, or one beyond the model's linear range (a start in motion), is not a
  // bias measurement: it corrects the tilt only.
  // Nor is one while the low-pass still holds the start-up transient (the first 2 tau), which the
  // lag model does not describe.
  if (r_scale > 1.0 || y.norm() > kLinearRad * gm ||
      time_since_init_s_ < 2.0 * cfg_.accel_lp_tau_s) {
    k.bottomRows<6>().setZero();
  }
  if (!cfg_.gyro_scale_estimation) k.bottomRows<3>().setZero();
  joseph<2>(p_, k, hp, s);
  dx_ += k * y;
}

bool MekfFilter::mag_consistent(double norm, double dip, double yaw_innov, double yaw_std,
                                double t) {
  if (!mag_ref_valid_) {
    mag_ref_norm_ = norm;
    mag_ref_dip_rad_ = dip;
    mag_ref_valid_ = true;
  }
  const bool starting = time_since_init_s_ < cfg_.mag_init_time_s;
  // Start-up: the reference follows the field (the first dip came with the uncorrected tilt);
  // later it follows slowly while the field matches it.
  const double a = std::min(1.0, t / (starting ? 1.0 : cfg_.mag_ref_tau_s));
  const auto near = [&](double ref_norm, double ref_dip) {
    return std::abs(norm - ref_norm) < cfg_.mag_norm_tol * ref_norm &&
           std::abs(dip - ref_dip) < cfg_.mag_dip_tol_rad;
  };
  // The field's azimuth must also agree with the heading the gyro carried: a magnet on the sensor
  // can give the reference's norm and dip at moments while pointing tens of degrees off.
  const double tol = cfg_.mag_heading_tol_rad;
  const bool check_yaw = tol > 0.0;
  const bool heading_ok = !check_yaw || std::abs(yaw_innov) < tol + 3.0 * yaw_std;
  if (starting || (near(mag_ref_norm_, mag_ref_dip_rad_) && heading_ok)) {
    mag_ref_norm_ += a * (norm - mag_ref_norm_);
    mag_ref_dip_rad_ += a * (dip - mag_ref_dip_rad_);
    mag_clean_time_s_ += t;
    mag_cand_norm_ = norm;
    mag_cand_dip_rad_ = dip;
    mag_cand_yaw_rad_ = yaw_innov;
    mag_cand_turn_rad_ = 0.0;
    return starting || mag_clean_time_s_ >= cfg_.mag_min_clean_s;
  }
  mag_clean_time_s_ = 0.0;
  // Disturbed. Candidate for a new reference: a field that stays consistent while the sensor
  // turns. A field carried by the sensor (a magnet on it) turns with it in NED, so it cannot stay
  // consistent through a turn; at rest every field looks steady, so rest earns no credit. A new
  // place's field keeps its azimuth's offset from the gyro's heading as the sensor turns, a
  // carried one does not.
  const double dyaw = wrap_pi(yaw_innov - mag_cand_yaw_rad_);
  if (near(mag_cand_norm_, mag_cand_dip_rad_) && (!check_yaw || std::abs(dyaw) < tol)) {
    mag_cand_norm_ += a * (norm - mag_cand_norm_);
    mag_cand_dip_rad_ += a * (dip - mag_cand_dip_rad_);
    mag_cand_yaw_rad_ = wrap_pi(mag_cand_yaw_rad_ + a * dyaw);
    mag_cand_turn_rad_ += std::sqrt(sum_w2_dt_.sum() * t);  // |w| t for a steady rate
  } else {
    mag_cand_norm_ = norm;
    mag_cand_dip_rad_ = dip;
    mag_cand_yaw_rad_ = yaw_innov;
    mag_cand_turn_rad_ = 0.0;
  }
  if (mag_cand_turn_rad_ < cfg_.mag_new_turn_rad) return false;
  mag_ref_norm_ = mag_cand_norm_;  // a new field, consistent through the turns
  mag_ref_dip_rad_ = mag_cand_dip_rad_;
  mag_clean_time_s_ = cfg_.mag_min_clean_s;
  return true;
}

void MekfFilter::update_mag(const Eigen::Vector3d& m_n, double t) {
  const double norm = m_n.norm();
  const double hnorm = std::hypot(m_n.x(), m_n.y());
  if (!(norm > 0.0) || hnorm < 1e-3 * norm) return;
  const double dip = std::atan2(m_n.z(), hnorm);
  // Heading update: measured azimuth of the horizontal field vs. the declination. A tilt error
  // moves the horizontal field too, by tan(dip) (2.6-2.9 on BROAD) times the tilt about the
  // field's horizontal direction: with m = C_hat m_true = m_true - e x m_true the azimuth's error
  // is -e_z + Z (m_x e_x + m_y e_y) / H^2, so H = [-Z m_x / H^2, -Z m_y / H^2, 1, 0 ... 0]. The
  // tilt's uncertainty thus enters S, and the accelerometer's tilt correction of this window
  // enters the innovation (y - H dx).
  Eigen::Matrix<double, 1, kN> h = Eigen::Matrix<double, 1, kN>::Zero();
  const double zh2 = m_n.z() / (hnorm * hnorm);
  h(0) = -zh2 * m_n.x();
  h(1) = -zh2 * m_n.y();
  h(2) = 1.0;
  const double y = wrap_pi(cfg_.declination_rad - std::atan2(m_n.y(), m_n.x()) - h.dot(dx_));
  const Eigen::Matrix<double, 1, kN> hp = h.lazyProduct(p_);
  const double s_state = hp.dot(h);
  double r_factor = 1.0;
  if (mag_consistent(norm, dip, y, std::sqrt(std::max(s_state, 0.0)), t)) {
    mag_reject_time_s_ = 0.0;
    est_.flags.mag_disturbed = false;
  } else {
    mag_reject_time_s_ += t;
    est_.flags.mag_disturbed = true;
    ++counters_.mag_rejected;
    // A long rejection: a disturbed field is better than unbounded drift, with 4x the variance.
    if (mag_reject_time_s_ <= cfg_.mag_reject_timeout_s) return;
    r_factor = 4.0;
  }
  // At rest the field does not change, so its error is the sensor's noise and a constant offset
  // of the place; in motion the field's errors from place to place come on top.
  const double sh = est_.flags.at_rest ? cfg_.mag_heading_rest_std_rad : cfg_.mag_heading_std_rad;
  const double r = sh * sh * r_factor;
  double s = s_state + r;
  double r_scale = 1.0;
  soft_gate(y * y / s, r_scale);
  s += (r_scale - 1.0) * r;
  Vec k = hp.transpose() / s;
  k(0) = 0.0;  // the magnetometer never changes inclination
  k(1) = 0.0;
  if (r_scale > 1.0 || std::abs(y) > kLinearRad) k.tail<6>().setZero();  // as in update_accel
  if (!cfg_.gyro_scale_estimation) k.tail<3>().setZero();
  joseph<1>(p_, k, hp, Eigen::Matrix<double, 1, 1>(s));
  dx_ += k * y;
  est_.flags.mag_used = true;
}

void MekfFilter::update_rest() {
  // At rest the low-passed gyro measures the bias: z = gyro_lp - b_hat = db + v.
  const Eigen::Vector3d y = gyro_lp_ - bias_ - dx_.segment<3>(3);
  // H = [0 I 0]: HP is the bias rows of P.
  const double sr = cfg_.rest_bias_std_radps;
  const Eigen::Matrix3d s = p_.block<3, 3>(3, 3) + Eigen::Matrix3d::Identity() * (sr * sr);
  Eigen::Matrix<double, kN, 3> k = p_.middleCols<3>(3).lazyProduct(s.inverse());
  if (!cfg_.gyro_scale_estimation) k.bottomRows<3>().setZero();
  joseph<3>(p_, k, Eigen::Matrix<double, 3, kN>(p_.middleRows<3>(3)), s);
  dx_ += k * y;
}

void MekfFilter::inject(const Vec& dx) {
  // Error injection: q <- exp(e) q, b <- b + db, k <- k + dk. Everything accumulated in NED with
  // the old attitude (the accelerometer low-pass, the lag models) is rotated by the same
  // correction.
  const Eigen::Quaterniond dq = quat_exp(dx.head<3>());
  q_ = dq * q_;  // normalised by measurement_update, right after
  const Eigen::Matrix3d r = dq.toRotationMatrix();
  rotate_state(r, acc_lp_n_);
  phi_ = r * phi_;
  phib_ = r * phib_;
  phis_ = r * phis_;
  phisk_ = r * phisk_;
  rotate_state(r, phi_lp_);
  rotate_state(r, phib_lp_);
  rotate_state(r, phis_lp_);
  rotate_state(r, phisk_lp_);
  // No working gyro has a bias beyond five times the initial uncertainty.
  const double clip = 5.0 * cfg_.gyro_bias_init_std_radps;
  bias_ = (bias_ + dx.segment<3>(3)).cwiseMax(-clip).cwiseMin(clip);
  // Nor a scale error beyond five times its initial uncertainty.
  const double sclip = 5.0 * cfg_.gyro_scale_init_std;
  scale_ = (scale_ + dx.tail<3>()).cwiseMax(-sclip).cwiseMin(sclip);
}

void MekfFilter::publish() {
  // The output is the attitude gyro_delay_s later: the gyro's samples lag the motion by that much
  // (its own filter's group delay), so the state, built from them, lags too. The state itself is
  // not moved.
  est_.q_nb = cfg_.gyro_delay_s != 0.0 ? q_ * small_exp(rate_ * cfg_.gyro_delay_s) : q_;
  est_.gyro_bias_radps = bias_;
  est_.attitude_cov_rad2 = p_.block<3, 3>(0, 0);
  const double sg = gyro_noise_radps_rthz();
  // The process noise of the window so far (none right after a start: 0 * inf would be NaN).
  if (window_s_ > 0.0) est_.attitude_cov_rad2.diagonal().array() += sg * sg * window_s_;
  est_.gyro_bias_cov = p_.block<3, 3>(3, 3);
}

}  // namespace ahrs::est
