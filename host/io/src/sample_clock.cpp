// The pipeline's sample clock (see sample_clock.hpp).
#include "ahrs/io/sample_clock.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ahrs::io {
namespace {

double auto_paper_gap(double configured, double rate_hz) {
  if (configured > 0.0) return configured;
  return std::max(0.05, 3.5 / rate_hz);
}

}  // namespace

// Forward step d16 plus the multiple k of 2^16 closest to the arrival gap (see the header).
struct SampleClock::CounterStep {
  std::uint32_t d16;
  double expected;  // samples the arrival gap spans
  double k;         // multiples of 2^16 added
  std::uint32_t back;
  bool backward;
  /// A forward step longer than the arrival gap can explain.
  [[nodiscard]] bool jump_beyond_gap() const {
    return !backward && k == 0.0 && static_cast<double>(d16) > 2.0 * expected + kJumpSlack;
  }
};

SampleClock::SampleClock(double rate_hz, double paper_gap_s)
    : rate_hz_(rate_hz),
      paper_gap_config_s_(paper_gap_s),
      paper_gap_s_(auto_paper_gap(paper_gap_s, rate_hz)) {}

void SampleClock::set_rate(double rate_hz) {
  if (have_time_) {
    t_base_s_ += static_cast<double>(n_ - n_base_) / rate_hz_;
    n_base_ = n_;
  }
  rate_hz_ = rate_hz;
  paper_gap_s_ = auto_paper_gap(paper_gap_config_s_, rate_hz);
}

void SampleClock::finish() {
  if (held_valid_) {  // the last frame had an unexpected counter and nothing confirmed it
    held_valid_ = false;
    ++counters_.counter_rejected;
  }
}

SampleClock::CounterStep SampleClock::counter_step(std::int64_t t_us, std::uint16_t counter) const {
  CounterStep c{};
  c.d16 = static_cast<std::uint16_t>(counter - last_counter_);
  const double gap_s = std::max(0.0, static_cast<double>(t_us - last_arrival_us_) * 1e-6);
  c.expected = gap_s * rate_hz_;
  c.k = std::max(0.0, std::round((c.expected - c.d16) / 65536.0));
  c.back = 65536u - c.d16;
  c.backward = c.k == 0.0 && 2.0 * c.expected < static_cast<double>(c.d16) - c.back;
  return c;
}

bool SampleClock::is_late(const CounterStep& c) const {
  return c.backward && c.back <= kReorderWindow && late_run_ < 3;
}

bool SampleClock::is_unexpected(const CounterStep& c) const {
  if (c.d16 == 0 || is_late(c)) return false;  // duplicate, late
  return c.backward || c.jump_beyond_gap();
}

void SampleClock::push(const SampleFrame& frame, const Emit& emit, const Log& log) {
  CounterStep c{};
  const bool timed = frame.has_counter && have_time_;
  if (timed) {
    c = counter_step(frame.t_us, frame.counter);
    if (is_unexpected(c)) {
      hold_or_confirm(frame, emit, log);
      return;
    }
  }
  if (held_valid_) {  // the sequence went on without the held frame: its counter was corrupt
    held_valid_ = false;
    ++counters_.counter_rejected;
    char buf[128];
    std::snprintf(buf, sizeof buf,
                  "dropped a frame whose counter %u did not fit the sequence (%u before it)",
                  static_cast<unsigned>(held_.counter), static_cast<unsigned>(last_counter_));
    if (counters_.counter_rejected <= 10) log(buf);
  }
  SampleTime t;
  if (place(frame, timed ? &c : nullptr, t, log)) emit(frame, t);
}

void SampleClock::hold_or_confirm(const SampleFrame& frame, const Emit& emit, const Log& log) {
  if (held_valid_ && frame.counter == static_cast<std::uint16_t>(held_.counter + 1)) {
    // Confirmed: the held frame starts the new sequence, this one follows it (its step is taken
    // again, from the held frame).
    const SampleFrame h = held_;
    held_valid_ = false;
    SampleTime t;
    if (place(h, nullptr, t, log)) emit(h, t);
    if (place(frame, nullptr, t, log)) emit(frame, t);
    return;
  }
  if (held_valid_) ++counters_.counter_rejected;
  held_valid_ = true;
  held_ = frame;
}

bool SampleClock::place(const SampleFrame& frame, const CounterStep* known_step, SampleTime& out,
                        const Log& log) {
  std::uint32_t lost = 0;
  if (!have_time_) {
    start(frame);
  } else if (frame.has_counter) {
    const CounterStep c =
        known_step != nullptr ? *known_step : counter_step(frame.t_us, frame.counter);
    if (!advance_by_counter(c, lost, log)) return false;
  } else {
    lost = advance_by_schedule(static_cast<double>(frame.t_us) * 1e-6);
  }
  last_counter_ = frame.counter;
  last_arrival_us_ = frame.t_us;
  counters_.lost += lost;
  out.t_rel_s = t_base_s_ + static_cast<double>(n_ - n_base_) / rate_hz_;
  out.n = n_;
  out.lost = lost;
  return true;
}

// t = t0 + (n - n0) / rate, times relative to the first sample (precision).
void SampleClock::start(const SampleFrame& frame) {
  have_time_ = true;
  n_ = frame.has_counter ? frame.counter : 0;
  n_base_ = n_;
  t_base_s_ = 0.0;
  origin_s_ = static_cast<double>(frame.t_us) * 1e-6;
  sched_s_ = 0.0;
}

// false: a duplicate or a late frame (dropped, n stays).
bool SampleClock::advance_by_counter(const CounterStep& c, std::uint32_t& lost, const Log& log) {
  if (c.d16 == 0) {
    ++counters_.duplicates;
    return false;
  }
  if (is_late(c)) {
    ++late_run_;
    ++counters_.late;
    return false;
  }
  // Forward interpretation: d16 plus the multiple of 2^16 closest to the arrival gap.
  std::uint64_t delta = c.d16 + static_cast<std::uint64_t>(c.k) * 65536u;
  if (c.jump_beyond_gap()) ++counters_.counter_jumps;  // (confirmed by the next frame)
  if (c.backward) {
    // The board restarted (its counter began again): continue the time line by the gap.
    ++counters_.counter_resets;
    char buf[128];
    std::snprintf(buf, sizeof buf, "board sample counter jumped back by %u: board restarted?",
                  static_cast<unsigned>(c.back));
    log(buf);
    delta = static_cast<std::uint64_t>(std::max(1.0, std::round(c.expected)));
  }
  late_run_ = 0;
  lost = static_cast<std::uint32_t>(std::min<std::uint64_t>(delta - 1, 0xFFFFFFFFu));
  n_ += delta;
  return true;
}

// Paper form: the schedule is the lower envelope of arrivals (relative seconds). Returns lost.
std::uint32_t SampleClock::advance_by_schedule(double arrival_s) {
  const double rel = arrival_s - origin_s_;
  const double pred = sched_s_ + 1.0 / rate_hz_;
  const double lag = rel - pred;
  std::uint64_t step = 1;
  if (lag > paper_gap_s_) step = 1 + static_cast<std::uint64_t>(std::llround(lag * rate_hz_));
  double sched = sched_s_ + static_cast<double>(step) / rate_hz_;
  if (rel < sched) {
    sched = rel;  // early: we were behind (buffered burst, or the board clock is fast)
  } else if (step == 1) {
    sched += 0.002 * (rel - sched);  // creep toward late arrivals (board clock slow)
  }
  sched_s_ = sched;
  n_ += step;
  return static_cast<std::uint32_t>(step - 1);
}

}  // namespace ahrs::io
