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
  add_live_input_options(cmd, f);
  add_processing_options(cmd, f, /*outputs=*/false);
  f.opt["to"] = cmd->add_option("--to", f.v.record, "Log file to write")->required();
  cmd->footer(
      "Examples:\n"
      "  ahrs record --serial /dev/ttyUSB0 --to flight.log --duration 600\n"
      "  ahrs record --can can0 --to flight.candump\n"
      "Frames are decoded on the way only to report counters in the status line.");
  cmd->callback([flags] {
    RunFlags& fl = *flags;
    io::RunOptions o = merge_options("record", fl);
    o.record = fl.v.record;
    o.out.clear();
    o.udp.clear();
    if (o.serial.empty() && o.can.empty()) {
      fail("record", "no input: give --serial DEV or --can IFACE", 2);
    }
    const bool can = !o.can.empty();
    io::SessionConfig cfg;
    std::string error;
    if (!io::make_session_config(o, can ? io::InputKind::kCan : io::InputKind::kSerial,
                                 can ? o.can : o.serial, /*calibration_optional=*/true, cfg,
                                 error)) {
      fail("record", error);
    }
    // No estimation output while recording: the start-up null is not needed.
    cfg.pipeline.still_timeout_s = 1e-9;
    cfg.duration_s = fl.duration_s;
    auto session = io::Session::open(cfg, error);
    if (!session) fail("record", error);
    std::fprintf(stderr, "ahrs record: %s -> %s\n", session->source().describe().c_str(),
                 o.record.c_str());
    run_session("record", *session, false);
  });
}

}  // namespace ahrs::app
