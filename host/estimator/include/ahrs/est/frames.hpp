// Frame and attitude helpers: Euler angles (paper eqs 5-7), NED <-> ENU, angle wrapping.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ahrs::est {

inline constexpr double kPi = 3.14159265358979323846;

/// Wraps an angle to (-pi, pi].
double wrap_pi(double a_rad);

/// Euler angles ZYX (roll phi, pitch theta, yaw psi) of a body->nav quaternion, paper eqs (5)-(7)
/// with arcsin for pitch (eq. 17; eq. 6's arctan is a misprint). Yaw in (-pi, pi].
/// Input need not be normalised.
Eigen::Vector3d euler_zyx(const Eigen::Quaterniond& q_nb);

/// The body->nav quaternion of Euler angles ZYX (roll, pitch, yaw), rad: q = qz(yaw) qy(pitch)
/// qx(roll). Inverse of euler_zyx() away from pitch = +-90 deg.
Eigen::Quaterniond quat_from_euler_zyx(const Eigen::Vector3d& rpy_rad);

/// Rotation NED -> ENU (x<->y swapped, z negated) as a quaternion: [0, 1/sqrt2, 1/sqrt2, 0].
Eigen::Quaterniond q_enu_ned();

/// Converts a body->NED attitude to body->ENU: q_enu_b = q_enu_ned (x) q_ned_b. Only the
/// navigation frame changes; the body frame stays (BROAD convention: sensor-to-ENU). Because the
/// NED<->ENU rotation is a half turn, q_enu_ned^-1 and q_enu_ned are the same rotation, so this is
/// also BROAD's "q_ENU = [0, 1/sqrt2, 1/sqrt2, 0]^-1 (x) q_NED". Result has w >= 0.
Eigen::Quaterniond ned_to_enu(const Eigen::Quaterniond& q_nb_ned);

/// Inverse of ned_to_enu(): body->ENU to body->NED.
Eigen::Quaterniond enu_to_ned(const Eigen::Quaterniond& q_nb_enu);

/// Attitude from a measured specific force f_b (body) and magnetic field m_b (body, any unit):
/// the body->NED quaternion whose down axis is -f_b and whose north lies in the plane of down
/// and m_b, rotated by `declination_rad` (true north = magnetic north + declination). With
/// `use_mag` false (or a magnetometer parallel to gravity) yaw is 0. Works for any body axis
/// pointing down. Returns identity when f_b is zero or not finite.
Eigen::Quaterniond attitude_from_accel_mag(const Eigen::Vector3d& f_b, const Eigen::Vector3d& m_b,
                                           bool use_mag, double declination_rad);

/// Rotation vector (axis * angle, rad) of a quaternion, angle in [0, pi].
Eigen::Vector3d rotation_vector(const Eigen::Quaterniond& q);

/// Quaternion of a rotation vector (exact exponential map).
Eigen::Quaterniond quat_exp(const Eigen::Vector3d& rotvec_rad);

}  // namespace ahrs::est
