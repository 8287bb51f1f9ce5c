// Options shared by `ahrs run`, `ahrs record` and `ahrs replay`: registration on a CLI11
// subcommand, the config file, and the merge "defaults < config file < command-line flags".
#pragma once

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "ahrs/est/filters.hpp"
#include "ahrs/io/config.hpp"

namespace ahrs::app {

/// Flag values as parsed, and the CLI11 options (to ask whether a flag was given).
struct RunFlags {
  io::RunOptions v;  ///< values of the flags (defaults where not given)
  std::string config;
  std::string frame = "ned";
  std::string format = "csv";
  std::string udp_format = "binary";
  double duration_s = 0.0;
  std::map<std::string, CLI::Option*> opt;  ///< by long name

  bool given(const std::string& name) const {
    auto it = opt.find(name);
    return it != opt.end() && it->second->count() > 0;
  }
};

inline std::vector<std::string> filter_names() {
  std::vector<std::string> v;
  for (auto n : est::AnyFilter::names()) v.emplace_back(n);
  return v;
}

/// Input options of live commands (--serial, --can, --baud, --can-base-id, --wait).
inline void add_live_input_options(CLI::App* cmd, RunFlags& f) {
  auto* serial =
      cmd->add_option("--serial", f.v.serial, "Serial device of the board (e.g. /dev/ttyUSB0)");
  auto* can =
      cmd->add_option("--can", f.v.can, "SocketCAN interface of the board (e.g. can0, vcan0)");
  serial->excludes(can);
  f.opt["serial"] = serial;
  f.opt["can"] = can;
  f.opt["baud"] =
      cmd->add_option("--baud", f.v.baud, "Serial baud rate (115200, 230400, 460800, 921600)")
          ->check(CLI::Range(9600u, 4000000u))
          ->default_str("115200");
  f.opt["can-base-id"] = cmd->add_option("--can-base-id", f.v.can_base_id,
                                         "First of the board's six CAN IDs (e.g. 0x100)")
                             ->check(CLI::Range(0, 0x7FA))
                             ->default_str("0x100");
  f.opt["wait"] = cmd->add_flag("--wait", f.v.wait_for_device,
                                "Start even if the device/interface is not there yet (retry)");
  f.opt["duration"] = cmd->add_option("--duration", f.duration_s,
                                      "Stop after this many seconds (default: run until stopped)")
                          ->check(CLI::NonNegativeNumber);
}

/// Processing and output options (all three commands).
inline void add_processing_options(CLI::App* cmd, RunFlags& f, bool outputs) {
  f.opt["config"] =
      cmd->add_option("--config", f.config, "Configuration file (TOML, see docs/host.md)")
          ->check(CLI::ExistingFile);
  f.opt["calibration"] =
      cmd->add_option("--calibration", f.v.calibration_file, "Calibration file (TOML schema v1)")
          ->check(CLI::ExistingFile);
  f.opt["rate"] =
      cmd->add_option("--rate", f.v.rate_hz,
                      "Board sample rate in Hz until the board reports its own (default 100)")
          ->check(CLI::Range(0.1, 10000.0));
  f.opt["still"] = cmd->add_option("--still", f.v.still_s,
                                   "Start-up still period for the gyro null, s (default 2)")
                       ->check(CLI::Range(0.01, 300.0));
  f.opt["still-timeout"] =
      cmd->add_option("--still-timeout", f.v.still_timeout_s,
                      "Run with the nominal gyro null (flagged) after this many s without a still "
                      "start-up; 0: wait forever (default 10)")
          ->check(CLI::Range(0.0, 86400.0));
  f.opt["status-interval"] = cmd->add_option("--status-interval", f.v.status_interval_s,
                                             "Status line period on stderr, s (0: off; default 5)")
                                 ->check(CLI::Range(0.0, 86400.0));
  if (!outputs) return;
  f.opt["filter"] = cmd->add_option("--filter", f.v.filter, "Filter: mekf (default), paper, gyro")
                        ->check(CLI::IsMember(filter_names()));
  f.opt["frame"] =
      cmd->add_option("--frame", f.frame, "Navigation frame of the output: ned (default) or enu")
          ->check(CLI::IsMember({"ned", "enu"}));
  f.opt["out"] =
      cmd->add_option("--out", f.v.out, "Output file, '-' for stdout (default), '' for none");
  f.opt["format"] = cmd->add_option("--format", f.format, "Output format: csv (default) or jsonl")
                        ->check(CLI::IsMember({"csv", "jsonl"}));
  f.opt["udp"] = cmd->add_option(
      "--udp", f.v.udp, "Send one UDP datagram per sample to HOST:PORT (PORT alone: 127.0.0.1)");
  f.opt["udp-format"] =
      cmd->add_option("--udp-format", f.udp_format, "UDP datagrams: binary (default) or jsonl")
          ->check(CLI::IsMember({"binary", "jsonl"}));
}

/// Prints "ahrs CMD: error: MESSAGE" and throws the CLI11 runtime error (exit code `code`).
[[noreturn]] inline void fail(const char* cmd, const std::string& message, int code = 1) {
  std::fprintf(stderr, "ahrs %s: error: %s\n", cmd, message.c_str());
  throw CLI::RuntimeError(code);
}

/// Merges defaults < --config file < flags into the final options.
inline io::RunOptions merge_options(const char* cmd, const RunFlags& f) {
  io::RunOptions o;
  std::string error;
  if (!f.config.empty() && !io::load_config_file(f.config, o, error)) fail(cmd, error, 2);
  const io::RunOptions& v = f.v;
  auto take = [&](const char* name, auto& dst, const auto& src) {
    if (f.given(name)) dst = src;
  };
  if (f.given("serial")) {
    o.serial = v.serial;
    o.can.clear();
  }
  if (f.given("can")) {
    o.can = v.can;
    o.serial.clear();
  }
  take("baud", o.baud, v.baud);
  take("can-base-id", o.can_base_id, v.can_base_id);
  if (f.given("wait")) o.wait_for_device = true;
  take("calibration", o.calibration_file, v.calibration_file);
  take("rate", o.rate_hz, v.rate_hz);
  take("still", o.still_s, v.still_s);
  take("still-timeout", o.still_timeout_s, v.still_timeout_s);
  take("status-interval", o.status_interval_s, v.status_interval_s);
  take("filter", o.filter, v.filter);
  if (f.given("frame")) (void)io::parse_nav_frame(f.frame, o.frame);
  take("out", o.out, v.out);
  if (f.given("format")) (void)io::parse_output_format(f.format, o.format);
  take("udp", o.udp, v.udp);
  if (f.given("udp-format")) (void)io::parse_udp_format(f.udp_format, o.udp_format);
  take("record", o.record, v.record);
  if (!o.udp.empty()) {
    sockaddr_in addr{};
    if (!io::parse_udp_target(o.udp, addr, error)) fail(cmd, error, 2);
  }
  return o;
}

/// SIGINT/SIGTERM set this; the session loop then ends cleanly (outputs flushed).
inline volatile std::sig_atomic_t g_stop = 0;
inline void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = [](int) { g_stop = 1; };
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// Runs a session to its end; prints the summary; exit code: 0 ok, 1 input failure.
inline void run_session(const char* cmd, io::Session& s, bool progress) {
  install_stop_handlers();
  const Status st = s.run(&g_stop, progress);
  std::fprintf(stderr, "%s\n", s.summary().c_str());
  if (!st.ok()) fail(cmd, s.error_text());
}

}  // namespace ahrs::app
