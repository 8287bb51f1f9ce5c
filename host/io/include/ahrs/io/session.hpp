// A complete host session: a frame source, the pipeline, the outputs, an optional recording and
// the periodic status line. `ahrs run`, `ahrs record` and `ahrs replay` are thin wrappers around
// it, and it is the C++ API for embedding the estimator in a flight control program:
//
//   ahrs::io::SessionConfig cfg;
//   cfg.input = ahrs::io::InputKind::kSerial;
//   cfg.device = "/dev/ttyUSB0";
//   auto cal = ahrs::cal::HostCalibration::load("calibration.toml");   // host::Expected<>
//   if (!cal) { fprintf(stderr, "%s\n", cal.message().c_str()); return 1; }
//   cfg.pipeline.calibration = *cal;
//   auto session = ahrs::io::Session::open(cfg);                      // host::Expected<>
//   if (!session) { fprintf(stderr, "%s\n", session.message().c_str()); return 1; }
//   (*session)->set_callback([](const ahrs::io::AttitudeRecord& r) { autopilot.feed(r); });
//   while (!stop) (*session)->step(50);     // in the AHRS thread; returns within ~50 ms
//
// host/io/examples/embed_example.cpp is a complete program. Everything runs on the caller's
// thread; the callback is called from step().
#pragma once

#include <csignal>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/io/candump_log.hpp"
#include "ahrs/io/output.hpp"
#include "ahrs/io/pipeline.hpp"
#include "ahrs/io/raw_log.hpp"
#include "ahrs/io/source.hpp"

namespace ahrs::io {

enum class InputKind : std::uint8_t { kSerial, kCan, kLog };

struct SessionConfig {
  InputKind input = InputKind::kSerial;
  std::string device;            ///< serial path, CAN interface, or log file
  std::uint32_t baud = 115200;   ///< serial
  bool wait_for_device = false;  ///< start even when the device/interface is not there yet
  LogOptions log;                ///< replay pacing
  PipelineConfig pipeline;
  std::string out_path;                  ///< "-" stdout, a file, or "" (no record output)
  OutputFormat out_format{};             ///< the first of OutputFormat: csv
  bool line_buffered = true;             ///< flush the output after every record (live)
  std::string udp_target;                ///< "" none; "HOST:PORT" / ":PORT" / "PORT"
  UdpFormat udp_format{};                ///< the first of UdpFormat: binary
  std::string record_path;               ///< "" none: raw log (serial) or candump log (CAN)
  std::string record_flag = "--record";  ///< how the user named record_path (in messages)
  /// Other files the caller reads (the config file, the calibration file): Session::open refuses
  /// when an output (out_path, record_path) is one of them, the input log or the other output,
  /// however the path is spelt (host::check_distinct_files).
  std::vector<host::FileUse> files;
  double status_interval_s = 5.0;  ///< status line period on stderr (<= 0: never)
  double duration_s = 0.0;         ///< run() stops after this long (<= 0: until the end / stopped)
  /// Where the calibration came from ("cal.toml", "the board's record on /dev/ttyUSB0"): in the
  /// status line and logged at the start. "" = not said.
  std::string calibration_source;
  /// Serial: discard what the port received before the session opened it (false after a
  /// command on the same port, whose trailing frames are then decoded too).
  bool flush_input = true;
};

/// Snapshot counters for the status line and the API.
struct SessionStats {
  double elapsed_s = 0.0;
  double rate_hz = 0.0;  ///< samples per second over the last status interval
};

class Session final : private ChunkHandler {
 public:
  /// What a failed open() could not do, for a program's exit code.
  enum class OpenFailure : std::uint8_t {
    kConfig,  ///< the configuration (an output that is an input, a bad filter or UDP target)
    kInput,   ///< the source (no such device, an unreadable log)
    kOutput,  ///< an output or the recording (cannot create, the header not written)
  };
  /// Opens the source, outputs and recording. Errors name the device or file; `failure`, when
  /// given, says which part failed.
  static host::Expected<std::unique_ptr<Session>> open(const SessionConfig& config,
                                                       OpenFailure* failure = nullptr);
  ~Session();

  /// Called for every record (from step()).
  void set_callback(std::function<void(const AttitudeRecord&)> cb);
  /// Messages (link events, start-up, warnings); default: "ahrs: <message>" on stderr.
  void set_log(std::function<void(std::string_view)> log);

