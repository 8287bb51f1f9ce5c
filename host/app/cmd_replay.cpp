// `ahrs replay`: a recorded raw log or candump log through the live pipeline.
#include <unistd.h>

#include <cstdio>

#include "commands.hpp"
#include "live_page.hpp"
#include "run_options.hpp"

namespace ahrs::app {
namespace {
struct ReplayState {
  RunFlags flags;
  std::string file;
  bool realtime = false;
  double speed = 1.0;
  std::string interface;
  std::string format;
  bool no_progress = false;
};
}  // namespace

void add_replay_command(CLI::App& app) {
  auto state = std::make_shared<ReplayState>();
  auto* cmd = app.add_subcommand(
      "replay",
      "Replay a recorded log (ahrs raw log, candump -l log, or plain bytes) through the same "
      "pipeline as `ahrs run`, as fast as possible or in real time");
  cmd->add_option("FILE", state->file, "Log file (.gz accepted)")
      ->required()
      ->check(CLI::ExistingFile);
  RunFlags& f = state->flags;
  add_table_flags(cmd, f, io::kReplayCommand);
  add_command_flags(cmd, f, /*live=*/false);
  auto* realtime =
      cmd->add_flag("--realtime", state->realtime, "Pace by the recorded receive times");
  cmd->add_option("--speed", state->speed, "With --realtime: time scale (2 = twice as fast)")
      ->check(finite_range(0.001, 1000.0))
      ->needs(realtime);  // without --realtime it would be ignored: refused instead
  cmd->add_option("--input-format", state->format,
                  "The log's format, when detecting it from its first lines is not wanted: raw, "
                  "candump or plain")
      ->check(CLI::IsMember({"raw", "candump", "plain"}));
  cmd->add_option("--interface", state->interface,
                  "candump logs: only frames of this interface (default: all)");
  cmd->add_flag("--no-progress", state->no_progress, "No progress bar even on a terminal");
  cmd->footer(
      "Examples:\n"
      "  ahrs replay flight.log --calibration board.toml --out flight.csv\n"
      "  ahrs replay capture.candump --calibration board.toml --filter paper --format jsonl\n"
      "The output is byte-identical for the same log and options.");
  cmd->callback([state] {
    constexpr Failure fail{"replay"};
    RunFlags& fl = state->flags;
    io::RunOptions o = merge_options(fail, fl);
    o.session.record_path.clear();
    auto replay = io::make_session_config(o, io::InputKind::kLog, state->file, false);
    if (!replay) fail(2, replay.error());  // no or a bad calibration file
    io::SessionConfig cfg = std::move(*replay);
    cfg.log.realtime = state->realtime;
    cfg.log.speed = state->speed;
    cfg.log.candump_interface = state->interface;
    cfg.log.format = state->format;
    cfg.line_buffered = state->realtime;
    if (!o.http.empty() && !state->realtime) {
      fail(2, "--http needs --realtime (a replay as fast as possible would be over at once)");
    }
    auto page = open_live_page(fail, o.http, cfg.calibration_source);
    auto session = open_session(fail, cfg, fl, o);
    if (auto cb = feed_live_page(page, *session, nullptr)) session->set_callback(cb);
    const bool progress = !state->no_progress && ::isatty(STDERR_FILENO) == 1;
    run_session(fail, *session, progress);  // no frames at all: an error, the output dropped
  });
}

}  // namespace ahrs::app
