// `gyro`: the paper's Fig. 6(a) baseline, eq. (9) integrated alone.
#include "ahrs/est/gyro_filter.hpp"

#include <cmath>

#include "ahrs/est/frames.hpp"

namespace ahrs::est {

GyroFilter::GyroFilter(const FilterConfig& cfg) : cfg_(cfg) { reset(); }

void GyroFilter::reset() {
  gate_.reset();
  est_ = Estimate{};
  counters_ = Counters{};
}

void GyroFilter::initialise(const ImuSample& s) {
  const bool use_mag = mag_usable(s);
  if (!use_mag) ++counters_.mag_ignored;
  est_.q_nb = attitude_from_accel_mag(s.accel_mps2, s.mag, use_mag, cfg_.declination_rad);
  est_.attitude_cov_rad2 = Eigen::Matrix3d::Identity() * 0.01;
  est_.flags.initialised = true;
}

const Estimate& GyroFilter::update(const ImuSample& s) {
  double dt = 0.0;
  switch (gate_.classify(s, counters_, est_.flags, cfg_, dt)) {
    case SampleGate::Action::kReject:
      return est_;
    case SampleGate::Action::kInitialise:
      initialise(s);
      break;
    case SampleGate::Action::kPropagate:
      // Eq. (9), q' = 1/2 q (x) [0, w], discretised exactly for a rate constant over dt:
      // q_k = q_{k-1} (x) exp(w dt).
      est_.q_nb = (est_.q_nb * quat_exp(s.gyro_radps * dt)).normalized();
      est_.attitude_cov_rad2 += Eigen::Matrix3d::Identity() *
                                (cfg_.gyro_noise_radps_rthz * cfg_.gyro_noise_radps_rthz * dt);
      if (!est_.q_nb.coeffs().allFinite() || !est_.attitude_cov_rad2.allFinite()) {
        ++counters_.state_resets;  // cannot happen with bounded input; never emit NaN
        initialise(s);
      }
      break;
  }
  est_.t_s = s.t_s;
  return est_;
}

}  // namespace ahrs::est
