// decode -> timing -> calibrate -> gyro null -> estimator (see pipeline.hpp).
#include "ahrs/io/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ahrs/est/frames.hpp"

namespace ahrs::io {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The stillness bounds are for 100 Hz data: at higher rates the estimator is fed means of
// null_block(rate) consecutive samples, so white noise (which grows with the bandwidth, i.e. with
// the rate) is judged at the same 100 Hz bandwidth whatever the board's rate.
std::uint32_t null_block(double rate_hz) {
  return static_cast<std::uint32_t>(std::max(1.0, std::round(rate_hz / 100.0)));
}

ahrs::GyroNullConfig null_config(const PipelineConfig& c, double rate_hz) {
  ahrs::GyroNullConfig g;
  const double n = std::clamp(std::round(c.still_s * rate_hz / null_block(rate_hz)), 1.0,
                              static_cast<double>(ahrs::GyroNullConfig::kMaxSamples));
  g.samples = static_cast<std::uint32_t>(n);
  g.max_peak_to_peak_codes = c.still_max_p2p_codes;
  g.max_variance_codes2 = c.still_max_variance_codes2;
  return g;
}

double auto_paper_gap(double configured, double rate_hz) {
  if (configured > 0.0) return configured;
  return std::max(0.05, 3.5 / rate_hz);
}

}  // namespace

std::string_view to_string(NullState s) {
  switch (s) {
    case NullState::kFromFile:
      return "from calibration file";
    case NullState::kCollecting:
      return "measuring (keep the board still)";
    case NullState::kMeasured:
      return "measured at start-up";
    case NullState::kNominal:
      return "NOMINAL (no still start-up; output flagged)";
  }
  return "unknown";
}

std::optional<Pipeline> Pipeline::create(const PipelineConfig& config, std::string& error) {
  if (!(config.rate_hz > 0.0) || config.rate_hz > 100000.0) {
    error = "sample rate must be > 0 Hz";
    return std::nullopt;
  }
  if (!config.calibration.fixed().validate().ok()) {
    error = "calibration is not valid (a channel scale/null out of range or a bad mounting)";
    return std::nullopt;
  }
  if (!config.can_layout.validate().ok()) {
    error = "CAN base ID leaves no room for ten 11-bit IDs (base + 9 must be <= 0x7FF)";
    return std::nullopt;
  }
  auto filter = est::AnyFilter::make(config.filter, config.filter_config);
  if (!filter) {
    error = "unknown filter '" + config.filter + "' (valid:";
    for (auto n : est::AnyFilter::names()) {
      error += " ";
      error += n;
    }
    error += ")";
    return std::nullopt;
  }
  return Pipeline(config, std::move(*filter));
}

Pipeline::Pipeline(const PipelineConfig& config, est::AnyFilter filter)
    : cfg_(config),
      cal_(config.calibration),
      filter_(std::move(filter)),
      reassembler_(config.can_layout),
      null_est_(null_config(config, config.rate_hz)),
      rate_hz_(config.rate_hz),
      paper_gap_s_(auto_paper_gap(config.paper_gap_s, config.rate_hz)) {
  null_state_ = cal_.needs_gyro_null() ? NullState::kCollecting : NullState::kFromFile;
}

void Pipeline::log(const std::string& text) {
  if (log_) log_(text);
}

void Pipeline::on_bytes(std::int64_t t_us, std::span<const char> bytes) {
  ahrs::Message m;
  while (decoder_.poll(bytes, m)) {
    if (m.kind == ahrs::MessageKind::kStatus) {
      handle_status(m.status, true);
    } else {
      const InputForm form =
          m.frame.form == ahrs::FrameForm::kPaper ? InputForm::kPaper : InputForm::kChecked;
      handle_sample(t_us, m.frame.sample, m.frame.has_counter, m.frame.counter, form);
    }
  }
}

