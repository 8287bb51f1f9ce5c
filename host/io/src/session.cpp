// A host session: source -> pipeline -> outputs, recording, status line (see session.hpp).
#include "ahrs/io/session.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "ahrs/hal/posix/monotonic_clock.hpp"

namespace ahrs::io {
namespace {

void add_cause(std::string& out, const char* name, std::uint64_t n) {
  if (n == 0) return;
  if (!out.empty()) out += ", ";
  out += name;
  out += ' ';
  out += std::to_string(n);
}

}  // namespace

host::Expected<std::unique_ptr<FrameSource>> Session::open_source(const SessionConfig& config) {
  switch (config.input) {
    case InputKind::kSerial:
      return open_serial_source(config.device, config.baud, config.wait_for_device,
                                config.flush_input);
    case InputKind::kCan:
      return open_can_source(config.device, config.pipeline.can_layout.base_id,
                             config.wait_for_device);
    case InputKind::kLog:
      break;
  }
  return open_log_source(config.device, config.log);
}

host::Expected<std::unique_ptr<Session>> Session::open(const SessionConfig& config,
                                                       OpenFailure* failure) {
  OpenFailure ignored{};
  OpenFailure& what = failure != nullptr ? *failure : ignored;
  what = OpenFailure::kConfig;
  std::vector<host::FileUse> files = config.files;
  if (config.input != InputKind::kCan) {
    files.push_back({config.input == InputKind::kLog ? "the log" : "--serial", config.device});
  }
  files.push_back({"--out", config.out_path, true});
  files.push_back({config.record_flag, config.record_path, true});
  if (auto s = host::check_distinct_files(files); !s) return s.error();
  auto pipeline = Pipeline::create(config.pipeline);
  if (!pipeline) return pipeline.error();
  what = OpenFailure::kInput;
  auto source = open_source(config);
  if (!source) return source.error();
  if (config.input == InputKind::kLog && config.log.realtime &&
      (*source)->kind() == SourceKind::kPlainBytes) {
    what = OpenFailure::kConfig;
    return host::Error{"--realtime: " + config.device +
                       " is plain bytes, which carry no receive times to pace by (a raw log or "
                       "a candump log does)"};
  }
  std::unique_ptr<Session> s(new Session(config, std::move(*pipeline), std::move(*source)));
  what = OpenFailure::kOutput;
  if (auto opened = s->open_outputs(); !opened) {
    if (opened.code() == StatusCode::kInvalidArgument) what = OpenFailure::kConfig;  // UDP target
    return opened.error();
  }
  if (!config.calibration_source.empty()) s->log("calibration: " + config.calibration_source);
  return s;
}

host::Expected<void> Session::open_outputs() {
  // The order: what can be refused without creating anything first (a bad UDP target), then
  // the recording, then the record output, so that a failure prints no CSV header on stdout.
  if (!cfg_.udp_target.empty()) {
    if (auto s = udp_.open(cfg_.udp_target, cfg_.udp_format); !s) return s;
    outputs_.udp = &udp_;
  }
  if (!cfg_.record_path.empty()) {
    const bool can =
        source_->kind() == SourceKind::kCan || source_->kind() == SourceKind::kCandumpLog;
    auto s = can ? candump_.open(cfg_.record_path, host::WriteMode::kLive)
                 : raw_log_.open(cfg_.record_path, "source=" + source_->describe());
    if (!s) return s;
  }
  if (cfg_.out_path.empty()) return {};
  // A replay's output is made from a complete file: renamed into place only when complete.
  const auto mode =
      cfg_.input == InputKind::kLog ? host::WriteMode::kReplace : host::WriteMode::kLive;
  if (auto s = writer_.open(cfg_.out_path, cfg_.out_format, cfg_.line_buffered, mode); !s) {
    return s;
  }
  outputs_.writer = &writer_;
  return {};
}

Session::Session(const SessionConfig& config, Pipeline pipeline,
                 std::unique_ptr<FrameSource> source)
    : cfg_(config), pipeline_(std::move(pipeline)), source_(std::move(source)) {
  pipeline_.set_outputs(&outputs_);
  pipeline_.set_log([this](std::string_view m) { log(m); });
  start_us_ = hal::posix::monotonic_now_us();
  last_status_us_ = start_us_;
}

Session::~Session() { (void)finish(); }

void Session::set_callback(std::function<void(const AttitudeRecord&)> cb) {
  outputs_.callback = std::move(cb);
}

void Session::set_log(std::function<void(std::string_view)> log) { log_ = std::move(log); }

void Session::log(std::string_view text) {
  last_event_.assign(text);
  if (log_) {
    log_(text);
  } else {
    std::fprintf(stderr, "ahrs: %.*s\n", static_cast<int>(text.size()), text.data());
  }
}

void Session::on_bytes(std::int64_t t_us, std::span<const char> bytes) {
  if (raw_log_.is_open() && record_errors_ == 0) {
    auto s = raw_log_.write(t_us, bytes);
    if (s && cfg_.input != InputKind::kLog) s = raw_log_.flush();
    if (s) {
      ++recorded_;
    } else {
      ++record_errors_;
      record_error_ = s.error().message;
    }
  }
  pipeline_.on_bytes(t_us, bytes);
}

void Session::on_can(std::int64_t t_us, const hal::CanFrame& frame, bool error_frame,
                     std::string_view interface) {
  if (candump_.is_open() && record_errors_ == 0) {
    candump_line_.clear();
    format_candump_line(t_us, interface, frame, error_frame, candump_line_);
    if (auto s = candump_.write(candump_line_); s) {
      ++recorded_;
    } else {
      ++record_errors_;
      record_error_ = s.error().message;
    }
  }
  pipeline_.on_can(t_us, frame, error_frame);
}

void Session::on_link(bool up, std::int64_t t_us, std::string_view message) {
  if (!up) {
    pipeline_.on_link_down(t_us);
    if (raw_log_.is_open() && record_errors_ == 0) {
      auto s = raw_log_.write_link_down(t_us, message);
      if (s) s = raw_log_.flush();
      if (!s) {
        ++record_errors_;
        record_error_ = s.error().message;
      }
    }
  }
  log(message);
}

host::Expected<void> Session::step(std::uint32_t timeout_ms) {
  auto s = source_->poll(*this, timeout_ms);
  if (candump_.is_open() && record_errors_ == 0 && cfg_.input != InputKind::kLog) {
    if (auto f = candump_.flush(); !f) {
      ++record_errors_;
      record_error_ = f.error().message;
    }
  }
  return s;
}

host::Expected<void> Session::run(const volatile std::sig_atomic_t* stop, bool progress) {
  const std::int64_t interval_us = static_cast<std::int64_t>(cfg_.status_interval_s * 1e6);
  const std::int64_t end_us =
      cfg_.duration_s > 0 ? start_us_ + static_cast<std::int64_t>(cfg_.duration_s * 1e6) : 0;
  host::Expected<void> result;
  bool bounded_end = false;  // ended by duration_s
  while (stop == nullptr || *stop == 0) {
    auto s = step(100);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (!s) {
      result = s;
      break;
    }
    if (auto w = write_error(); !w) {  // an output or the recording failed: stop at once
      result = w;
      break;
    }
    const std::int64_t now = hal::posix::monotonic_now_us();
    if (progress && now - last_progress_us_ >= 200000) {
      last_progress_us_ = now;
      print_progress(false);
    }
    if (interval_us > 0 && now - last_status_us_ >= interval_us) {
      const std::uint64_t n = pipeline_.stats().samples;
      rate_hz_ = static_cast<double>(n - last_status_samples_) /
                 (static_cast<double>(now - last_status_us_) * 1e-6);
      last_status_samples_ = n;
      last_status_us_ = now;
      if (progress) std::fputs("\r\033[K", stderr);
      std::fprintf(stderr, "%s\n", status_line().c_str());
    }
    if (end_us > 0 && now >= end_us) {
      bounded_end = true;
      break;
    }
  }
  if (progress) print_progress(true);
  if (finished_) return result;
  finished_ = true;
  pipeline_.finish();  // held samples may still be written
  if (result) result = write_error();
  if (result && bounded_end) result = link_at_end();
  if (result && cfg_.input == InputKind::kLog && pipeline_.stats().samples == 0) {
    result =
        host::Error{StatusCode::kNotFound, cfg_.device + ": no sample frames found in this file (" +
                                               source_->describe() + ")"};
  }
  auto closed = close_outputs(result.ok());
  return result ? closed : result;
}

host::Expected<void> Session::link_at_end() const {
  const auto& l = source_->link();
  const bool live = source_->kind() == SourceKind::kSerial || source_->kind() == SourceKind::kCan;
  if (!live || l.up) return {};
  char what[160];
  std::snprintf(what, sizeof what,
                "the link was down at the end of the run, for the last %.1f s (%llu drop-outs): "
                "what the board sent then is lost",
                static_cast<double>(realtime_now_us() - l.down_since_us) * 1e-6,
                static_cast<unsigned long long>(l.disconnects));
  return host::Error{StatusCode::kUnavailable, cfg_.device + ": " + what};
}

host::Expected<void> Session::write_error() const {
  if (outputs_.write_errors > 0) {
    const std::uint64_t written = pipeline_.stats().records - outputs_.write_errors;
    return host::Error{StatusCode::kDataLoss, outputs_.first_error + " (output stopped after " +
                                                  std::to_string(written) + " records)"};
  }
  if (record_errors_ > 0) {
    return host::Error{StatusCode::kDataLoss, record_error_ + " (recording stopped after " +
                                                  std::to_string(recorded_) + " chunks)"};
  }
  return {};
}

host::Expected<void> Session::close_outputs(bool commit) {
  udp_.close();
  if (!commit) {
    writer_.abandon();
    (void)raw_log_.close();  // a live file keeps what was written
    candump_.abandon();
    return {};
  }
  host::Expected<void> first;
  auto keep_first = [&](host::Expected<void> s) {
    if (first && !s) first = std::move(s);
  };
  keep_first(writer_.close());
  keep_first(raw_log_.close());
  keep_first(candump_.commit());
  if (!first) close_failed_ = true;
  return first;
}

void Session::print_progress(bool final_line) {
  const double p = source_->progress();
  if (p < 0) return;
  constexpr int kWidth = 30;
  const int fill = static_cast<int>(p * kWidth + 0.5);
  char bar[kWidth + 1];
  for (int i = 0; i < kWidth; ++i) bar[i] = i < fill ? '#' : '.';
  bar[kWidth] = '\0';
  const double elapsed = static_cast<double>(hal::posix::monotonic_now_us() - start_us_) * 1e-6;
  const double rate = elapsed > 0 ? static_cast<double>(pipeline_.stats().samples) / elapsed : 0;
  std::fprintf(stderr, "\r\033[K[%s] %5.1f%%  %llu samples  %.0f samples/s%s", bar, p * 100.0,
               static_cast<unsigned long long>(pipeline_.stats().samples), rate,
               final_line ? "\n" : "");
  std::fflush(stderr);
}

host::Expected<void> Session::finish() {
  if (finished_) return {};
  finished_ = true;
  pipeline_.finish();
  if (auto w = write_error(); !w) {
    (void)close_outputs(false);
    return w;
  }
  return close_outputs(true);
}

std::string Session::status_line() const { return line(false); }

std::string Session::line(bool final) const {
  const auto& d = pipeline_.decoder_counters();
  const auto& c = pipeline_.can_counters();
  const auto& p = pipeline_.stats();
  const auto& l = source_->link();
  // A replay's time is the log's (its records' board time), not how long the replay took.
  const double wall_s = static_cast<double>(hal::posix::monotonic_now_us() - start_us_) * 1e-6;
  const bool log_time = cfg_.input == InputKind::kLog && outputs_.emitted > 1;
  const double elapsed = log_time ? outputs_.last_t_s - outputs_.first_t_s : wall_s;
  char head[160];
  std::snprintf(head, sizeof head,
                "ahrs: %.1f s | samples %llu (paper %llu, checked %llu, can %llu)", elapsed,
                static_cast<unsigned long long>(p.samples),
                static_cast<unsigned long long>(d.accepted_paper),
                static_cast<unsigned long long>(d.accepted_checked),
                static_cast<unsigned long long>(c.sets_completed));
  std::string causes;
  add_cause(causes, "checksum", d.bad_checksum);
  add_cause(causes, "fields", d.bad_field_count);
  add_cause(causes, "hex", d.missing_hex_prefix + d.non_hex_digit);
  add_cause(causes, "range", d.value_out_of_range);
  add_cause(causes, "no-checksum", d.missing_checksum);
  add_cause(causes, "no-terminator", d.missing_terminator);
  add_cause(causes, "no-line-end", d.missing_line_end);
  add_cause(causes, "too-long", d.too_long);
  add_cause(causes, "truncated", d.truncated);
  add_cause(causes, "unknown-sentence", d.unknown_sentence);
  add_cause(causes, "bad-status", d.bad_status_field);
  add_cause(causes, "can-incomplete", c.sets_incomplete);
  add_cause(causes, "can-conflicting", c.sets_conflicting);
  add_cause(causes, "can-dlc", c.bad_dlc);
  add_cause(causes, "duplicate", p.duplicates);
  add_cause(causes, "late", p.late);
  add_cause(causes, "counter", p.counter_rejected);
  const std::uint64_t rejected = d.rejected_total() + c.sets_incomplete + c.sets_conflicting +
                                 c.bad_dlc + p.duplicates + p.late + p.counter_rejected;
  std::string s = head;
  if (!cfg_.calibration_source.empty()) s += " | cal " + cfg_.calibration_source;
  s += " | rejected " + std::to_string(rejected);
  if (!causes.empty()) s += " (" + causes + ")";
  s += " | garbage bytes " + std::to_string(d.garbage_bytes);
  s += " | lost " + std::to_string(p.lost);
  if (p.board_gaps > 0) s += " (board gaps " + std::to_string(p.board_gaps) + ")";
  char rate[48];
  // The summary (and a run without status lines) gives the mean rate over the whole run.
  const double n =
      log_time ? static_cast<double>(outputs_.emitted - 1) : static_cast<double>(p.samples);
  const double mean_hz = elapsed > 0 ? n / elapsed : 0.0;
  std::snprintf(rate, sizeof rate, " | %.1f Hz", final || rate_hz_ == 0.0 ? mean_hz : rate_hz_);
  s += rate;
  if (source_->kind() == SourceKind::kSerial || source_->kind() == SourceKind::kCan) {
    if (l.up) {
      s += " | link up";
    } else {
      char buf[64];
      std::snprintf(buf, sizeof buf, " | LINK DOWN for %.1f s",
                    static_cast<double>(realtime_now_us() - l.down_since_us) * 1e-6);
      s += buf;
    }
    if (l.disconnects > 0) {
      char buf[96];
      // The outage still going on counts too, not only the ended ones.
      const double down_s =
          l.up ? 0.0 : static_cast<double>(realtime_now_us() - l.down_since_us) * 1e-6;
      std::snprintf(buf, sizeof buf, " (%llu drop-outs, %.1f s without link)",
                    static_cast<unsigned long long>(l.disconnects), l.outage_s + down_s);
      s += buf;
    }
    if (source_->kind() == SourceKind::kCan) {
      s += " | kernel drops " + std::to_string(l.can_kernel_drops);
      if (p.can_error_frames > 0) s += " | CAN error frames " + std::to_string(p.can_error_frames);
    }
  }
  if (cfg_.pipeline.startup_null) {
    s += " | gyro null: ";
    s += to_string(pipeline_.null_state());
  }
  if (!l.last_error.empty()) s += " | last error: " + l.last_error;
  return s;
}

std::string Session::summary() const {
  std::string s = line(true);
  const auto& l = source_->link();
  const auto& p = pipeline_.stats();
  s += "\nahrs: records " + std::to_string(p.records);
  if (recorded_ > 0) s += ", recorded " + std::to_string(recorded_) + " chunks";
  if (record_errors_ > 0) s += ", RECORDING ERRORS " + std::to_string(record_errors_);
  if (outputs_.write_errors > 0) s += ", OUTPUT ERRORS " + std::to_string(outputs_.write_errors);
  if (udp_.is_open() || udp_.sent() > 0)
    s += ", udp sent " + std::to_string(udp_.sent()) + " (errors " + std::to_string(udp_.errors()) +
         ")";
  if (l.log_malformed > 0) {
    s += "\nahrs: " + std::to_string(l.log_malformed) +
         " malformed log lines skipped (first at line " + std::to_string(l.log_first_bad_line) +
         ")";
  }
  if (l.log_fd_frames > 0)
    s += "\nahrs: " + std::to_string(l.log_fd_frames) + " CAN FD lines skipped";
  return s;
}

}  // namespace ahrs::io
