// ahrs-board-sim: the sensor-board firmware running on Linux against the emulated ADS8344 pair
// and a sensor model (docs/simulated-board.md). Flags as in the team conventions:
//   --scenario still|turn|cart|fast-rotation|carried-magnet|tapping  --scenario-file FILE
//   --rate HZ  --form checked|paper
//   --baud N  --out pty|stdout|FILE|TTY  --can IFACE  --can-base-id 0xNNN  --duration S
//   --fast  --seed N  --truth FILE  --write-calibration FILE
// plus --flash FILE, --cal-in-flash, --fault FAULT, --no-status, --pty-hold, --link PATH.
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "ahrs/can_layout.hpp"
#include "board_sim.hpp"
#include "sim_config.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int /*sig*/) { g_stop = 1; }

void print_report(const ahrs::board::SimReport& r) {
  const ahrs::fw::AppCounters& c = r.app;
  std::fprintf(stderr,
               "ahrs-board-sim: stopped (%s) after %.3f s simulated, %.3f s wall\n"
               "  ticks %llu  samples %u  sample_overruns %u  spi_faults %u  railed %u\n"
               "  uart: frames_sent %u  frames_dropped %u  write_errors %u  "
               "bytes %llu accepted, %llu sent, %llu lost on the line\n"
               "  can: frames_sent %u  sets_dropped %u  rx_commands %u  rx_foreign %u\n"
               "  status_sent %u  status_dropped %u  watchdog_kicks %u  watchdog_expiries %u\n"
               "  calibration %s  spi_bytes %llu  reboots %u\n"
               "  commands: accepted %u  malformed %u  oversized %u  out_of_order %u  "
               "replayed %u  refused %u  replies_dropped %u\n",
               r.stop_reason.c_str(), r.sim_time_s, r.wall_time_s,
               static_cast<unsigned long long>(r.ticks), c.samples, c.sample_overruns, c.spi_faults,
               c.railed_samples, c.uart_frames_sent, c.uart_frames_dropped, c.uart_write_errors,
               static_cast<unsigned long long>(r.uart_bytes_accepted),
               static_cast<unsigned long long>(r.uart_bytes_sent),
               static_cast<unsigned long long>(r.uart_bytes_lost), c.can_frames_sent,
               c.can_sets_dropped, c.can_rx_commands, c.can_rx_foreign, c.status_sent,
               c.status_dropped, c.watchdog_kicks, r.watchdog_expiries,
               ahrs::to_string(r.calibration), static_cast<unsigned long long>(r.spi_bytes),
               r.reboots, c.commands.accepted, c.commands.malformed, c.commands.oversized,
               c.commands.out_of_order, c.commands.replayed, c.commands.refused,
               c.commands.replies_dropped);
}

}  // namespace

