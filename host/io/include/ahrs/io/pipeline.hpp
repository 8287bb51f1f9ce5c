// The host pipeline: received bytes or CAN frames -> decode ($GPADC / CAN reassembly) -> timing
// from the board's sample counter -> calibration (the shared fixed-point code of common/) ->
// start-up gyro null -> estimator -> AttitudeRecord to the outputs.
//
// Three parts, each testable alone:
//  - the sample clock (sample_clock.hpp): counter unwrap, duplicate, late and held frames, the
//    paper form's schedule, the board's rate;
//  - the start-up gyro null (startup_null.hpp), when the calibration file has none;
//  - the record builder (record_builder.hpp): calibration into the estimator's input, and the
//    estimate into the output record.
// The rate is the configured one until the board's status message reports its own: then the
// board's value is used (and a differing configured value is reported).
//
// The per-sample path allocates nothing and makes no virtual call (the filter is a variant).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/board_status.hpp"
#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/est/filters.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/hal/can.hpp"
#include "ahrs/host/expected.hpp"
#include "ahrs/io/attitude.hpp"
#include "ahrs/io/output.hpp"
#include "ahrs/io/sample_clock.hpp"
#include "ahrs/io/startup_null.hpp"

namespace ahrs::io {

/// The rate random walk of the board's gyros (the drift of their bias), rad/s/sqrt(s) (0.003
/// deg/s/sqrt(s)), as the board's sensor model gives it (the simulated board's
/// gyro_bias_walk_dps_per_sqrt_s; a test keeps the two equal). A real board's own figure comes
/// from a long still recording (Allan deviation) or its gyros' datasheet, set as [filter.params]
/// gyro_bias_rw_radps2_rthz.
inline constexpr double kBoardGyroBiasWalkRadpsRts = 5.24e-5;

/// The filter's parameters for data from the board: est::FilterConfig's defaults (chosen on
/// BROAD's IMU, docs/estimator.md) with the bias random walk of the board's gyros, and no gyro
/// delay (BROAD's IMU lags its truth by 2.5 ms; the board's sensor model has no gyro filter and
/// takes every channel of a sample at one instant).
/// With BROAD's figure (5e-6 rad/s^2/sqrt(Hz), ten times less) the bias follows the board's drift
/// too slowly in motion: a level turn at 100 Hz reached 6 deg of heading error (docs/estimator.md).
est::FilterConfig board_filter_config();

struct PipelineConfig {
  /// Fixed-point calibration (+ optional host corrections); without a gyro null, the null is
  /// measured at start-up.
  cal::HostCalibration calibration{};
  std::string filter = "mekf";  ///< est::AnyFilter::names()
  est::FilterConfig filter_config = board_filter_config();
  NavFrame frame = NavFrame::kNed;
  double rate_hz = 100.0;        ///< board sample rate until the board reports its own
  bool adopt_board_rate = true;  ///< use the rate from the board's status message
  /// Hold the samples of the start-up null until the board's status gives its rate (`ahrs run`
  /// and `ahrs replay` without --rate): see Pipeline::holding_.
  bool wait_for_board_rate = false;
  ahrs::CanLayout can_layout{};  ///< CAN IDs (base 0x100 by default)
  /// false: no start-up gyro null at all (`ahrs record` estimates nothing: no null messages,
  /// no "no still start-up" warning, no gyro null in the status line).
  bool startup_null = true;
  double still_s = 2.0;           ///< start-up still period for the gyro null, s
  double still_timeout_s = 10.0;  ///< give up waiting for a still start-up after this long and
                                  ///< run with the nominal null (flagged); <= 0: wait forever
  /// Stillness bounds per gyro axis over the still period (GyroNullEstimator). The defaults
  /// pass the board's gyro noise (about 35 codes rms at 12.5 mV/(deg/s)) and refuse a rotation
  /// of a few deg/s: 500 codes peak-to-peak is 3 deg/s, variance 4000 codes^2 is 63 codes rms.
  std::uint16_t still_max_p2p_codes = 500;
  std::uint32_t still_max_variance_codes2 = 4000;
  double paper_gap_s = 0.0;  ///< paper form: lag that counts as lost samples (0: auto,
                             ///< max(50 ms, 3.5 / rate))
};

/// Counters of the pipeline: its own, the sample clock's and the start-up null's (decoder and
/// reassembler counters are separate, see below).
struct PipelineStats : ClockCounters, NullCounters {
  std::uint64_t samples = 0;           ///< sample sets decoded (all forms)
  std::uint64_t records = 0;           ///< records sent to the outputs
  std::uint64_t railed = 0;            ///< samples with an ADC code at a rail
  std::uint64_t saturated = 0;         ///< samples with a saturated calibrated value
  std::uint64_t filter_rejected = 0;   ///< samples the filter refused
  std::uint64_t can_error_frames = 0;  ///< CAN controller error frames
  std::uint64_t can_foreign = 0;       ///< CAN frames with other IDs (not ours)
  std::uint64_t can_status_bad = 0;    ///< our status frames that did not unpack
  std::uint64_t can_command = 0;       ///< command-channel frames (base + 6, + 7; not ours)
  std::uint64_t status_messages = 0;   ///< board status messages (UART sentence or CAN frame)
  std::uint64_t board_gaps = 0;        ///< status messages saying the board skipped ticks (a
                                       ///< flash erase): the counter jump around them, in
                                       ///< `lost`, is the board's own gap, not the link's
  std::uint64_t link_down = 0;         ///< link losses reported by the source
};

class Pipeline {
 public:
  /// Builds the pipeline. Errors: an unknown filter name, a bad rate, an invalid calibration or
  /// CAN layout.
  static host::Expected<Pipeline> create(const PipelineConfig& config);

