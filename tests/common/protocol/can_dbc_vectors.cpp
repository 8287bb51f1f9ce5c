// Prints CAN frames produced by our encoder, one JSON object per line, each with the frame in
// candump log notation and the signal values it must decode to (named as in common/dbc/ahrs.dbc):
//   {"log":"(0.010000) can0 100#2A009B7C98928C74","expect":{"AccelCounter":42,"AccelX":31899,...}}
// dbc_check.py decodes the frames with canmatrix and compares.
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ahrs/can_layout.hpp"
#include "ahrs/command.hpp"

namespace {

using ahrs::BoardStatus;
using ahrs::CanFrame;

std::string log_line(double t, const CanFrame& f) {
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "(%.6f) can0 %03X#", t, static_cast<unsigned>(f.id));
  for (int i = 0; i < f.dlc; ++i) {
    n += std::snprintf(buf + n, sizeof buf - static_cast<size_t>(n), "%02X",
                       f.data[static_cast<size_t>(i)]);
  }
  return std::string(buf, static_cast<size_t>(n));
}

void emit(double t, const CanFrame& f,
          const std::vector<std::pair<const char*, std::uint64_t>>& kv) {
  std::printf("{\"log\":\"%s\",\"expect\":{", log_line(t, f).c_str());
  for (size_t i = 0; i < kv.size(); ++i) {
    std::printf("%s\"%s\":%llu", i ? "," : "", kv[i].first,
                static_cast<unsigned long long>(kv[i].second));
  }
  std::printf("}}\n");
}

void emit_sample(double t, const ahrs::RawSample& s, std::uint16_t counter) {
  const auto frames = ahrs::pack_sample({}, s, counter);
  const char* names[3][4] = {{"AccelCounter", "AccelX", "AccelY", "AccelZ"},
                             {"GyroCounter", "GyroX", "GyroY", "GyroZ"},
                             {"MagCounter", "MagX", "MagY", "MagZ"}};
  for (size_t f = 0; f < 3; ++f) {
    emit(t, frames[f],
         {{names[f][0], counter},
          {names[f][1], s.codes[3 * f]},
          {names[f][2], s.codes[3 * f + 1]},
          {names[f][3], s.codes[3 * f + 2]}});
  }
}

void emit_status(double t, const BoardStatus& s) {
  const auto frames = ahrs::pack_status({}, s);
  emit(t, frames[0], {{"UptimeS", s.uptime_s}, {"Samples", s.samples}});
  emit(t, frames[1], {{"UartFramesDropped", s.uart_frames_dropped}, {"SpiFaults", s.spi_faults}});
  emit(t, frames[2],
       {{"FirmwareMinor", s.firmware_version & 0xFFu},
        {"FirmwareMajor", s.firmware_version >> 8u},
        {"WatchdogResets", s.watchdog_resets},
        {"SampleRateHz", s.sample_rate_hz},
        {"CalibrationState", static_cast<std::uint64_t>(s.calibration_state)},
        {"ClockFallback", s.clock_fallback ? 1ul : 0ul},
        {"SampleGap", s.sample_gap ? 1ul : 0ul},
        {"CanState", static_cast<std::uint64_t>(s.can_state)}});
  emit(t, frames[3],
       {{"CanSetsDropped", s.can_sets_dropped},
        {"CanTxAborted", s.can_tx_aborted},
        {"CanBusOff", s.can_bus_off},
        {"CanRxOverruns", s.can_rx_overruns}});
  emit(t, frames[4], {{"UartRxBytes", s.uart_rx_bytes}, {"UartRxOverruns", s.uart_rx_overruns}});
}

/// The command channel: a sentence segmented into frames (command.hpp), each full frame with
/// its counter, index and the 7 text bytes as one little-endian number.
void emit_command(double t, std::uint32_t id, const char* sentence, std::uint8_t counter,
                  const char* prefix) {
  std::array<ahrs::CanSegment, ahrs::kMaxCanSegments> seg{};
  const std::size_t n = ahrs::segment_sentence(sentence, counter, seg);
  const std::string index = std::string(prefix) + "FrameIndex";
  const std::string count = std::string(prefix) + "MessageCounter";
  const std::string text = std::string(prefix) + "Text";
  for (std::size_t i = 0; i < n; ++i) {
    if (seg[i].dlc != 8) continue;  // the DBC describes full frames
    CanFrame f;
    f.id = id;
    f.dlc = 8;
    f.data = seg[i].data;
    std::uint64_t v = 0;
    for (int k = 7; k >= 1; --k) v = (v << 8U) | f.data[static_cast<std::size_t>(k)];
    emit(t, f,
         {{index.c_str(), f.data[0] & 0xFU}, {count.c_str(), f.data[0] >> 4U}, {text.c_str(), v}});
  }
}

}  // namespace