// CLI11_PARSE handles parse errors; what else could escape (std::bad_alloc while building the
// option table) should terminate the program.
// NOLINTNEXTLINE(bugprone-exception-escape)
int main(int argc, char** argv) {
  using ahrs::board::SimOptions;
  SimOptions opt;
  CLI::App cli{"Simulated AHRS sensor board: the firmware on Linux with an emulated ADC"};
  std::string scenario = "cart", scenario_file, form = "checked", base_id = "0x100", write_cal,
              fault;
  std::optional<std::uint64_t> seed;
  double duration = -1;
  bool no_status = false;
  cli.add_option("--scenario", scenario,
                 "still | turn | cart (the paper's flower bed) | fast-rotation | carried-magnet | "
                 "tapping")
      ->check(
          CLI::IsMember({"still", "turn", "cart", "fast-rotation", "carried-magnet", "tapping"}));
  cli.add_option("--scenario-file", scenario_file, "TOML overriding scenario and sensor errors")
      ->check(CLI::ExistingFile);
  cli.add_option("--rate", opt.rate_hz, "sample rate, Hz")->check(CLI::Range(1, 1000));
  cli.add_option("--form", form, "UART frame form")->check(CLI::IsMember({"checked", "paper"}));
  cli.add_option("--baud", opt.baud, "UART line rate (bytes/s = baud/10); 0 = unlimited");
  cli.add_option("--out", opt.out, "pty | stdout | FILE | TTY");
  cli.add_option("--can", opt.can_iface, "SocketCAN interface (e.g. vcan0)");
  cli.add_option("--can-base-id", base_id, "11-bit base identifier");
  cli.add_option("--duration", duration, "seconds (default: scenario length; 0 = forever)")
      ->check(CLI::NonNegativeNumber);
  cli.add_flag("--fast", opt.fast, "run as fast as possible instead of real time");
  cli.add_option("--seed", seed, "seed of the scenario jitter and the sensor noise");
  cli.add_option("--truth", opt.truth_path, "CSV of the true attitude per sample");
  cli.add_option("--write-calibration", write_cal,
                 "write the nominal calibration TOML, then exit unless outputs are given");
  cli.add_option("--flash", opt.flash_path, "file backing the calibration flash page");
  cli.add_flag("--cal-in-flash", opt.calibration_in_flash,
               "program the nominal calibration record into flash at start");
  cli.add_option("--fault", fault,
                 "inject an ADC fault: dead:CH | saturated:CH | miso-low:CHIP | miso-high:CHIP "
                 "| miso-float:CHIP, optionally @SECONDS");
  cli.add_flag("--no-status", no_status, "no $GPSTS status sentences on the UART");
  cli.add_flag("--pty-hold", opt.pty_hold,
               "keep the pty open across peers (do not exit when the reader closes it)");
  cli.add_option("--link", opt.pty_link,
                 "with --out pty: a stable symlink to the pty (removed at exit), for hosts that "
                 "should follow a restarted board");
  CLI11_PARSE(cli, argc, argv);
  if (std::getenv("AHRS_CHECK_ARGS") != nullptr) {  // parse and check only (the docs test)
    std::fprintf(stderr, "ahrs-board-sim: arguments checked (AHRS_CHECK_ARGS), nothing run\n");
    return 0;
  }

  ahrs::sim::parse_scenario_kind(scenario.c_str(), opt.scenario.kind);
  ahrs::sim::apply_scenario_defaults(opt.scenario.kind, opt.sensors);
  if (!scenario_file.empty()) {
    if (auto s = ahrs::board::load_scenario_file(scenario_file, opt); !s) {
      std::fprintf(stderr, "ahrs-board-sim: %s\n", s.message().c_str());
      return 2;
    }
    // An explicit --scenario wins over the file.
    if (cli.count("--scenario") != 0) {
      ahrs::sim::parse_scenario_kind(scenario.c_str(), opt.scenario.kind);
    }
  }
  if (seed) {
    opt.scenario.seed = *seed;
    opt.sensors.seed = *seed + 1000;
  }
  opt.form = form == "paper" ? ahrs::fw::UartForm::kPaper : ahrs::fw::UartForm::kChecked;
  opt.status_on_uart = !no_status;
  {
    char* end = nullptr;
    const unsigned long id = std::strtoul(base_id.c_str(), &end, 0);
    if (end == base_id.c_str() || *end != '\0' || id + ahrs::kIdCount - 1 > 0x7FF) {
      std::fprintf(stderr, "ahrs-board-sim: --can-base-id %s: need 0..0x7F6\n", base_id.c_str());
      return 2;
    }
    opt.can_base_id = static_cast<std::uint16_t>(id);
  }
  if (duration >= 0) opt.duration_s = duration;
  if (!fault.empty() && !ahrs::board::parse_fault(fault, opt.fault)) {
    std::fprintf(stderr, "ahrs-board-sim: --fault %s: bad fault spec\n", fault.c_str());
    return 2;
  }

  if (!write_cal.empty()) {
    std::ofstream f(write_cal);
    f << ahrs::board::calibration_toml(opt);
    if (!f.good()) {
      std::fprintf(stderr, "ahrs-board-sim: cannot write %s\n", write_cal.c_str());
      return 1;
    }
    std::fprintf(stderr, "ahrs-board-sim: wrote calibration %s\n", write_cal.c_str());
    if (cli.count("--out") == 0 && cli.count("--can") == 0) return 0;
  }
  if (cli.count("--out") == 0 && opt.can_iface.empty()) opt.out = "pty";

  std::signal(SIGPIPE, SIG_IGN);
  struct sigaction sa {};
  sa.sa_handler = on_signal;  // no SA_RESTART: sleeps return early with EINTR
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  ahrs::board::BoardSim sim(opt);
  if (auto s = sim.setup(); !s) {
    std::fprintf(stderr, "ahrs-board-sim: %s\n", s.message().c_str());
    return 1;
  }
  const double run_s = opt.duration_s.value_or(sim.scenario().duration_s());
  std::fprintf(stderr, "ahrs-board-sim: scenario %s, %u Hz, %s%s\n",
               ahrs::sim::to_string(opt.scenario.kind), opt.rate_hz,
               run_s > 0 ? (std::to_string(run_s) + " s").c_str() : "until stopped",
               opt.fast ? ", fast" : ", real time");
  const ahrs::board::SimReport rep = sim.run(g_stop);
  print_report(rep);
  return 0;
}
