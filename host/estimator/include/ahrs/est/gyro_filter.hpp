// `gyro`: integration of eq. (9) alone (the paper's Fig. 6(a) baseline).
#pragma once

#include <string_view>

#include "ahrs/est/sample_gate.hpp"
#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// Initialised from accel+mag at the first sample (and after a long gap) like the others; exact
/// exponential discretisation of eq. (9) over each dt with the rate held constant.
class GyroFilter {
 public:
  static constexpr std::string_view kName = "gyro";

  explicit GyroFilter(const FilterConfig& cfg = {});
  const Estimate& update(const ImuSample& s);
  void reset();
  [[nodiscard]] const Estimate& estimate() const { return est_; }
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const FilterConfig& config() const { return cfg_; }

 private:
  void initialise(const ImuSample& s);
  FilterConfig cfg_;
  SampleGate gate_;
  Estimate est_;
  Counters counters_;
};

}  // namespace ahrs::est
