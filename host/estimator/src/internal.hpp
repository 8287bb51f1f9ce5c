// Private helpers of the estimator library.
#pragma once

#include <cmath>

#include "ahrs/est/types.hpp"

namespace ahrs::est::detail {

/// True when the sample's magnetometer can be used: flagged valid, finite and not all zero.
inline bool mag_usable(const ImuSample& s) {
  return s.mag_valid && s.mag.allFinite() && s.mag.squaredNorm() > 0.0;
}

/// Right-multiplication matrix: q (x) p = right_mat(p) * q, q and p as [w x y z].
inline Eigen::Matrix4d right_mat(double w, double x, double y, double z) {
  Eigen::Matrix4d m;
  m << w, -x, -y, -z,  //
      x, w, z, -y,     //
      y, -z, w, x,     //
      z, y, -x, w;
  return m;
}

}  // namespace ahrs::est::detail