  /// One iteration: waits at most `timeout_ms` for input and processes it. An error with
  /// kOutOfRange: the input (a log) has ended; any other error: fatal (its message says why).
  host::Expected<void> step(std::uint32_t timeout_ms);

  /// Runs until the log ends, duration_s elapses or *stop becomes non-zero, printing the status
  /// line every status_interval_s and, when `progress`, a progress bar for logs. Ok at a normal
  /// end; else the error that ended it: the fatal input error, a live link that is down when
  /// duration_s ends (what the board sent then is lost), the first write error of an
  /// output or the recording (output_failed(); the run stops at once), or, for a log, no sample
  /// frames at all. On an error the outputs are not committed: a replay's --out file
  /// (host::OutputFile kReplace) is dropped and an existing file of that name stays as it was;
  /// live files keep what was written.
  host::Expected<void> run(const volatile std::sig_atomic_t* stop, bool progress);

  /// Bytes that arrived on the same link before the session opened it (`ahrs run`'s start-up
  /// command to the board): decoded, counted and recorded as if the source had read them.
  void inject_bytes(std::int64_t t_us, std::span<const char> bytes) { on_bytes(t_us, bytes); }

  /// Ends the pipeline (counts incomplete CAN sets), then flushes, fsyncs and closes the outputs
  /// and the recording (a replay's --out is renamed into place). The error says what was lost.
  host::Expected<void> finish();
  /// True when the session ended because an output or the recording could not be written.
  [[nodiscard]] bool output_failed() const {
    return outputs_.write_errors > 0 || record_errors_ > 0 || close_failed_;
  }

  /// The status line (no newline): frames accepted, rejected by cause, lost, rate, link.
  [[nodiscard]] std::string status_line() const;
  /// A multi-line final summary.
  [[nodiscard]] std::string summary() const;

  [[nodiscard]] const Pipeline& pipeline() const { return pipeline_; }
  [[nodiscard]] const FrameSource& source() const { return *source_; }
  [[nodiscard]] std::uint64_t recorded_items() const { return recorded_; }

 private:
  Session(const SessionConfig& config, Pipeline pipeline, std::unique_ptr<FrameSource> source);
  /// Opens the configured source.
  static host::Expected<std::unique_ptr<FrameSource>> open_source(const SessionConfig& config);
  /// Opens the record file, the UDP target and the recording.
  host::Expected<void> open_outputs();
  /// An error when a live link is down at the end of a run bounded by duration_s.
  [[nodiscard]] host::Expected<void> link_at_end() const;
  /// The first write error of an output or the recording, with what was written before it.
  [[nodiscard]] host::Expected<void> write_error() const;
  /// Closes the outputs: commits them (`commit`) or drops them; the first error.
  host::Expected<void> close_outputs(bool commit);
  void on_bytes(std::int64_t t_us, std::span<const char> bytes) override;
  void on_can(std::int64_t t_us, const hal::CanFrame& frame, bool error_frame,
              std::string_view interface) override;
  void on_link(bool up, std::int64_t t_us, std::string_view message) override;
  void log(std::string_view text);
  /// The status line; `final`: over the whole run (the summary), else since the last line.
  [[nodiscard]] std::string line(bool final) const;
  void print_progress(bool final_line);

  SessionConfig cfg_;
  Pipeline pipeline_;
  std::unique_ptr<FrameSource> source_;
  RecordWriter writer_;
  UdpSender udp_;
  Outputs outputs_;
  RawLogWriter raw_log_;
  host::OutputFile candump_;
  std::string candump_line_;
  std::uint64_t recorded_ = 0;
  std::uint64_t record_errors_ = 0;
  std::string record_error_;   ///< the first recording error
  bool close_failed_ = false;  ///< committing an output failed
  std::function<void(std::string_view)> log_;
  std::string last_event_;
  // Status line rate.
  std::int64_t start_us_ = 0;
  std::int64_t last_status_us_ = 0;
  std::uint64_t last_status_samples_ = 0;
  double rate_hz_ = 0.0;
  std::int64_t last_progress_us_ = 0;
  bool finished_ = false;
};

}  // namespace ahrs::io
