// `mekf-smooth`: an offline forward-backward smoother over a whole recording, for post-flight
// analysis. Not causal, so not an AnyFilter: it needs every sample before it can answer.
//
//   MekfSmoother s(cfg);
//   for (const ImuSample& x : samples) s.add(x);   // forward pass (the causal mekf)
//   s.smooth();                                    // backward pass and fusion
//   for (std::size_t i = 0; i < s.size(); ++i) use(s.estimate(i));
//
// Method (a two-filter smoother, Fraser and Potter 1969, equivalent to Rauch-Tung-Striebel for a
// linear Gaussian model): the causal `mekf` runs forwards, as `mekf` itself; a second one, with
// parameters of its own (the smooth_* keys), runs over the same samples backwards in time (time
// negated, gyro negated and taken from the interval it covers); at each sample the two attitude
// estimates are combined by their covariances,
//   e = log(q_b (x) q_f^-1),  K = P_f (P_f + P_b)^-1,  q = exp(K e) (x) q_f,
// and the gyro biases likewise per axis. Each direction's filter sees the rest phases, the clean
// field and the learned bias of the other's future: the heading drift of a rejected field, the
// slow start of the bias and the recovery after a disturbance are corrected from both sides.
//
// Memory is O(N) by nature: every sample is kept with the forward result (kBytesPerSample bytes
// each; one hour at 285.7 Hz is about 1 million samples, 140 MB). Time is two mekf passes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "ahrs/est/mekf_filter.hpp"
#include "ahrs/est/types.hpp"

namespace ahrs::est {

class MekfSmoother {
 public:
  static constexpr std::string_view kName = "mekf-smooth";

  explicit MekfSmoother(const FilterConfig& cfg = {});
  /// The configuration of the backward pass's causal mekf, from the smoother's (the forward pass
  /// is the causal mekf with `cfg` itself).
  [[nodiscard]] static FilterConfig backward_config(FilterConfig cfg);

  /// Forward pass for one sample: the causal mekf's estimate after it (as MekfFilter::update).
  const Estimate& add(const ImuSample& s);
  /// Runs the backward pass over every sample added and fuses; later calls do nothing.
  void smooth();
  /// Samples added (rejected ones included: their estimate carries the previous one).
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  /// The smoothed estimate of the i-th sample given to add(); before smooth(), the forward one.
  /// flags and t_s are the forward filter's.
  [[nodiscard]] Estimate estimate(std::size_t i) const;
  /// The forward filter's counters (the backward pass sees the same samples).
  [[nodiscard]] const Counters& counters() const { return forward_.counters(); }
  void reset();

  /// One stored sample: the input and the forward (later the fused) result.
  struct Stored {
    double t_s;
    float accel[3], gyro[3], mag[3];
    float att_cov[6];  // upper triangle xx xy xz yy yz zz, rad^2
    double q[4];       // w x y z, body -> NED
    float bias[3];     // rad/s
    float bias_var[3];
    std::uint8_t flags;  // Flags packed (pack_flags)
    bool mag_valid;
  };
  static constexpr std::size_t kBytesPerSample = sizeof(Stored);

 private:
  void store_result(Stored& st, const Estimate& e) const;
  static ImuSample reversed(const Stored& at, const Stored& next);
  void fuse(Stored& st, const Estimate& backward) const;

  FilterConfig cfg_;
  MekfFilter forward_;
  std::vector<Stored> samples_;
  bool smoothed_ = false;
};

}  // namespace ahrs::est
