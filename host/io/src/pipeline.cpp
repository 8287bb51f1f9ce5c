// decode -> sample clock -> start-up null -> calibrate -> estimator -> record (see pipeline.hpp).
#include "ahrs/io/pipeline.hpp"

#include <cstdio>

#include "ahrs/io/record_builder.hpp"

namespace ahrs::io {

est::FilterConfig board_filter_config() {
  est::FilterConfig c;
  c.gyro_bias_rw_radps2_rthz = kBoardGyroBiasWalkRadpsRts;
  c.gyro_delay_s = 0.0;  // the board's sensor model: no gyro filter, every channel at one instant
  return c;
}

namespace {

StartupNullConfig null_config(const PipelineConfig& c) {
  return {c.still_s, c.still_timeout_s, c.still_max_p2p_codes, c.still_max_variance_codes2};
}

void no_log(std::string_view /*message*/) {}

}  // namespace

host::Expected<Pipeline> Pipeline::create(const PipelineConfig& config) {
  if (!(config.rate_hz > 0.0) || config.rate_hz > 100000.0) {
    return host::Error{StatusCode::kOutOfRange, "sample rate must be > 0 Hz"};
  }
  if (!config.calibration.fixed().validate().ok()) {
    return host::Error{
        "calibration is not valid (a channel scale/null out of range or a bad mounting)"};
  }
  if (!config.can_layout.validate().ok()) {
    return host::Error{StatusCode::kOutOfRange,
                       "CAN base ID leaves no room for ten 11-bit IDs (base + 9 must be <= 0x7FF)"};
  }
  auto filter = est::AnyFilter::make(config.filter, config.filter_config);
  if (!filter) {
    const auto names = est::AnyFilter::names();
    return host::Error{StatusCode::kNotFound,
                       host::unknown_name_message("filter", config.filter, names)};
  }
  return Pipeline(config, std::move(*filter));
}

Pipeline::Pipeline(const PipelineConfig& config, est::AnyFilter filter)
    : cfg_(config),
      cal_(config.calibration),
      filter_(std::move(filter)),
      reassembler_(config.can_layout),
      clock_(config.rate_hz, config.paper_gap_s),
      null_(null_config(config), config.rate_hz,
            config.startup_null && config.calibration.needs_gyro_null()),
      log_(no_log) {
  holding_ = config.adopt_board_rate && config.wait_for_board_rate &&
             null_.state() == NullState::kCollecting;
}

void Pipeline::set_log(std::function<void(std::string_view)> log) {
  log_ = log ? std::move(log) : no_log;
}

PipelineStats Pipeline::stats() const {
  PipelineStats s = stats_;
  static_cast<ClockCounters&>(s) = clock_.counters();
  static_cast<NullCounters&>(s) = null_.counters();
  return s;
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
  const auto& layout = cfg_.can_layout;
  if (frame.extended || frame.remote || !ahrs::is_ours(layout, frame.id)) {
    ++stats_.can_foreign;
    return;
  }
  if (ahrs::is_command_id(layout, frame.id)) {
    ++stats_.can_command;
    return;
  }
  const ahrs::CanFrame f = hal::to_proto(frame);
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
  release_held();
  clock_.finish();
}

void Pipeline::handle_status(const ahrs::BoardStatus& s, bool flags_seen) {
  ++stats_.status_messages;
  if (flags_seen && s.sample_gap) ++stats_.board_gaps;
  board_status_ = s;
  if (cfg_.adopt_board_rate && s.sample_rate_hz > 0 &&
      static_cast<double>(s.sample_rate_hz) != clock_.rate_hz()) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "board reports a sample rate of %u Hz (configured %g Hz): using the board's",
                  static_cast<unsigned>(s.sample_rate_hz), clock_.rate_hz());
    log_(buf);
    set_rate(s.sample_rate_hz);
  }
  release_held();
}

void Pipeline::release_held() {
  if (!holding_) return;
  holding_ = false;
  for (const SampleFrame& f : held_) {
    clock_.push(
        f, [this](const SampleFrame& g, const SampleTime& t) { process(g, t); }, log_);
  }
  held_.clear();
  held_.shrink_to_fit();
}

void Pipeline::set_rate(double rate_hz) {
  clock_.set_rate(rate_hz);
  null_.set_rate(rate_hz);
}

void Pipeline::handle_sample(std::int64_t t_us, const RawSample& raw, bool has_counter,
                             std::uint16_t counter, InputForm form) {
  ++stats_.samples;
  if (holding_) {
    held_.push_back(SampleFrame{t_us, raw, has_counter, counter, form});
    const bool long_enough = static_cast<double>(t_us - held_.front().t_us) >= kHoldMaxS * 1e6;
    if (long_enough || held_.size() >= kHoldMaxSamples) release_held();
    return;
  }
  clock_.push(
      SampleFrame{t_us, raw, has_counter, counter, form},
      [this](const SampleFrame& f, const SampleTime& t) { process(f, t); }, log_);
}

void Pipeline::process(const SampleFrame& frame, const SampleTime& time) {
  pending_lost_ += time.lost;
  if (null_.consume(time.t_rel_s, frame.raw, cal_, log_)) return;

  const FilterInput in = filter_input(cal_, frame.raw, time.t_rel_s);
  if (in.flags & kFlagRailed) ++stats_.railed;
  if (in.flags & kFlagSaturated) ++stats_.saturated;
  const est::Estimate& e = filter_.update(in.sample);
  if (e.flags.sample_rejected) ++stats_.filter_rejected;

  record_.t_s = clock_.origin_s() + time.t_rel_s;
  record_.t_host_s = static_cast<double>(frame.t_us) * 1e-6;
  record_.counter = time.n;
  set_attitude(e, cfg_.frame, record_);
  record_.lost = pending_lost_;
  record_.flags = in.flags | estimate_flags(e.flags) | (pending_lost_ > 0 ? kFlagGap : 0u);
  record_.form = frame.form;
  pending_lost_ = 0;
  ++stats_.records;
  if (outputs_ != nullptr) outputs_->emit(record_);
}

}  // namespace ahrs::io