void Pipeline::on_can(std::int64_t t_us, const hal::CanFrame& frame, bool error_frame) {
  if (error_frame) {
    ++stats_.can_error_frames;
    return;
  }
  ahrs::CanFrame f;
  f.id = frame.id | (frame.extended ? ahrs::kCanEffFlag : 0u) |
         (frame.remote ? ahrs::kCanRtrFlag : 0u);
  f.dlc = frame.dlc;
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(frame.data[i]);
  const auto& layout = cfg_.can_layout;
  if (frame.extended || frame.remote || !ahrs::is_ours(layout, frame.id)) {
    ++stats_.can_foreign;
    return;
  }
  if (ahrs::is_command_id(layout, frame.id)) {
    ++stats_.can_command;
    return;
  }
  if (ahrs::is_status_id(layout, frame.id)) {
    if (ahrs::unpack_status(layout, f, can_status_).ok()) {
      handle_status(can_status_, frame.id == layout.status_id(2));
    } else {
      ++stats_.can_status_bad;
    }
    return;
  }
  if (auto set = reassembler_.push(f)) {
    handle_sample(t_us, set->sample, true, set->counter, InputForm::kCan);
  }
}

void Pipeline::on_link_down(std::int64_t /*t_us*/) {
  ++stats_.link_down;
  decoder_.reset();  // a sentence cut by the outage must not be glued to the next bytes
}

void Pipeline::finish() {
  reassembler_.flush();
  if (held_.valid) {  // the last frame had an unexpected counter and nothing confirmed it
    held_.valid = false;
    ++stats_.counter_rejected;
  }
}

void Pipeline::handle_status(const ahrs::BoardStatus& s, bool flags_seen) {
  ++stats_.status_messages;
  if (flags_seen && s.sample_gap) ++stats_.board_gaps;
  board_status_ = s;
  if (cfg_.adopt_board_rate && s.sample_rate_hz > 0 &&
      static_cast<double>(s.sample_rate_hz) != rate_hz_) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "board reports a sample rate of %u Hz (configured %g Hz): using the board's",
                  static_cast<unsigned>(s.sample_rate_hz), rate_hz_);
    log(buf);
    set_rate(s.sample_rate_hz);
  }
}

void Pipeline::set_rate(double rate_hz) {
  if (have_time_) {
    t_base_s_ += static_cast<double>(n_ - n_base_) / rate_hz_;
    n_base_ = n_;
  }
  rate_hz_ = rate_hz;
  paper_gap_s_ = auto_paper_gap(cfg_.paper_gap_s, rate_hz);
  if (null_state_ == NullState::kCollecting) {
    null_est_ = ahrs::GyroNullEstimator(null_config(cfg_, rate_hz));
    null_sum_ = {};
    null_n_ = 0;
  }
}

