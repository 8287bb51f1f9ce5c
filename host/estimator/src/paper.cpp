// `paper`: the quaternion Kalman filter of Zhang, Pei, Luo (2007), section 3.2.
// Equation numbers refer to that paper.
#include <algorithm>
#include <cmath>

#include "ahrs/est/frames.hpp"
#include "ahrs/est/paper_filter.hpp"
#include "internal.hpp"

namespace ahrs::est {

namespace {
using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using Mat34 = Eigen::Matrix<double, 3, 4>;

/// Xi(q): q (x) [0, v] = Xi(q) v (4 x 3). Used for the process noise input Gamma.
Eigen::Matrix<double, 4, 3> xi(const Vec4& q) {
  Eigen::Matrix<double, 4, 3> m;
  m << -q(1), -q(2), -q(3),  //
      q(0), -q(3), q(2),     //
      q(3), q(0), -q(1),     //
      -q(2), q(1), q(0);
  return m;
}
}  // namespace

PaperFilter::PaperFilter(const FilterConfig& cfg) : cfg_(cfg) { reset(); }

void PaperFilter::reset() {
  gate_.reset();
  est_ = Estimate{};
  counters_ = Counters{};
  x_ = Vec4(1, 0, 0, 0);
  p_.setZero();
}

Eigen::Matrix4d PaperFilter::omega(const Eigen::Vector3d& w) {
  // Eq. (9): q' = 1/2 Omega q, Omega = [0 -p -q -r; p 0 r -q; q -r 0 p; r q -p 0].
  const double p = w.x(), q = w.y(), r = w.z();
  Mat4 m;
  m << 0, -p, -q, -r,  //
      p, 0, r, -q,     //
      q, -r, 0, p,     //
      r, q, -p, 0;
  return m;
}

Eigen::Vector3d PaperFilter::h(const Vec4& q) {
  // Eq. (17), pitch with arcsin (eq. 6's arctan is a misprint).
  const double q0 = q(0), q1 = q(1), q2 = q(2), q3 = q(3);
  const double c = std::clamp(2.0 * (q1 * q3 - q0 * q2), -1.0, 1.0);
  return {std::atan2(2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)), -std::asin(c),
          std::atan2(2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q2 * q2 + q3 * q3))};
}

Eigen::Matrix<double, 3, 4> PaperFilter::jacobian(const Vec4& q) {
  // Eq. (16): H = [dh/dq0 dh/dq1 dh/dq2 dh/dq3] of eq. (17), derived by hand:
  //   roll  = atan2(a, b), a = 2(q2 q3 + q0 q1), b = 1 - 2(q1^2 + q2^2)
  //           d roll = (b da - a db) / (a^2 + b^2)
  //   pitch = -asin(c),    c = 2(q1 q3 - q0 q2),  d pitch = -dc / sqrt(1 - c^2)
  //   yaw   = atan2(d, e), d = 2(q1 q2 + q0 q3), e = 1 - 2(q2^2 + q3^2)
  const double q0 = q(0), q1 = q(1), q2 = q(2), q3 = q(3);
  const double a = 2.0 * (q2 * q3 + q0 * q1), b = 1.0 - 2.0 * (q1 * q1 + q2 * q2);
  const double c = 2.0 * (q1 * q3 - q0 * q2);
  const double d = 2.0 * (q1 * q2 + q0 * q3), e = 1.0 - 2.0 * (q2 * q2 + q3 * q3);
  const Eigen::RowVector4d da(2 * q1, 2 * q0, 2 * q3, 2 * q2), db(0, -4 * q1, -4 * q2, 0);
  const Eigen::RowVector4d dc(-2 * q2, 2 * q3, -2 * q0, 2 * q1);
  const Eigen::RowVector4d dd(2 * q3, 2 * q2, 2 * q1, 2 * q0), de(0, 0, -4 * q2, -4 * q3);
  const double nab = std::max(a * a + b * b, 1e-300), nde = std::max(d * d + e * e, 1e-300);
  const double sc = std::sqrt(std::max(1.0 - c * c, 1e-300));
  Mat34 hm;
  hm.row(0) = (b * da - a * db) / nab;
  hm.row(1) = -dc / sc;
  hm.row(2) = (e * dd - d * de) / nde;
  return hm;
}

Eigen::Vector3d PaperFilter::measure_euler(const Eigen::Vector3d& f, const Eigen::Vector3d& m,
                                           bool use_mag, double declination_rad) {
  // Roll and pitch from the accelerometer: at rest f = C_bn (0, 0, -g) (specific force), so
  // -f/g = third column of C_bn (eq. 8) = (-sin th, sin phi cos th, cos phi cos th).
  const double roll = std::atan2(-f.y(), -f.z());
  const double pitch = std::atan2(f.x(), std::hypot(f.y(), f.z()));
  double yaw = 0.0;
  if (use_mag) {
    // Tilt compensation: rotate the body field by roll then pitch into the local level frame;
    // the field points north (and down), so yaw = atan2(-m_east_level, m_north_level).
    const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch),
                 cp = std::cos(pitch);
    const double mx = m.x() * cp + m.y() * sp * sr + m.z() * sp * cr;
    const double my = m.y() * cr - m.z() * sr;
    yaw = wrap_pi(std::atan2(-my, mx) + declination_rad);
  }
  return {roll, pitch, yaw};
}

