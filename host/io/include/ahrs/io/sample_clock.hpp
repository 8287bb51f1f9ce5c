// The pipeline's sample clock: where each decoded sample stands on the board's time line.
//
// Input: each sample set as it was decoded, with its host arrival time and, for checked frames
// and CAN sets, the board's 16-bit sample counter. Output: the samples that go on, in order, each
// with its time t_rel_s (seconds since the first sample, on the board's clock), its unwrapped
// counter n and the samples lost right before it. Dropped and held samples produce nothing.
//
// With a counter (dt is never taken from arrival times):
//  - the forward step d = (c - c_prev) mod 2^16, plus the multiple of 2^16 that best matches the
//    arrival-time gap times the rate (so a host-side outage longer than 2^16 samples still counts
//    the right number of lost samples). t_rel = t_base + (n - n_base) / rate; lost = d - 1.
//  - d = 0 is a duplicate (dropped, counted); a small backward step (<= kReorderWindow, at most
//    three in a row) is a late frame (dropped, counted); a large backward step is a board restart
//    (counted; the time line continues from the arrival gap).
//  - a counter that neither continues the sequence nor fits the arrival gap (a step back beyond
//    the late-frame window, or a step forward of more than 2 x the gap's samples + kJumpSlack) is
//    held back for one frame: the NMEA XOR checksum cannot see two equal bit flips in two
//    characters or two swapped digits, and such a counter would move the time line for the rest
//    of the run. When the next frame continues the held one (counter + 1), the step was real (a
//    board restart, or samples lost in a buffer that arrival times do not show): both go on, in
//    order. Otherwise the held frame is dropped and counted (counter_rejected).
// Without a counter (paper frames): each advances the time by 1 / rate; a frame that arrives
// more than the gap threshold later than the schedule (the lower envelope of arrivals, so bursts
// from USB buffering do not count) marks round(lag * rate) samples as lost.
//
// set_rate() changes the rate from the next sample on; the time line stays continuous.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

#include "ahrs/io/attitude.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::io {

/// Backward counter steps up to this many samples are late frames, larger ones a board restart.
inline constexpr std::uint32_t kReorderWindow = 64;
/// A forward counter step of more than 2 x (arrival gap x rate) + this is held for confirmation.
inline constexpr std::uint32_t kJumpSlack = 32;

/// A decoded sample set as it arrived.
struct SampleFrame {
  std::int64_t t_us = 0;  ///< host arrival time, us since the epoch
  RawSample raw{};
  bool has_counter = false;
  std::uint16_t counter = 0;  ///< the board's counter (when has_counter)
  InputForm form = InputForm::kChecked;
};

/// Where a sample stands on the time line.
struct SampleTime {
  double t_rel_s = 0.0;    ///< s since the first sample (board clock)
  std::uint64_t n = 0;     ///< unwrapped counter; paper frames: sample index
  std::uint32_t lost = 0;  ///< samples lost right before this one
};

/// What the clock counted.
struct ClockCounters {
  std::uint64_t lost = 0;              ///< samples lost (counter steps, paper gaps)
  std::uint64_t duplicates = 0;        ///< same counter twice in a row (dropped)
  std::uint64_t late = 0;              ///< small backward counter step (dropped)
  std::uint64_t counter_resets = 0;    ///< large backward step: the board restarted
  std::uint64_t counter_jumps = 0;     ///< confirmed forward jumps beyond the arrival gap
  std::uint64_t counter_rejected = 0;  ///< unexpected counter not confirmed (dropped)
};

class SampleClock {
 public:
  using Log = std::function<void(std::string_view)>;
  /// Receives each sample that goes on, with its time.
  using Emit = std::function<void(const SampleFrame&, const SampleTime&)>;

  /// `paper_gap_s`: lag of a paper frame that counts as lost samples (0: max(50 ms, 3.5 / rate)).
  SampleClock(double rate_hz, double paper_gap_s);

  /// Places `frame` and emits what goes on (nothing, the frame, or a held frame and then this
  /// one). `log` receives restarts and rejected counters.
  void push(const SampleFrame& frame, const Emit& emit, const Log& log);
  /// End of input: a held frame that nothing confirmed is rejected.
  void finish();
  /// The board's rate from the next sample on.
  void set_rate(double rate_hz);

  [[nodiscard]] double rate_hz() const { return rate_hz_; }
  /// Host time of the first sample, s since the epoch (0 before it).
  [[nodiscard]] double origin_s() const { return origin_s_; }
  [[nodiscard]] const ClockCounters& counters() const { return counters_; }

 private:
  struct CounterStep;
  [[nodiscard]] CounterStep counter_step(std::int64_t t_us, std::uint16_t counter) const;
  [[nodiscard]] bool is_late(const CounterStep& c) const;
  [[nodiscard]] bool is_unexpected(const CounterStep& c) const;
  /// A frame with an unexpected counter: hold it, or release the held one it confirms.
  void hold_or_confirm(const SampleFrame& frame, const Emit& emit, const Log& log);
  /// The time of `frame` (false: dropped), with its counter step when already computed.
  bool place(const SampleFrame& frame, const CounterStep* known_step, SampleTime& out,
             const Log& log);
  void start(const SampleFrame& frame);
  bool advance_by_counter(const CounterStep& c, std::uint32_t& lost, const Log& log);
  std::uint32_t advance_by_schedule(double arrival_s);

  double rate_hz_;
  double paper_gap_config_s_;
  double paper_gap_s_;
  bool have_time_ = false;
  std::uint16_t last_counter_ = 0;
  std::uint64_t n_ = 0;       // unwrapped counter / sample index
  std::uint64_t n_base_ = 0;  // n at t_base_s_
  double t_base_s_ = 0.0;     // relative to origin_s_
  double origin_s_ = 0.0;     // host time of the first sample, s since the epoch
  std::int64_t last_arrival_us_ = 0;
  std::uint32_t late_run_ = 0;  // consecutive late frames
  double sched_s_ = 0.0;        // paper form: schedule of the last frame (arrival domain)
  bool held_valid_ = false;     // a frame with an unexpected counter waits for the next one
  SampleFrame held_{};
  ClockCounters counters_;
};

}  // namespace ahrs::io
