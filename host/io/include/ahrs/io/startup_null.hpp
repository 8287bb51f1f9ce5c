// The start-up gyro null: when the calibration file has no gyro.null, the first still_s seconds
// of samples measure it (GyroNullEstimator of common/calibration.hpp) and produce no output.
//
//  - The stillness bounds are for 100 Hz data: at higher rates the estimator is fed means of
//    round(rate / 100) consecutive samples, so white noise (which grows with the bandwidth, i.e.
//    with the rate) is judged at the same 100 Hz bandwidth whatever the board's rate.
//  - A start-up that is not still (or saturated) is refused, reported (the first time and then
//    at most once per second of board time) and measured again.
//  - After still_timeout_s without a still period (when > 0) the pipeline runs with the nominal
//    null and every record is flagged null_nominal.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string_view>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::io {

/// State of the start-up gyro null.
enum class NullState : std::uint8_t { kFromFile, kCollecting, kMeasured, kNominal };
std::string_view to_string(NullState s);

/// How the start-up null is measured (the values and their defaults: PipelineConfig).
struct StartupNullConfig {
  double still_s;                           ///< still period, s
  double still_timeout_s;                   ///< then the nominal null, flagged (<= 0: wait)
  std::uint16_t still_max_p2p_codes;        ///< stillness bound per gyro axis, codes
  std::uint32_t still_max_variance_codes2;  ///< stillness bound per gyro axis, codes^2
};

/// What the start-up null counted.
struct NullCounters {
  std::uint64_t null_samples = 0;          ///< samples used for the start-up gyro null
  std::uint64_t null_attempts_failed = 0;  ///< start-up periods refused (not still, saturated)
};

class StartupNull {
 public:
  using Log = std::function<void(std::string_view)>;

  /// `needed`: the calibration has no gyro null (else the state is kFromFile for good).
  StartupNull(const StartupNullConfig& config, double rate_hz, bool needed);

  /// Feeds one sample at board time `t_rel_s`. true: the sample belongs to the measurement (no
  /// output for it); false: it goes on. A measured null is installed into `calibration`.
  bool consume(double t_rel_s, const RawSample& raw, cal::HostCalibration& calibration,
               const Log& log);
  /// The board's rate: a measurement in progress starts again at the new block size.
  void set_rate(double rate_hz);

  [[nodiscard]] NullState state() const { return state_; }
  [[nodiscard]] const NullCounters& counters() const { return counters_; }

 private:
  /// Adds one gyro sample to the block; true with `mean` when the block is complete.
  bool add_to_block(const RawSample& raw, std::array<std::uint16_t, 3>& mean);
  /// Feeds a block mean to the estimator; true when the null was measured and installed.
  bool estimate(double t_rel_s, const std::array<std::uint16_t, 3>& mean,
                cal::HostCalibration& calibration, const Log& log);
  void report_refusal(double t_rel_s, ahrs::GyroNullEstimator::State st, const Log& log);

  StartupNullConfig cfg_;
  double rate_hz_;
  ahrs::GyroNullEstimator estimator_;
  NullState state_;
  std::array<std::uint32_t, 3> sum_{};  // block of samples averaged for the estimator
  std::uint32_t n_ = 0;
  double start_s_ = 0.0;     // board time (relative) of the first null sample
  double reported_s_ = 0.0;  // last "not still" report
  bool started_ = false;
  NullCounters counters_;
};

}  // namespace ahrs::io
