// `ahrs board info | set | write-calibration | read-calibration | reboot`: the board's command
// channel (docs/protocol.md) from the command line, on --serial DEV [--baud N] or --can IFACE
// [--can-base-id ID].
//
//   ahrs board info --serial /dev/ttyUSB0
//   ahrs board set --serial /dev/ttyUSB0 --rate 200
//   ahrs board write-calibration --serial /dev/ttyUSB0 --calibration cal.toml
//   ahrs board read-calibration --serial /dev/ttyUSB0 --out board.toml
//   ahrs board reboot --serial /dev/ttyUSB0
//
// Exit codes: 0 done; 1 the board did not answer, refused, or read back something else (the
// message says which); 2 usage.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/cal/record_file.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/io/board_client.hpp"
#include "commands.hpp"

namespace ahrs::app {
namespace {

constexpr Failure fail{"board"};

struct LinkOptions {
  std::string serial;
  std::uint32_t baud = 115200;
  std::string can;
  std::uint16_t can_base_id = 0x100;
};

struct SetOptions {
  std::optional<std::uint32_t> rate_hz;
  std::string form;
  std::string uart;
  std::string can;
};

LinkOptions g_link;
SetOptions g_set;
std::string g_cal_in;
std::string g_cal_out;

void add_link_options(CLI::App* c, bool with_can = true) {
  c->add_option("--serial", g_link.serial, "the board's serial port (tty or pty)");
  c->add_option("--baud", g_link.baud, "baud rate")->capture_default_str();
  if (with_can) c->add_option("--can", g_link.can, "SocketCAN interface (e.g. can0)");
  c->add_option("--can-base-id", g_link.can_base_id, "the board's 11-bit CAN base identifier")
      ->check(CLI::Range(0, 0x7F6))
      ->capture_default_str();
}

// `set` has one --can for both meanings of the command line: "on"/"off" is the CAN
// output setting, any other value the interface (`ahrs board set --can can0 --can off`).
std::vector<std::string> g_set_can;
void split_set_can() {
  for (const std::string& v : g_set_can) {
    if (v == "on" || v == "off") {
      g_set.can = v;
    } else {
      g_link.can = v;
    }
  }
}

std::unique_ptr<io::BoardClient> connect() {
  if (g_link.serial.empty() == g_link.can.empty()) {
    fail(2, "give the board's link: --serial DEV or --can IFACE (one of them)");
  }
  auto c = g_link.can.empty() ? io::BoardClient::open_serial(g_link.serial, g_link.baud)
                              : io::BoardClient::open_can(g_link.can, g_link.can_base_id);
  if (!c) fail(1, c.error());
  return std::move(*c);
}

template <typename T>
T must(host::Expected<T> r) {
  if (!r) fail(1, r.error());
  return std::move(*r);
}
void must(host::Expected<void> r) {
  if (!r) fail(1, r.error());
}

void run_info() {
  auto c = connect();
  const io::BoardInfo i = must(c->info());
  const io::BoardSettings s = must(c->status());
  std::printf("firmware %s  build %s  uid %s\n", i.firmware.c_str(), i.build_id.c_str(),
              i.uid.c_str());
  std::printf("calibration record: %s\n", to_string(i.record));
  std::printf("rate %u Hz  form %s  uart output %s  can output %s\n", s.rate_hz,
              s.form == FrameForm::kPaper ? "paper" : "checked", s.uart_output ? "on" : "off",
              s.can_output ? "on" : "off");
  std::printf(
      "commands: accepted %u  malformed %u  oversized %u  out-of-order %u  replayed %u  "
      "refused %u\n",
      s.counters[0], s.counters[1], s.counters[2], s.counters[3], s.counters[4], s.counters[5]);
}

void run_set() {
  split_set_can();
  if (!g_set.rate_hz && g_set.form.empty() && g_set.uart.empty() && g_set.can.empty()) {
    fail(2, "nothing to set: give --rate HZ, --form paper|checked, --uart on|off or --can on|off");
  }
  auto c = connect();
  if (g_set.rate_hz) must(c->set_rate(*g_set.rate_hz));
  if (!g_set.form.empty()) {
    must(c->set_form(g_set.form == "paper" ? FrameForm::kPaper : FrameForm::kChecked));
  }
  if (!g_set.uart.empty()) must(c->set_uart_output(g_set.uart == "on"));
  if (!g_set.can.empty()) must(c->set_can_output(g_set.can == "on"));
  const io::BoardSettings s = must(c->status());
  std::printf("rate %u Hz  form %s  uart output %s  can output %s (until the board resets)\n",
              s.rate_hz, s.form == FrameForm::kPaper ? "paper" : "checked",
              s.uart_output ? "on" : "off", s.can_output ? "on" : "off");
}

void run_write() {
  auto h = cal::HostCalibration::load(g_cal_in);
  if (!h) fail(2, h.error());  // a bad calibration file: a bad argument, as for `run`
  auto c = connect();
  must(c->write_calibration(h->fixed()));
  std::printf(
      "wrote the calibration record of %s to the board and read it back: identical "
      "(CRC-32 0x%08X)%s\n",
      g_cal_in.c_str(), ahrs::make_record(h->fixed()).crc32,
      h->accel_correction() || h->mag_correction()
          ? "; note: the host-only corrections are not part of the board's record"
          : "");
}

void run_read() {
  auto c = connect();
  const Calibration cal = must(c->read_calibration());
  const cal::CalibrationFile f = must(cal::file_from_record(cal));
  if (auto saved = cal::save_calibration_file(g_cal_out, f); !saved) fail(3, saved.error());
  std::printf("wrote %s from the board's record (CRC-32 0x%08X)\n", g_cal_out.c_str(),
              ahrs::make_record(cal).crc32);
}

void run_reboot() {
  auto c = connect();
  must(c->reboot());
  std::printf("the board is rebooting\n");
}

}  // namespace

void add_board_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("board", "Talk to the board: identify, settings, calibration");
  cmd->require_subcommand(1);

  auto* info = cmd->add_subcommand("info", "Firmware, build, UID, record state and settings");
  add_link_options(info);
  info->callback(run_info);

  auto* set = cmd->add_subcommand("set", "Change a setting (lasts until the board resets)");
  add_link_options(set, /*with_can=*/false);
  set->add_option("--rate", g_set.rate_hz, "sample rate, Hz")->check(CLI::Range(10, 1000));
  set->add_option("--form", g_set.form, "UART frame form")
      ->check(CLI::IsMember({"paper", "checked"}));
  set->add_option("--uart", g_set.uart, "sample output on the UART")
      ->check(CLI::IsMember({"on", "off"}));
  set->add_option("--can", g_set_can,
                  "on|off: sample output on CAN; any other value: the SocketCAN interface")
      ->expected(1)
      ->take_all()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  set->callback(run_set);

  auto* w = cmd->add_subcommand("write-calibration",
                                "Write a calibration file into the board's flash, verified");
  add_link_options(w);
  w->add_option("--calibration", g_cal_in, "calibration file (TOML)")->required();
  w->callback(run_write);

  auto* r =
      cmd->add_subcommand("read-calibration", "Read the board's record as a calibration file");
  add_link_options(r);
  r->add_option("--out", g_cal_out, "calibration file to write (TOML)")->required();
  r->callback(run_read);

  auto* b = cmd->add_subcommand("reboot", "Reset the board");
  add_link_options(b);
  b->callback(run_reboot);
}

}  // namespace ahrs::app
