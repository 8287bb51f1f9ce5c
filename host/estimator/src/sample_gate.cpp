#include "ahrs/est/sample_gate.hpp"

#include <cmath>

namespace ahrs::est {

namespace {
bool within(const Eigen::Vector3d& v, double bound) { return v.cwiseAbs().maxCoeff() <= bound; }
}  // namespace

bool mag_usable(const ImuSample& s) {
  return s.mag_valid && s.mag.allFinite() && s.mag.squaredNorm() > 0.0 &&
         within(s.mag, SampleBounds::kMag);
}

SampleGate::Action SampleGate::classify(const ImuSample& s, Counters& c, Flags& f,
                                        const FilterConfig& cfg, double& dt_s) {
  ++c.samples;
  f.sample_rejected = true;
  f.reinitialised = false;
  if (!std::isfinite(s.t_s) || (have_time_ && !(s.t_s > last_t_s_))) {
    ++c.rejected_time;
    return Action::kReject;
  }
  // State and time stay for every rejection below: the next good sample integrates over the
  // longer step (a lost sample).
  if (!s.accel_mps2.allFinite() || !s.gyro_radps.allFinite()) {
    ++c.rejected_nonfinite;
    return Action::kReject;
  }
  if (!within(s.accel_mps2, SampleBounds::kAccelMps2) ||
      !within(s.gyro_radps, SampleBounds::kGyroRadps)) {
    ++c.rejected_range;
    return Action::kReject;
  }
  const bool gap = have_time_ && s.t_s - last_t_s_ > cfg.max_gap_s;
  if (!have_time_ || gap) {
    if (!(s.accel_mps2.norm() >= 0.5 * cfg.gravity_mps2)) {
      ++c.rejected_init;
      return Action::kReject;
    }
    if (gap) ++c.gaps;
    have_time_ = true;
    last_t_s_ = s.t_s;
    ++c.reinitialisations;
    f.reinitialised = true;
    f.sample_rejected = false;
    return Action::kInitialise;
  }
  dt_s = s.t_s - last_t_s_;
  last_t_s_ = s.t_s;
  f.sample_rejected = false;
  return Action::kPropagate;
}

}  // namespace ahrs::est