int main() {
  // The worked example of can_layout.hpp.
  ahrs::RawSample paper{{0x7C9B, 0x9298, 0x748C, 0x778F, 0x298A, 0x791B, 0x6E48, 0x7F50, 0x9101}};
  emit_sample(0.0, paper, 0x002A);
  // Extremes.
  ahrs::RawSample zero{};
  ahrs::RawSample ones{};
  ones.codes.fill(0xFFFF);
  emit_sample(0.001, zero, 0);
  emit_sample(0.002, ones, 0xFFFF);
  // Random sets, counter across the wrap.
  std::mt19937 rng(2007);
  std::uniform_int_distribution<unsigned> u16(0, 0xFFFF);
  std::uint16_t counter = 0xFFF0;
  for (int i = 0; i < 64; ++i) {
    ahrs::RawSample s;
    for (auto& c : s.codes) {
      c = static_cast<std::uint16_t>(u16(rng));
    }
    emit_sample(0.01 * i, s, counter++);
  }
  // Status frames.
  BoardStatus st;
  st.uptime_s = 3600;
  st.samples = 360000;
  st.firmware_version = ahrs::make_firmware_version(1, 2);
  st.sample_rate_hz = 100;
  st.calibration_state = ahrs::CalibrationState::kValid;
  emit_status(1.0, st);
  BoardStatus mx;
  mx.uptime_s = 0xFFFFFFFFu;
  mx.samples = 0xFFFFFFFFu;
  mx.uart_frames_dropped = 0xFFFFFFFFu;
  mx.spi_faults = 0xFFFFFFFFu;
  mx.firmware_version = 0xFFFF;
  mx.watchdog_resets = 0xFFFF;
  mx.sample_rate_hz = 0xFFFF;
  mx.calibration_state = ahrs::CalibrationState::kBadVersion;
  mx.clock_fallback = true;
  mx.sample_gap = true;
  mx.can_state = ahrs::CanState::kListenOnly;
  mx.can_sets_dropped = 0xFFFFFFFFu;
  mx.can_tx_aborted = 0xFFFF;
  mx.can_bus_off = 0xFF;
  mx.can_rx_overruns = 0xFF;
  mx.uart_rx_bytes = 0xFFFFFFFFu;
  mx.uart_rx_overruns = 0xFFFFFFFFu;
  emit_status(2.0, mx);
  const ahrs::CanLayout layout{};
  emit_command(2.5, layout.command_request_id(), "$GPCMD,2,RATE,250*76\r\n", 1, "CmdReq");
  emit_command(2.6, layout.command_response_id(), "$GPRSP,2,RATE,OK,250*45\r\n", 15, "CmdRsp");
  std::uniform_int_distribution<std::uint32_t> u32;
  for (int i = 0; i < 16; ++i) {
    BoardStatus r;
    r.uptime_s = u32(rng);
    r.samples = u32(rng);
    r.uart_frames_dropped = u32(rng);
    r.spi_faults = u32(rng);
    r.firmware_version = static_cast<std::uint16_t>(u16(rng));
    r.watchdog_resets = static_cast<std::uint16_t>(u16(rng));
    r.sample_rate_hz = static_cast<std::uint16_t>(u16(rng));
    r.calibration_state = static_cast<ahrs::CalibrationState>(u16(rng) % 4);
    r.clock_fallback = (u16(rng) & 1) != 0;
    r.sample_gap = (u16(rng) & 1) != 0;
    r.can_state = static_cast<ahrs::CanState>(u16(rng) % ahrs::kCanStateCount);
    r.can_sets_dropped = u32(rng);
    r.can_tx_aborted = static_cast<std::uint16_t>(u16(rng));
    r.can_bus_off = static_cast<std::uint8_t>(u16(rng));
    r.can_rx_overruns = static_cast<std::uint8_t>(u16(rng));
    r.uart_rx_bytes = u32(rng);
    r.uart_rx_overruns = u32(rng);
    emit_status(3.0 + i, r);
  }
  return 0;
}
