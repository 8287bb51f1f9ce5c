// `ahrs record`: raw frames from the board to a log, as received, with host receive times.
#include <cstdio>

#include "commands.hpp"
#include "run_options.hpp"

namespace ahrs::app {

void add_record_command(CLI::App& app) {
  auto flags = std::make_shared<RunFlags>();
  auto* cmd = app.add_subcommand(
      "record",
      "Record the board's raw frames with host receive times: serial -> raw log, CAN -> candump "
      "-l log (replay with `ahrs replay`, or `canplayer`)");
  RunFlags& f = *flags;
  add_table_flags(cmd, f, io::kRecordCommand);
  add_command_flags(cmd, f, /*live=*/true);
  f.opt["--to"] = cmd->add_option("--to", f.v.session.record_path, "Log file to write")->required();
  cmd->footer(
      "Examples:\n"
      "  ahrs record --serial /dev/ttyUSB0 --to flight.log --duration 600\n"
      "  ahrs record --can can0 --to flight.candump\n"
      "Frames are decoded on the way only to report counters in the status line.");
  cmd->callback([flags] {
    constexpr Failure fail{"record"};
    RunFlags& fl = *flags;
    io::RunOptions o = merge_options(fail, fl);
    o.session.record_path = fl.v.session.record_path;
    o.session.out_path.clear();
    o.session.udp_target.clear();
    auto live = io::live_session_config(o, /*calibration_optional=*/true);
    if (!live) fail(2, live.error());  // no input, no or a bad calibration file
    io::SessionConfig cfg = std::move(*live);
    // No estimation while recording: no start-up null (and none of its messages).
    cfg.pipeline.startup_null = false;
    cfg.duration_s = fl.duration_s;
    cfg.record_flag = "--to";
    auto session = open_session(fail, cfg, fl, o);
    std::fprintf(stderr, "ahrs record: %s -> %s\n", session->source().describe().c_str(),
                 o.session.record_path.c_str());
    run_session(fail, *session, false);
  });
}

}  // namespace ahrs::app
