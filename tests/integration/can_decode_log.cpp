// can_decode_log: our CAN decoder (ahrs::CanReassembler and unpack_status from common/)
// over a candump log, printed as JSON lines, for the end-to-end test that compares it with an
// independent decoder (python-can + canmatrix with common/dbc/ahrs.dbc).
//
//   can_decode_log [--base-id 0xNNN] FILE     (FILE in `candump -l` / `candump -L` format; - =
//   stdin)
//
// Output, one line per decoded item:
//   {"set":COUNTER,"codes":[c0,...,c8]}                        a completed sample set
//   {"status":ID,"uptime_s":..,"samples":..,"uart_frames_dropped":..,"spi_faults":..,
//    "firmware_major":..,"firmware_minor":..,"watchdog_resets":..,"sample_rate_hz":..,
//    "calibration_state":..,"clock_fallback":..,"sample_gap":..,"can_state":..,
//    "can_sets_dropped":..,"can_tx_aborted":..,"can_bus_off":..,"can_rx_overruns":..,
//    "uart_rx_bytes":..,"uart_rx_overruns":..}                 after each status frame
//   {"counters":{...}}                                        the reassembler's counters, last
// Exit code 0; 2 for an unreadable file or a malformed line (with its number).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>

#include "ahrs/can_layout.hpp"

namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// Parses "(sec.usec) iface ID#DATA"; false for a malformed line. CAN FD and remote frames are
/// returned with `skip` set.
bool parse_line(std::string_view line, ahrs::CanFrame& f, bool& skip) {
  skip = false;
  const auto sp1 = line.find(' ');
  if (line.empty() || line[0] != '(' || sp1 == std::string_view::npos) return false;
  const auto sp2 = line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos) return false;
  std::string_view frame = line.substr(sp2 + 1);
  while (!frame.empty() && (frame.back() == '\r' || frame.back() == ' ')) frame.remove_suffix(1);
  const auto hash = frame.find('#');
  if (hash == std::string_view::npos || (hash != 3 && hash != 8)) return false;
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < hash; ++i) {
    const int d = hex_digit(frame[i]);
    if (d < 0) return false;
    id = id << 4 | static_cast<std::uint32_t>(d);
  }
  if (hash == 8) id |= ahrs::kCanEffFlag;
  std::string_view data = frame.substr(hash + 1);
  if (!data.empty() && (data[0] == '#' || data[0] == 'R')) {
    skip = true;  // CAN FD or remote frame: not ours
    return true;
  }
  if (data.size() % 2 != 0 || data.size() > 16) return false;
  f = ahrs::CanFrame{};
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t i = 0; i < f.dlc; ++i) {
    const int hi = hex_digit(data[2 * i]);
    const int lo = hex_digit(data[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    f.data[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  ahrs::CanLayout layout;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--base-id" && i + 1 < argc) {
      layout.base_id = static_cast<std::uint16_t>(std::strtoul(argv[++i], nullptr, 0));
    } else if (path.empty()) {
      path = arg;
    } else {
      std::fprintf(stderr, "usage: can_decode_log [--base-id 0xNNN] FILE\n");
      return 2;
    }
  }
  if (path.empty() || !layout.validate().ok()) {
    std::fprintf(stderr, "usage: can_decode_log [--base-id 0xNNN] FILE\n");
    return 2;
  }
  std::ifstream file;
  if (path != "-") {
    file.open(path);
    if (!file) {
      std::fprintf(stderr, "can_decode_log: cannot open %s\n", path.c_str());
      return 2;
    }
  }
  std::istream& in = path == "-" ? std::cin : file;

  ahrs::CanReassembler reassembler(layout);
  ahrs::BoardStatus status;
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    ahrs::CanFrame f;
    bool skip = false;
    if (!parse_line(line, f, skip)) {
      std::fprintf(stderr, "can_decode_log: %s:%ld: malformed line\n", path.c_str(), line_no);
      return 2;
    }
    if (skip) continue;
    if (ahrs::is_status_id(layout, f.id)) {
      if (ahrs::unpack_status(layout, f, status).ok()) {
        std::printf(
            "{\"status\":%u,\"uptime_s\":%u,\"samples\":%u,\"uart_frames_dropped\":%u,"
            "\"spi_faults\":%u,\"firmware_major\":%u,\"firmware_minor\":%u,"
            "\"watchdog_resets\":%u,\"sample_rate_hz\":%u,\"calibration_state\":%u,"
            "\"clock_fallback\":%u,\"sample_gap\":%u,\"can_state\":%u,"
            "\"can_sets_dropped\":%u,\"can_tx_aborted\":%u,\"can_bus_off\":%u,"
            "\"can_rx_overruns\":%u,\"uart_rx_bytes\":%u,\"uart_rx_overruns\":%u}\n",
            f.id, status.uptime_s, status.samples, status.uart_frames_dropped, status.spi_faults,
            status.firmware_version >> 8, status.firmware_version & 0xFFu, status.watchdog_resets,
            status.sample_rate_hz, static_cast<unsigned>(status.calibration_state),
            status.clock_fallback ? 1u : 0u, status.sample_gap ? 1u : 0u,
            static_cast<unsigned>(status.can_state), status.can_sets_dropped,
            unsigned{status.can_tx_aborted}, unsigned{status.can_bus_off},
            unsigned{status.can_rx_overruns}, status.uart_rx_bytes, status.uart_rx_overruns);
      }
      continue;
    }
    if (const auto set = reassembler.push(f)) {
      std::printf("{\"set\":%u,\"codes\":[", set->counter);
      for (std::size_t c = 0; c < ahrs::kChannelCount; ++c) {
        std::printf("%s%u", c == 0 ? "" : ",", set->sample.codes[c]);
      }
      std::printf("]}\n");
    }
  }
  reassembler.flush();
  const auto& k = reassembler.counters();
  std::printf(
      "{\"counters\":{\"frames\":%llu,\"sets_completed\":%llu,\"sets_incomplete\":%llu,"
      "\"sets_conflicting\":%llu,\"duplicate_frames\":%llu,\"late_frames\":%llu,"
      "\"foreign_id\":%llu,\"bad_dlc\":%llu}}\n",
      static_cast<unsigned long long>(k.frames), static_cast<unsigned long long>(k.sets_completed),
      static_cast<unsigned long long>(k.sets_incomplete),
      static_cast<unsigned long long>(k.sets_conflicting),
      static_cast<unsigned long long>(k.duplicate_frames),
      static_cast<unsigned long long>(k.late_frames), static_cast<unsigned long long>(k.foreign_id),
      static_cast<unsigned long long>(k.bad_dlc));
  return 0;
}
