#include "ahrs/est/butterworth.hpp"

#include <algorithm>
#include <cmath>

#include "ahrs/est/frames.hpp"

namespace ahrs::est {

bool Butterworth2::set(double tau_s, double dt) {
  if (dt_s > 0.0 && std::abs(dt - dt_s) <= 1e-9 * dt) return false;
  const double fc = std::sqrt(2.0) / (2.0 * kPi * tau_s);
  const double k = std::tan(kPi * std::min(fc * dt, 0.45));
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  b0 = k * k * norm;
  b1 = 2.0 * b0;
  b2 = b0;
  a1 = 2.0 * (k * k - 1.0) * norm;
  a2 = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
  dt_s = dt;
  return true;
}

}  // namespace ahrs::est
