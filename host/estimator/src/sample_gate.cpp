#include <cmath>

#include "ahrs/est/filters.hpp"

namespace ahrs::est {

SampleGate::Action SampleGate::classify(const ImuSample& s, Counters& c, Flags& f, double max_gap_s,
                                        double& dt_s) {
  ++c.samples;
  f.sample_rejected = false;
  f.reinitialised = false;
  if (!std::isfinite(s.t_s) || (have_time_ && !(s.t_s > last_t_s_))) {
    ++c.rejected_time;
    f.sample_rejected = true;
    return Action::kReject;
  }
  if (!s.accel_mps2.allFinite() || !s.gyro_radps.allFinite()) {
    // State and time stay: the next good sample integrates over the longer step (a lost sample).
    ++c.rejected_nonfinite;
    f.sample_rejected = true;
    return Action::kReject;
  }
  if (!have_time_) {
    have_time_ = true;
    last_t_s_ = s.t_s;
    ++c.reinitialisations;
    f.reinitialised = true;
    return Action::kInitialise;
  }
  dt_s = s.t_s - last_t_s_;
  last_t_s_ = s.t_s;
  if (dt_s > max_gap_s) {
    ++c.gaps;
    ++c.reinitialisations;
    f.reinitialised = true;
    return Action::kInitialise;
  }
  return Action::kPropagate;
}

}  // namespace ahrs::est
