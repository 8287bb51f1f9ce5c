// `ahrs run`: live attitude from the board over a serial port or SocketCAN.
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "commands.hpp"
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
    auto live = io::live_session_config(o, /*calibration_optional=*/false);
    if (!live) fail(2, live.error());  // no input, no or a bad calibration file
    io::SessionConfig cfg = std::move(*live);
    cfg.duration_s = fl.duration_s;
    cfg.line_buffered = true;
    auto session = open_session(fail, cfg, fl, o);
    std::fprintf(stderr, "ahrs run: reading %s\n", session->source().describe().c_str());
    auto line = std::make_shared<LiveLine>();
    if (live_line) session->set_callback([line](const io::AttitudeRecord& r) { line->show(r); });
    run_session(fail, *session, false);
    if (live_line) std::printf("\n");
  });
}

}  // namespace ahrs::app