// Forward step d16 plus the multiple k of 2^16 closest to the arrival gap (see pipeline.hpp).
struct Pipeline::CounterStep {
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

Pipeline::CounterStep Pipeline::counter_step(std::int64_t t_us, std::uint16_t counter) const {
  CounterStep c{};
  c.d16 = static_cast<std::uint16_t>(counter - last_counter_);
  const double gap_s = std::max(0.0, static_cast<double>(t_us - last_arrival_us_) * 1e-6);
  c.expected = gap_s * rate_hz_;
  c.k = std::max(0.0, std::round((c.expected - c.d16) / 65536.0));
  c.back = 65536u - c.d16;
  c.backward = c.k == 0.0 && 2.0 * c.expected < static_cast<double>(c.d16) - c.back;
  return c;
}

bool Pipeline::is_late(const CounterStep& c) const {
  return c.backward && c.back <= kReorderWindow && late_run_ < 3;
}

bool Pipeline::is_unexpected(const CounterStep& c) const {
  if (c.d16 == 0 || is_late(c)) return false;  // duplicate, late
  return c.backward || c.jump_beyond_gap();
}

void Pipeline::handle_sample(std::int64_t t_us, const RawSample& raw, bool has_counter,
                             std::uint16_t counter, InputForm form) {
  ++stats_.samples;
  CounterStep c{};
  const bool timed = has_counter && have_time_;
  if (timed) {
    c = counter_step(t_us, counter);
    if (is_unexpected(c)) {
      if (held_.valid && counter == static_cast<std::uint16_t>(held_.counter + 1)) {
        // Confirmed: the held frame starts the new sequence, this one follows it (its step is
        // taken again, from the held frame).
        const Held h = held_;
        held_.valid = false;
        process_sample(h.t_us, h.raw, true, h.counter, h.form, nullptr);
        process_sample(t_us, raw, true, counter, form, nullptr);
        return;
      }
      if (held_.valid) ++stats_.counter_rejected;
      held_ = {true, t_us, raw, counter, form};
      return;
    }
  }
  if (held_.valid) {  // the sequence went on without the held frame: its counter was corrupt
    held_.valid = false;
    ++stats_.counter_rejected;
    char buf[128];
    std::snprintf(buf, sizeof buf,
                  "dropped a frame whose counter %u did not fit the sequence (%u before it)",
                  static_cast<unsigned>(held_.counter), static_cast<unsigned>(last_counter_));
    if (stats_.counter_rejected <= 10) log(buf);
  }
  process_sample(t_us, raw, has_counter, counter, form, timed ? &c : nullptr);
}

void Pipeline::process_sample(std::int64_t t_us, const RawSample& raw, bool has_counter,
                              std::uint16_t counter, InputForm form,
                              const CounterStep* known_step) {
  const double arrival_s = static_cast<double>(t_us) * 1e-6;
  std::uint32_t lost = 0;

  // ---- timing: t = t0 + (n - n0) / rate, times relative to the first sample (precision)
  if (!have_time_) {
    have_time_ = true;
    n_ = has_counter ? counter : 0;
    n_base_ = n_;
    t_base_s_ = 0.0;
    record_.t_s = 0.0;
    origin_s_ = arrival_s;
    sched_s_ = 0.0;
  } else if (has_counter) {
    const CounterStep c = known_step != nullptr ? *known_step : counter_step(t_us, counter);
    if (c.d16 == 0) {
      ++stats_.duplicates;
      return;
    }
    if (is_late(c)) {
      ++late_run_;
      ++stats_.late;
      return;  // a late frame: n stays
    }
    // Forward interpretation: d16 plus the multiple of 2^16 closest to the arrival gap.
    std::uint64_t delta = c.d16 + static_cast<std::uint64_t>(c.k) * 65536u;
    if (c.jump_beyond_gap()) ++stats_.counter_jumps;  // (confirmed by the next frame)
    if (c.backward) {
      // The board restarted (its counter began again): continue the time line by the gap.
      ++stats_.counter_resets;
      char buf[128];
      std::snprintf(buf, sizeof buf, "board sample counter jumped back by %u: board restarted?",
                    static_cast<unsigned>(c.back));
      log(buf);
      delta = static_cast<std::uint64_t>(std::max(1.0, std::round(c.expected)));
    }
    late_run_ = 0;
    lost = static_cast<std::uint32_t>(std::min<std::uint64_t>(delta - 1, 0xFFFFFFFFu));
    n_ += delta;
  } else {
    // Paper form: the schedule is the lower envelope of arrivals (relative seconds).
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
    lost = static_cast<std::uint32_t>(step - 1);
    n_ += step;
  }
  last_counter_ = counter;
  last_arrival_us_ = t_us;
  const double t_rel = t_base_s_ + static_cast<double>(n_ - n_base_) / rate_hz_;
  stats_.lost += lost;
  pending_lost_ += lost;

  // ---- start-up gyro null from a still period
  if (null_state_ == NullState::kCollecting) {
    if (!null_started_) {
      null_started_ = true;
      null_start_s_ = t_rel;
      char buf[96];
      std::snprintf(buf, sizeof buf, "measuring the gyro null: keep the board still for %.1f s",
                    cfg_.still_s);
      log(buf);
    }
    ++stats_.null_samples;
    for (std::size_t i = 0; i < 3; ++i) null_sum_[i] += raw.codes[3 + i];
    if (++null_n_ < null_block(rate_hz_)) return;
    std::array<std::uint16_t, 3> mean{};
    for (std::size_t i = 0; i < 3; ++i) {
      mean[i] = static_cast<std::uint16_t>((null_sum_[i] + null_n_ / 2) / null_n_);
      null_sum_[i] = 0;
    }
    null_n_ = 0;
    const auto st = null_est_.add_gyro(mean);
    if (st == ahrs::GyroNullEstimator::State::kDone) {
      auto nq = null_est_.null_q15();
      if (nq && cal_.set_gyro_null(*nq).ok()) {
        null_state_ = NullState::kMeasured;
        char buf[160];
        std::snprintf(buf, sizeof buf, "gyro null measured: %.2f %.2f %.2f codes",
                      (*nq)[0] / 32768.0, (*nq)[1] / 32768.0, (*nq)[2] / 32768.0);
        log(buf);
        return;  // this sample belonged to the still period; the next one is the first output
      }
    } else if (st != ahrs::GyroNullEstimator::State::kCollecting) {
      // Report the first refusal and then at most one per second of board time.
      const bool report = stats_.null_attempts_failed == 0 || t_rel - null_reported_s_ >= 1.0;
      ++stats_.null_attempts_failed;
      const auto s = null_est_.stats();
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "start-up not still (%s: gyro spread %u/%u/%u codes): gyro null refused, "
                    "retrying",
                    ahrs::to_string(st), static_cast<unsigned>(s.max_code[0] - s.min_code[0]),
                    static_cast<unsigned>(s.max_code[1] - s.min_code[1]),
                    static_cast<unsigned>(s.max_code[2] - s.min_code[2]));
      if (report) {
        null_reported_s_ = t_rel;
        log(buf);
      }
      null_est_.reset();
    }
    if (null_state_ == NullState::kCollecting && cfg_.still_timeout_s > 0.0 &&
        t_rel - null_start_s_ >= cfg_.still_timeout_s) {
      null_state_ = NullState::kNominal;
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "no still start-up within %.1f s: running with the nominal gyro null; every "
                    "record is flagged null_nominal",
                    cfg_.still_timeout_s);
      log(buf);
    }
    if (null_state_ == NullState::kCollecting) return;
  }

  // ---- calibrate (fixed point, common/) and estimate
  ahrs::CalibratedSample cs;
  const ahrs::PhysicalSample ps = cal_.apply(raw, &cs);
  est::ImuSample s;
  s.t_s = t_rel;
  s.accel_mps2 = Eigen::Vector3d(ps.accel_mps2[0], ps.accel_mps2[1], ps.accel_mps2[2]);
  s.gyro_radps = Eigen::Vector3d(ps.gyro_radps[0], ps.gyro_radps[1], ps.gyro_radps[2]);
  s.mag = Eigen::Vector3d(ps.mag_gauss[0], ps.mag_gauss[1], ps.mag_gauss[2]);
  s.mag_valid = (cs.railed_mask & 0x1C0u) == 0 && (cs.saturated_mask & 0x1C0u) == 0;
  std::uint32_t flags = 0;
  if (cs.railed_mask != 0) {
    flags |= kFlagRailed;
    ++stats_.railed;
  }
  if (cs.saturated_mask != 0) {
    flags |= kFlagSaturated;
    ++stats_.saturated;
  }
  if (cs.gyro_null_nominal) flags |= kFlagNullNominal;

  const est::Estimate& e = filter_.update(s);
  const est::Flags& f = e.flags;
  if (f.initialised) flags |= kFlagInitialised;
  if (f.at_rest) flags |= kFlagAtRest;
  if (f.mag_disturbed) flags |= kFlagMagDisturbed;
  if (f.accel_rejected) flags |= kFlagAccelRejected;
  if (f.gated) flags |= kFlagGated;
  if (f.reinitialised) flags |= kFlagReinitialised;
  if (f.mag_used) flags |= kFlagMagUsed;
  if (f.sample_rejected) {
    flags |= kFlagSampleRejected;
    ++stats_.filter_rejected;
  }
  if (pending_lost_ > 0) flags |= kFlagGap;

  Eigen::Quaterniond q = e.q_nb.normalized();
  if (cfg_.frame == NavFrame::kEnu) q = est::ned_to_enu(q);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d eul = est::euler_zyx(q);

  record_.t_s = origin_s_ + t_rel;
  record_.t_host_s = arrival_s;
  record_.counter = n_;
  record_.q = {q.w(), q.x(), q.y(), q.z()};
  record_.euler_deg = {eul.x() * kRadToDeg, eul.y() * kRadToDeg, eul.z() * kRadToDeg};
  record_.gyro_bias_radps = {e.gyro_bias_radps.x(), e.gyro_bias_radps.y(), e.gyro_bias_radps.z()};
  record_.attitude_std_deg = std::sqrt(std::max(0.0, e.attitude_cov_rad2.trace())) * kRadToDeg;
  record_.lost = pending_lost_;
  record_.flags = flags;
  record_.form = form;
  pending_lost_ = 0;
  ++stats_.records;
  if (outputs_ != nullptr) outputs_->emit(record_);
}

}  // namespace ahrs::io
