// BROAD's orientation error metric (Laidig et al., Data 6(7):72, 2021;
// ../shared/data/broad/README).
//
// For an estimate q_est and ground truth q_gt, both sensor-to-ENU (scalar first, Hamilton):
//   q_diff      = q_est (x) q_gt^-1          error expressed in the earth (ENU) frame
//   total       = 2 acos |w|                  the whole rotation angle of q_diff
//   heading     = 2 atan |z / w|              the part about the vertical (earth z) axis
//   inclination = 2 acos sqrt(w^2 + z^2)      the remaining part, about a horizontal axis
// (q_diff = q_heading (x) q_incl with q_heading about z: w^2 + z^2 = cos^2(incl/2)).
// A trial's figure is the RMSE of each angle, in degrees, over the rows with valid = 1 and finite
// ground truth; a group's figure is the plain mean of its trials' RMSEs.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>

namespace ahrs::eval {

/// The three error angles of one sample, radians, each in [0, pi].
struct AttitudeError {
  double total_rad = 0.0;
  double heading_rad = 0.0;
  double inclination_rad = 0.0;
};

/// BROAD's error of q_est against q_gt (both normalised here; sign of either is irrelevant).
/// Non-finite or zero quaternions give NaN angles.
AttitudeError attitude_error(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_gt);

/// RMSE of the three angles, degrees.
struct RmseDeg {
  double total = 0.0;
  double heading = 0.0;
  double inclination = 0.0;
  std::size_t samples = 0;  ///< rows counted
};

/// Accumulates squared errors; rows with non-finite errors are refused (counted in rejected()).
class RmseAccumulator {
 public:
  /// Adds one sample; false (and not counted) when any angle is not finite.
  bool add(const AttitudeError& e);
  /// RMSE so far; NaN angles when nothing was added.
  [[nodiscard]] RmseDeg result() const;
  [[nodiscard]] std::size_t rejected() const { return rejected_; }

 private:
  double sum_total_ = 0.0;
  double sum_heading_ = 0.0;
  double sum_incl_ = 0.0;
  std::size_t n_ = 0;
  std::size_t rejected_ = 0;
};

}  // namespace ahrs::eval