void PaperFilter::initialise(const ImuSample& s, bool use_mag) {
  const Eigen::Quaterniond q0 =
      attitude_from_accel_mag(s.accel_mps2, s.mag, use_mag, cfg_.declination_rad);
  x_ = Vec4(q0.w(), q0.x(), q0.y(), q0.z());
  // Initial covariance: 0.1 rad attitude uncertainty about every axis, P0 = (0.05)^2 Xi Xi^T.
  const auto g = xi(x_);
  p_ = 0.25 * 0.01 * g * g.transpose();
  est_.flags.initialised = true;
}

const Estimate& PaperFilter::update(const ImuSample& s) {
  double dt = 0.0;
  const auto action = gate_.classify(s, counters_, est_.flags, cfg_, dt);
  if (action == SampleGate::Action::kReject) return est_;
  const bool use_mag = mag_usable(s);
  if (!use_mag) ++counters_.mag_ignored;
  est_.flags.mag_used = use_mag;
  est_.flags.gated = false;
  if (action == SampleGate::Action::kInitialise) {
    initialise(s, use_mag);
    est_.t_s = s.t_s;
    publish();
    return est_;
  }

  // --- time update -------------------------------------------------------------------------
  // Phi_{k,k-1} from eq. (9), exact discretisation for a constant rate over dt:
  //   Phi = exp(dt/2 Omega) = cos(|w| dt/2) I + sin(|w| dt/2)/|w| Omega   (Omega^2 = -|w|^2 I)
  const Eigen::Vector3d& w = s.gyro_radps;
  const double wn = w.norm();
  const double half = 0.5 * wn * dt;
  const double sinc = wn > 1e-12 ? std::sin(half) / wn : 0.5 * dt;
  const Mat4 phi = std::cos(half) * Mat4::Identity() + sinc * omega(w);
  x_ = phi * x_;  // eq. (11)
  // Process noise Gamma Q Gamma^T: gyro white noise n (density sigma) enters as
  // q' = 1/2 Xi(q)(w + n), so over dt: Gamma = dt/2 Xi(q), Q = sigma^2/dt I3.
  const auto g = xi(x_);
  const double sg2 = cfg_.gyro_noise_radps_rthz * cfg_.gyro_noise_radps_rthz;
  p_ = phi * p_ * phi.transpose() + (0.25 * dt * sg2) * g * g.transpose();  // eq. (14)

  // --- measurement update ------------------------------------------------------------------
  // z = (phi, theta, psi) from accelerometer and compass; eqs (12), (13), (15).
  const Eigen::Vector3d z = measure_euler(s.accel_mps2, s.mag, use_mag, cfg_.declination_rad);
  const Eigen::Vector3d hx = h(x_);
  Eigen::Vector3d y = z - hx;
  y(0) = wrap_pi(y(0));  // defect fix: roll innovation wrapped (roll spans (-pi, pi])
  y(2) = wrap_pi(y(2));  // defect fix: yaw innovation wrapped (Fig. 6(d) +-180 jump)
  Mat34 hm = jacobian(x_);
  Eigen::Vector3d r_diag(cfg_.paper_roll_pitch_std_rad * cfg_.paper_roll_pitch_std_rad,
                         cfg_.paper_roll_pitch_std_rad * cfg_.paper_roll_pitch_std_rad,
                         cfg_.paper_yaw_std_rad * cfg_.paper_yaw_std_rad);
  // Defect fix: near pitch +-90 deg roll and yaw are not defined by Euler angles (gimbal lock);
  // their measurement and their Jacobian rows explode. Drop these rows (zero H row and
  // innovation: no gain) while |cos theta| of the measurement or the state is small. The
  // quaternion state itself has no singularity, and pitch alone keeps it bounded.
  const double cz = std::cos(z(1)), cx = std::cos(hx(1));
  const bool singular = std::min(std::abs(cz), std::abs(cx)) < cfg_.paper_singular_cos;
  if (singular) {
    hm.row(0).setZero();
    hm.row(2).setZero();
    y(0) = 0.0;
    y(2) = 0.0;
  }
  if (!use_mag) {  // no compass: yaw unobserved in this sample
    hm.row(2).setZero();
    y(2) = 0.0;
  }
  const Eigen::Matrix3d s_mat = hm * p_ * hm.transpose() + Eigen::Matrix3d(r_diag.asDiagonal());
  const Eigen::Matrix<double, 4, 3> k = p_ * hm.transpose() * s_mat.inverse();  // eq. (13)
  x_ += k * y;                                                                  // eq. (12)
  p_ = (Mat4::Identity() - k * hm) * p_;                                        // eq. (15)
  p_ = 0.5 * (p_ + p_.transpose());          // keep P symmetric against rounding (not in the paper)
  x_.normalize();                            // renormalise q (section 3.2)
  if (!x_.allFinite() || !p_.allFinite()) {  // cannot happen with bounded input; never emit NaN
    ++counters_.state_resets;
    initialise(s, use_mag);
  }
  est_.t_s = s.t_s;
  publish();
  return est_;
}

void PaperFilter::publish() {
  est_.q_nb = Eigen::Quaterniond(x_(0), x_(1), x_(2), x_(3));
  // Attitude error e (NED rotation vector) = 2 vec(q (x) q_hat*): linear in q, G = rows 1..3 of
  // right_mat(q_hat*), so cov(e) = 4 G P G^T.
  const Eigen::Matrix4d rm = detail::right_mat(x_(0), -x_(1), -x_(2), -x_(3));
  const Eigen::Matrix<double, 3, 4> gm = rm.bottomRows<3>();
  est_.attitude_cov_rad2 = 4.0 * gm * p_ * gm.transpose();
}

}  // namespace ahrs::est