  /// Bytes of a serial link (one read), received at host time `t_us` (us since the epoch).
  void on_bytes(std::int64_t t_us, std::span<const char> bytes);
  /// One CAN frame received at `t_us` (error frames: `error_frame`).
  void on_can(std::int64_t t_us, const hal::CanFrame& frame, bool error_frame);
  /// The source lost its link (device gone, interface down): a partial sentence is dropped.
  void on_link_down(std::int64_t t_us);
  /// End of input: incomplete CAN sets are counted.
  void finish();

  void set_outputs(Outputs* outputs) { outputs_ = outputs; }
  /// Informational and warning messages (start-up null, rate changes, board restarts).
  void set_log(std::function<void(std::string_view)> log);

  /// All counters (a snapshot).
  [[nodiscard]] PipelineStats stats() const;
  [[nodiscard]] const ahrs::DecoderCounters& decoder_counters() const {
    return decoder_.counters();
  }
  [[nodiscard]] const ahrs::ReassemblerCounters& can_counters() const {
    return reassembler_.counters();
  }
  [[nodiscard]] const est::Counters& filter_counters() const { return filter_.counters(); }
  [[nodiscard]] const std::optional<ahrs::BoardStatus>& board_status() const {
    return board_status_;
  }
  [[nodiscard]] NullState null_state() const { return null_.state(); }
  [[nodiscard]] double rate_hz() const { return clock_.rate_hz(); }
  [[nodiscard]] const cal::HostCalibration& calibration() const { return cal_; }
  /// The last record produced (valid when stats().records > 0).
  [[nodiscard]] const AttitudeRecord& last_record() const { return record_; }

 private:
  Pipeline(const PipelineConfig& config, est::AnyFilter filter);

  /// `flags_seen`: the message carried the flags (a $GPSTS sentence, or CAN status frame 2), so
  /// its sample_gap counts once.
  void handle_status(const ahrs::BoardStatus& s, bool flags_seen);
  void handle_sample(std::int64_t t_us, const RawSample& raw, bool has_counter,
                     std::uint16_t counter, InputForm form);
  /// The start-up null, calibration, estimate and record of a sample the clock placed.
  void process(const SampleFrame& frame, const SampleTime& time);
  void set_rate(double rate_hz);
  /// Ends the wait for the board's rate: the held samples go on, in order.
  void release_held();

  PipelineConfig cfg_;
  cal::HostCalibration cal_;
  est::AnyFilter filter_;
  ahrs::GpadcDecoder decoder_;
  ahrs::CanReassembler reassembler_;
  SampleClock clock_;
  StartupNull null_;
  std::uint32_t pending_lost_ = 0;  // lost since the last record
  // While the start-up null is to be measured and the board's rate is not known yet (no status
  // message so far), samples wait here: a null judged at a wrong rate is refused (1 kHz noise at
  // the 100 Hz bounds) and falls back to the nominal one. Released by the first status message,
  // or after kHoldMaxS of arrival time or kHoldMaxSamples (a board that sends no status).
  static constexpr double kHoldMaxS = 1.5;
  static constexpr std::size_t kHoldMaxSamples = 3000;
  bool holding_ = false;
  std::vector<SampleFrame> held_;

  std::optional<ahrs::BoardStatus> board_status_;
  ahrs::BoardStatus can_status_{};
  PipelineStats stats_;  // the pipeline's own counters (clock and null: their parts)
  AttitudeRecord record_;
  Outputs* outputs_ = nullptr;
  std::function<void(std::string_view)> log_;
};

}  // namespace ahrs::io
