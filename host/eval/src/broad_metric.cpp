#include "ahrs/eval/broad_metric.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace ahrs::eval {

AttitudeError attitude_error(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_gt) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double n_est = q_est.norm();
  const double n_gt = q_gt.norm();
  if (!std::isfinite(n_est) || !std::isfinite(n_gt) || n_est == 0.0 || n_gt == 0.0) {
    return {kNaN, kNaN, kNaN};
  }
  const Eigen::Quaterniond d = Eigen::Quaterniond(q_est.coeffs() / n_est) *
                               Eigen::Quaterniond(q_gt.coeffs() / n_gt).conjugate();
  const double w = std::abs(d.w());
  const double z = std::abs(d.z());
  AttitudeError e;
  e.total_rad = 2.0 * std::acos(std::min(1.0, w));
  // atan2 instead of atan(z / w): same value for w > 0, defined at w = 0 (heading = pi).
  e.heading_rad = 2.0 * std::atan2(z, w);
  e.inclination_rad = 2.0 * std::acos(std::min(1.0, std::sqrt(w * w + z * z)));
  return e;
}

bool RmseAccumulator::add(const AttitudeError& e) {
  if (!std::isfinite(e.total_rad) || !std::isfinite(e.heading_rad) ||
      !std::isfinite(e.inclination_rad)) {
    ++rejected_;
    return false;
  }
  sum_total_ += e.total_rad * e.total_rad;
  sum_heading_ += e.heading_rad * e.heading_rad;
  sum_incl_ += e.inclination_rad * e.inclination_rad;
  ++n_;
  return true;
}

RmseDeg RmseAccumulator::result() const {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  RmseDeg r;
  r.samples = n_;
  if (n_ == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r.total = r.heading = r.inclination = nan;
    return r;
  }
  const double n = static_cast<double>(n_);
  r.total = std::sqrt(sum_total_ / n) * kDeg;
  r.heading = std::sqrt(sum_heading_ / n) * kDeg;
  r.inclination = std::sqrt(sum_incl_ / n) * kDeg;
  return r;
}

}  // namespace ahrs::eval
