// The host pipeline: received bytes or CAN frames -> decode ($GPADC / CAN reassembly) -> timing
// from the board's sample counter -> calibration (the shared fixed-point code of common/) ->
// start-up gyro null -> estimator -> AttitudeRecord to the outputs.
//
// Timing (dt is never taken from arrival times when the board sends a counter):
//  - checked frames and CAN sets carry the board's 16-bit sample counter. The pipeline unwraps
//    it: the forward step d = (c - c_prev) mod 2^16 is taken, plus the multiple of 2^16 that best
//    matches the arrival-time gap times the rate (so a host-side outage longer than 2^16 samples
//    still counts the right number of lost samples). Sample time t = t0 + (n - n0) / rate, with
//    n the unwrapped counter and t0 the host time of the first sample; lost = d - 1.
//    d = 0 is a duplicate (dropped, counted); a small backward step (< kReorderWindow) is a late
//    frame (dropped, counted); a large backward step is a board restart (counted; the time line
//    continues from the arrival gap).
//    A counter that neither continues the sequence nor fits the arrival gap (a step back beyond
//    the late-frame window, or a step forward of more than 2 x the gap's samples + kJumpSlack) is
//    held back for one frame: the NMEA XOR checksum cannot see two equal bit flips in two
//    characters or two swapped digits, and such a counter would move the time line for the rest
//    of the run. When the next frame continues the held one (counter + 1), the step was real (a
//    board restart, or samples lost in a buffer that arrival times do not show): both are used,
//    in order. Otherwise the held frame is dropped and counted (counter_rejected).
//  - paper frames carry no counter: each advances the time by 1 / rate; a frame that arrives
//    more than the gap threshold later than the schedule (the lower envelope of arrivals, so
//    bursts from USB buffering do not count) marks round(lag * rate) samples as lost.
//  - the rate is the configured one until the board's status message reports its own: then the
//    board's value is used (and a differing configured value is reported).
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

#include "ahrs/board_status.hpp"
#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/est/filters.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/hal/can.hpp"
#include "ahrs/io/attitude.hpp"
#include "ahrs/io/output.hpp"

namespace ahrs::io {

/// Backward counter steps up to this many samples are late frames, larger ones a board restart.
inline constexpr std::uint32_t kReorderWindow = 64;
/// A forward counter step of more than 2 x (arrival gap x rate) + this is held for confirmation.
inline constexpr std::uint32_t kJumpSlack = 32;

struct PipelineConfig {
  /// Fixed-point calibration (+ optional host corrections); without a gyro null, the null is
  /// measured at start-up.
  cal::HostCalibration calibration{};
  std::string filter = "mekf";  ///< est::AnyFilter::names()
  est::FilterConfig filter_config{};
  NavFrame frame = NavFrame::kNed;
  double rate_hz = 100.0;         ///< board sample rate until the board reports its own
  bool adopt_board_rate = true;   ///< use the rate from the board's status message
  ahrs::CanLayout can_layout{};   ///< CAN IDs (base 0x100 by default)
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

/// Counters of the pipeline (decoder and reassembler counters are separate, see below).
struct PipelineStats {
  std::uint64_t samples = 0;               ///< sample sets decoded (all forms)
  std::uint64_t records = 0;               ///< records sent to the outputs
  std::uint64_t lost = 0;                  ///< samples lost (counter steps, paper gaps)
  std::uint64_t duplicates = 0;            ///< same counter twice in a row (dropped)
  std::uint64_t late = 0;                  ///< small backward counter step (dropped)
  std::uint64_t counter_resets = 0;        ///< large backward step: the board restarted
  std::uint64_t counter_jumps = 0;         ///< confirmed forward jumps beyond the arrival gap
  std::uint64_t counter_rejected = 0;      ///< unexpected counter not confirmed (dropped)
  std::uint64_t null_samples = 0;          ///< samples used for the start-up gyro null
  std::uint64_t null_attempts_failed = 0;  ///< start-up periods refused (not still, saturated)
  std::uint64_t railed = 0;                ///< samples with an ADC code at a rail
  std::uint64_t saturated = 0;             ///< samples with a saturated calibrated value
  std::uint64_t filter_rejected = 0;       ///< samples the filter refused
  std::uint64_t can_error_frames = 0;      ///< CAN controller error frames
  std::uint64_t can_foreign = 0;           ///< CAN frames with other IDs (not ours)
  std::uint64_t can_status_bad = 0;        ///< our status frames that did not unpack
  std::uint64_t can_command = 0;           ///< command-channel frames (base + 6, + 7; not ours)
  std::uint64_t status_messages = 0;       ///< board status messages (UART sentence or CAN frame)
  std::uint64_t board_gaps = 0;            ///< status messages saying the board skipped ticks (a
                                           ///< flash erase): the counter jump around them, in
                                           ///< `lost`, is the board's own gap, not the link's
  std::uint64_t link_down = 0;             ///< link losses reported by the source
};

/// State of the start-up gyro null.
enum class NullState : std::uint8_t { kFromFile, kCollecting, kMeasured, kNominal };
std::string_view to_string(NullState s);

class Pipeline {
 public:
  /// Builds the pipeline. Errors (bad filter name, invalid calibration) in `error`.
  static std::optional<Pipeline> create(const PipelineConfig& config, std::string& error);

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
  void set_log(std::function<void(std::string_view)> log) { log_ = std::move(log); }

