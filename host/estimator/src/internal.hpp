// Private helpers of the estimator library.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace ahrs::est::detail {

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
