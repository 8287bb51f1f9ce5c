// `ahrs run`: live attitude from the board over a serial port or SocketCAN.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "ahrs/cal/record_file.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/io/board_client.hpp"
#include "ahrs/io/source.hpp"
#include "commands.hpp"
#include "live_page.hpp"
#include "run_options.hpp"

namespace ahrs::app {
namespace {

struct RunState {
  RunFlags flags;
};

// The compact live line for a terminal (10 updates per second at most).
class LiveLine {
 public:
  void show(const io::AttitudeRecord& r) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    std::printf("\r\033[Kt %10.2f  roll %7.2f  pitch %7.2f  yaw %7.2f deg  %s%s", r.t_s,
                r.euler_deg[0], r.euler_deg[1], r.euler_deg[2],
                (r.flags & io::kFlagInitialised) ? "ok" : "init",
                (r.flags & io::kFlagNullNominal) ? " NULL-NOMINAL" : "");
    std::fflush(stdout);
  }

 private:
  std::chrono::steady_clock::time_point last_{};
};

/// Bytes of frames that arrived while the board answered a command, with their arrival times.
struct HeldBytes {
  std::int64_t t_us;
  std::vector<char> bytes;
};

/// No --calibration: the board's own record, read over the command channel. The frames that
/// arrive meanwhile are kept in `held` for the session. Without a record there is no
/// calibration: exit 2, as for a missing or bad calibration file (docs/host.md, exit codes).
void calibration_from_board(const Failure& fail, const io::RunOptions& o, io::SessionConfig& cfg,
                            std::vector<HeldBytes>& held) {
  const bool can = o.serial.empty();
  const std::string& link = can ? o.can : o.serial;
  const std::string choices =
      "give --calibration FILE (or calibration.file in --config), or store a calibration on the "
      "board: ahrs board write-calibration " +
      std::string(can ? "--can " : "--serial ") + link + " --calibration FILE";
  auto client = can ? io::BoardClient::open_can(o.can, cfg.pipeline.can_layout.base_id)
                    : io::BoardClient::open_serial(o.serial, o.session.baud);
  if (!client) {
    fail(2, "no calibration: the board's record cannot be read: " + client.error().message + "; " +
                choices);
  }
  (*client)->set_other_bytes([&held](std::span<const std::byte> b) {
    const auto* p = reinterpret_cast<const char*>(b.data());
    held.push_back({io::realtime_now_us(), std::vector<char>(p, p + b.size())});
  });
  auto record = (*client)->read_calibration();
  if (!record) {
    if (record.error().code == StatusCode::kNotFound) {
      fail(2, "no calibration: the board on " + link + " has no calibration record; " + choices);
    }
    fail(2, "no calibration: " + record.error().message + "; " + choices);
  }
  auto file = cal::file_from_record(*record);
  if (!file) fail(2, file.error());
  auto host = cal::HostCalibration::from_file(*file, "the board's record");
  if (!host) fail(2, host.error());
  cfg.pipeline.calibration = *host;
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08X", ahrs::make_record(*record).crc32);
  cfg.calibration_source = "the board's record on " + link + " (CRC-32 0x" + crc + ")";
  cfg.flush_input = false;  // the frames after the last held byte are waiting on the port
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto state = std::make_shared<RunState>();
  auto* cmd = app.add_subcommand(
      "run",
      "Live attitude from the board: serial or SocketCAN -> decode -> calibrate -> estimate -> "
      "CSV/JSON lines, UDP");
  RunFlags& f = state->flags;
  add_table_flags(cmd, f, io::kRunCommand);
  add_command_flags(cmd, f, /*live=*/true);
  cmd->footer(
      "Examples:\n"
      "  ahrs run --serial /dev/ttyUSB0 --baud 460800 --calibration board.toml\n"
      "  ahrs run --can can0 --calibration board.toml --format jsonl --udp 5005\n"
      "  ahrs run --config /etc/ahrs/ahrs.toml\n"
      "  ahrs run --serial /dev/ttyUSB0   (no --calibration: the board's own record)\n"
      "Flags override the --config file. The output schema is in docs/host.md.");
  cmd->callback([state] {
    constexpr Failure fail{"run"};
    RunFlags& fl = state->flags;
    io::RunOptions o = merge_options(fail, fl);
    // A terminal on stdout and no explicit output choice: a compact updating line instead.
    const bool live_line = o.session.out_path == "-" && !fl.given("--out") &&
                           !fl.given("--format") && fl.config.empty() &&
                           ::isatty(STDOUT_FILENO) == 1;
    if (live_line) o.session.out_path.clear();
    const bool board_calibration = o.calibration_file.empty();
    auto live = io::live_session_config(o, /*calibration_optional=*/board_calibration);
    if (!live) fail(2, live.error());  // no input, a bad calibration file
    io::SessionConfig cfg = std::move(*live);
    std::vector<HeldBytes> held;
    if (board_calibration) calibration_from_board(fail, o, cfg, held);
    cfg.duration_s = fl.duration_s;
    cfg.line_buffered = true;
    auto page = open_live_page(fail, o.http, cfg.calibration_source);  // before the device
    auto session = open_session(fail, cfg, fl, o);
    for (const HeldBytes& h : held) session->inject_bytes(h.t_us, h.bytes);
    std::fprintf(stderr, "ahrs run: reading %s\n", session->source().describe().c_str());
    auto line = std::make_shared<LiveLine>();
    std::function<void(const io::AttitudeRecord&)> show;
    if (live_line) show = [line](const io::AttitudeRecord& r) { line->show(r); };
    if (auto cb = feed_live_page(page, *session, std::move(show))) session->set_callback(cb);
    run_session(fail, *session, false);
    if (live_line) std::printf("\n");
  });
}

}  // namespace ahrs::app
