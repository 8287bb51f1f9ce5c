// Sample bookkeeping shared by every filter: time, validity, physical bounds, gap detection.
//  - non-finite t_s, or t_s <= previous t_s: sample ignored, counted (rejected_time), flag
//    sample_rejected.
//  - non-finite accel or gyro: rejected, counted (rejected_nonfinite), state unchanged.
//  - finite accel or gyro beyond SampleBounds: rejected, counted (rejected_range), state unchanged.
//  - the first sample, and any sample after a gap > max_gap_s, (re)initialises the attitude from
//    accelerometer and magnetometer (flag reinitialised); no integration across the gap. A sample
//    whose accelerometer norm is below half of gravity (all zero, free fall, a stuck sensor) has
//    no "down" and cannot initialise: it is rejected and counted (rejected_init), and the next
//    sample tries again.
#pragma once

#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// Shared sample bookkeeping; not a filter on its own.
class SampleGate {
 public:
  enum class Action { kReject, kInitialise, kPropagate };
  /// Classifies a sample and updates counters/flags; `dt_s` receives the step for kPropagate.
  Action classify(const ImuSample& s, Counters& c, Flags& f, const FilterConfig& cfg, double& dt_s);
  void reset() { have_time_ = false; }

 private:
  bool have_time_ = false;
  double last_t_s_ = 0.0;
};

/// True when the sample's magnetometer can be used: flagged valid, finite, not all zero and
/// within SampleBounds::kMag.
bool mag_usable(const ImuSample& s);

}  // namespace ahrs::est
