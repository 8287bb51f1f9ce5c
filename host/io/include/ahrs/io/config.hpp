// The host's configuration file (TOML) and the options of `ahrs run|record|replay`.
//
// Every key is optional; command-line flags override the file. Unknown keys, wrong types and
// bad values are errors that name the key and the line, e.g.
//   "ahrs.toml:12: output.format: expected \"csv\" or \"jsonl\", got \"xml\""
//
//   [input]
//   serial = "/dev/ttyUSB0"        # serial device (exclusive with can)
//   baud = 115200                  # 9600 .. 4000000 (the board: 115200, 230400, 460800, 921600)
//   can = "can0"                   # SocketCAN interface (exclusive with serial)
//   can_base_id = 0x100            # first of our ten 11-bit IDs
//   rate_hz = 100.0                # board sample rate until the board reports its own
//   adopt_board_rate = true        # use the rate from the board's status message
//   wait_for_device = false        # start even when the device is not there yet
//
//   [calibration]
//   file = "calibration.toml"      # relative paths are relative to this file's folder
//   still_s = 2.0                  # start-up still period for the gyro null (no gyro.null)
//   still_timeout_s = 10.0         # then run with the nominal null, flagged (<= 0: wait)
//   still_max_p2p_codes = 500      # stillness bounds per gyro axis (codes, codes^2)
//   still_max_variance_codes2 = 4000
//
//   [filter]
//   name = "mekf"                  # mekf | paper | gyro
//   frame = "ned"                  # ned | enu
//   declination_deg = 0.0          # magnetic declination, east positive
//   [filter.params]                # any est::FilterConfig field by name, e.g.
//   accel_std_mps2 = 0.5
//   mag_enabled = true
//
//   [output]
//   file = "-"                     # "-" stdout, a path, or "" for none
//   format = "csv"                 # csv | jsonl
//   udp = "127.0.0.1:5005"         # "" for none; "PORT" alone means 127.0.0.1
//   udp_format = "binary"          # binary | jsonl
//   status_interval_s = 5.0        # status line on stderr (0: off)
//
//   [record]
//   file = ""                      # raw log (serial) / candump log (CAN) alongside `ahrs run`
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "ahrs/est/types.hpp"
#include "ahrs/io/attitude.hpp"
#include "ahrs/io/output.hpp"

namespace ahrs::io {

/// Everything `ahrs run|record|replay` can be told, with the defaults.
struct RunOptions {
  // [input]
  std::string serial;
  std::uint32_t baud = 115200;
  std::string can;
  std::uint16_t can_base_id = 0x100;
  double rate_hz = 100.0;
  bool adopt_board_rate = true;
  bool wait_for_device = false;
  // [calibration]
  std::string calibration_file;
  double still_s = 2.0;
  double still_timeout_s = 10.0;
  std::uint16_t still_max_p2p_codes = 500;
  std::uint32_t still_max_variance_codes2 = 4000;
  // [filter]
  std::string filter = "mekf";
  NavFrame frame = NavFrame::kNed;
  est::FilterConfig filter_config{};
  // [output]
  std::string out = "-";
  OutputFormat format = OutputFormat::kCsv;
  std::string udp;
  UdpFormat udp_format = UdpFormat::kBinary;
  double status_interval_s = 5.0;
  // [record]
  std::string record;
};

/// Applies the TOML `text` onto `opts`. `source_name` prefixes errors; `base_dir` resolves
/// relative paths (calibration.file). false with the message in `error`.
bool apply_config_text(std::string_view text, std::string_view source_name,
                       const std::string& base_dir, RunOptions& opts, std::string& error);

/// Reads `path` and applies it (relative paths inside resolve against its folder).
bool load_config_file(const std::string& path, RunOptions& opts, std::string& error);

/// Parsers shared with the command line. false for an unknown word.
bool parse_nav_frame(std::string_view s, NavFrame& out);
bool parse_output_format(std::string_view s, OutputFormat& out);
bool parse_udp_format(std::string_view s, UdpFormat& out);

}  // namespace ahrs::io

#include "ahrs/io/session.hpp"

namespace ahrs::io {

/// Builds a session configuration from options: input `kind` with `device`, the calibration
/// file loaded (required unless `calibration_optional`, e.g. for `ahrs record`). false with a
/// message in `error`.
bool make_session_config(const RunOptions& opts, InputKind kind, const std::string& device,
                         bool calibration_optional, SessionConfig& out, std::string& error);

}  // namespace ahrs::io