  [[nodiscard]] const PipelineStats& stats() const { return stats_; }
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
  [[nodiscard]] NullState null_state() const { return null_state_; }
  [[nodiscard]] double rate_hz() const { return rate_hz_; }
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
  struct CounterStep;  // the step from the last counter (pipeline.cpp)
  [[nodiscard]] CounterStep counter_step(std::int64_t t_us, std::uint16_t counter) const;
  /// A small step back within the late-frame window (at most 3 in a row).
  [[nodiscard]] bool is_late(const CounterStep& c) const;
  /// The step neither continues the sequence nor is a duplicate or late.
  [[nodiscard]] bool is_unexpected(const CounterStep& c) const;
  /// Timing, start-up null, calibration and estimate of one sample, with its counter step when
  /// already computed (`known_step`; null: computed here).
  void process_sample(std::int64_t t_us, const RawSample& raw, bool has_counter,
                      std::uint16_t counter, InputForm form, const CounterStep* known_step);
  void set_rate(double rate_hz);
  void log(const std::string& text);

  PipelineConfig cfg_;
  cal::HostCalibration cal_;
  est::AnyFilter filter_;
  ahrs::GpadcDecoder decoder_;
  ahrs::CanReassembler reassembler_;
  ahrs::GyroNullEstimator null_est_;
  NullState null_state_ = NullState::kFromFile;
  std::array<std::uint32_t, 3> null_sum_{};  // block of samples averaged for the null estimator
  std::uint32_t null_n_ = 0;
  double null_start_s_ = 0.0;     // board time (relative) of the first null sample
  double null_reported_s_ = 0.0;  // last "not still" report
  bool null_started_ = false;
  double rate_hz_ = 100.0;
  double paper_gap_s_ = 0.05;

  // Timing.
  bool have_time_ = false;
  std::uint16_t last_counter_ = 0;
  std::uint64_t n_ = 0;       // unwrapped counter / sample index
  std::uint64_t n_base_ = 0;  // n at t_base_
  double t_base_s_ = 0.0;     // relative to origin_s_
  double origin_s_ = 0.0;     // host time of the first sample, s since the epoch
  std::int64_t last_arrival_us_ = 0;
  std::uint32_t late_run_ = 0;  // consecutive late frames
  double sched_s_ = 0.0;        // paper form: schedule of the last frame (arrival domain)
  std::uint32_t pending_lost_ = 0;
  struct Held {  // a frame with an unexpected counter, waiting for the next one
    bool valid = false;
    std::int64_t t_us = 0;
    RawSample raw{};
    std::uint16_t counter = 0;
    InputForm form = InputForm::kChecked;
  };
  Held held_{};

  std::optional<ahrs::BoardStatus> board_status_;
  ahrs::BoardStatus can_status_{};
  bool rate_warned_ = false;
  PipelineStats stats_;
  AttitudeRecord record_;
  Outputs* outputs_ = nullptr;
  std::function<void(std::string_view)> log_;
};

}  // namespace ahrs::io
