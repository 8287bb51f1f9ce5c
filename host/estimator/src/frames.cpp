#include "ahrs/est/frames.hpp"

#include <cmath>

namespace ahrs::est {

double wrap_pi(double a_rad) {
  if (!std::isfinite(a_rad)) return a_rad;
  double a = std::remainder(a_rad, 2.0 * kPi);  // [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;                // (-pi, pi]
  return a;
}

Eigen::Vector3d euler_zyx(const Eigen::Quaterniond& q_in) {
  const Eigen::Quaterniond q = q_in.normalized();
  const double q0 = q.w(), q1 = q.x(), q2 = q.y(), q3 = q.z();
  // Paper eqs (5)-(7), with arcsin for pitch as in eq. (17).
  const double roll = std::atan2(2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2));
  const double s = std::clamp(2.0 * (q1 * q3 - q0 * q2), -1.0, 1.0);
  const double pitch = -std::asin(s);
  const double yaw = std::atan2(2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q2 * q2 + q3 * q3));
  return {wrap_pi(roll), pitch, wrap_pi(yaw)};
}

Eigen::Quaterniond quat_from_euler_zyx(const Eigen::Vector3d& rpy) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
  return q.normalized();
}

Eigen::Quaterniond q_enu_ned() {
  const double h = std::sqrt(0.5);
  return {0.0, h, h, 0.0};
}

namespace {
Eigen::Quaterniond canonical(Eigen::Quaterniond q) {
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}
}  // namespace

Eigen::Quaterniond ned_to_enu(const Eigen::Quaterniond& q_nb_ned) {
  return canonical(q_enu_ned() * q_nb_ned);
}

Eigen::Quaterniond enu_to_ned(const Eigen::Quaterniond& q_nb_enu) {
  return canonical(q_enu_ned().conjugate() * q_nb_enu);
}

Eigen::Quaterniond attitude_from_accel_mag(const Eigen::Vector3d& f_b, const Eigen::Vector3d& m_b,
                                           bool use_mag, double declination_rad) {
  const double fn = f_b.norm();
  if (!(fn > 0.0) || !std::isfinite(fn)) return Eigen::Quaterniond::Identity();
  const Eigen::Vector3d down = -f_b / fn;  // at rest the specific force points up
  Eigen::Vector3d east;
  bool have_east = false;
  if (use_mag && m_b.allFinite()) {
    east = down.cross(m_b);
    const double en = east.norm();
    if (en > 1e-6 * (m_b.norm() + 1e-300)) {
      east /= en;
      have_east = true;
    }
  }
  if (!have_east) {
    // No heading reference: yaw 0. Pick the body axis least aligned with down as "forward" and
    // build the frame from it, then remove the yaw of the result.
    Eigen::Index i = 0;
    down.cwiseAbs().minCoeff(&i);
    const Eigen::Vector3d ref = Eigen::Vector3d::Unit(i);
    east = down.cross(ref).normalized();
  }
  const Eigen::Vector3d north = east.cross(down);
  Eigen::Matrix3d c_nb;  // rows: NED axes expressed in body coordinates
  c_nb.row(0) = north.transpose();
  c_nb.row(1) = east.transpose();
  c_nb.row(2) = down.transpose();
  Eigen::Quaterniond q(c_nb);
  q.normalize();
  if (!have_east) {
    const double yaw = euler_zyx(q).z();
    q = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * q;
  } else if (declination_rad != 0.0) {
    q = Eigen::AngleAxisd(declination_rad, Eigen::Vector3d::UnitZ()) * q;
  }
  return canonical(q);
}

Eigen::Vector3d rotation_vector(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = canonical(q_in);
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Eigen::Quaterniond quat_exp(const Eigen::Vector3d& r) {
  const double a = r.norm();
  if (a < 1e-9) {
    Eigen::Quaterniond q(1.0, 0.5 * r.x(), 0.5 * r.y(), 0.5 * r.z());
    return q.normalized();
  }
  const double s = std::sin(0.5 * a) / a;
  return {std::cos(0.5 * a), s * r.x(), s * r.y(), s * r.z()};
}

}  // namespace ahrs::est
