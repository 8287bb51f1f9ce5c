// Second-order Butterworth low-pass, bilinear transform, direct form II transposed, for any
// fixed-size Eigen value (vector or matrix) or double.
#pragma once

namespace ahrs::est {

/// Coefficients for time constant tau and step dt: cut-off sqrt(2) / (2 pi tau), so that the
/// DC group delay (the lag of a ramp) is tau.
struct Butterworth2 {
  double dt_s = -1.0;  ///< step the coefficients were computed for (< 0: none yet)
  double b0 = 0.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;

  /// Recomputes the coefficients when `dt` differs from the last one; true when they changed.
  bool set(double tau_s, double dt);

  template <typename T>
  struct State {
    T y, z1, z2;  ///< output, delay states
  };
  /// Steady state at `x` (output x, as if x had been applied forever).
  template <typename T>
  void start(State<T>& s, const T& x) const {
    s.y = x;
    s.z1 = x * (1.0 - b0);
    s.z2 = x * (b2 - a2);
  }
  template <typename T>
  void step(State<T>& s, const T& x) const {
    const T y = b0 * x + s.z1;
    s.z1 = b1 * x - a1 * y + s.z2;
    s.z2 = b2 * x - a2 * y;
    s.y = y;
  }
};

}  // namespace ahrs::est
