// One stream event as JSON (live_server.hpp). The page reads these fields by name.
#include <cstdio>

#include "ahrs/web/live_server.hpp"

namespace ahrs::web {
namespace {

void append_string(std::string& out, std::string_view text) {
  out += '"';
  for (const char ch : text) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04x", u);
      out += esc;
    } else {
      out += ch;
    }
  }
  out += '"';
}

}  // namespace

std::string event_json(const io::AttitudeRecord& r, const LiveContext& context,
                       std::string_view calibration_source, double rate_hz,
                       std::uint64_t lost_total, std::uint64_t web_dropped) {
  constexpr double kDegPerRad = 57.29577951308232;
  char head[512];
  std::snprintf(head, sizeof head,
                "{\"t_s\":%.6f,\"roll_deg\":%.4f,\"pitch_deg\":%.4f,\"yaw_deg\":%.4f,"
                "\"q\":[%.9f,%.9f,%.9f,%.9f],\"flags\":%u,\"bias_dps\":[%.5f,%.5f,%.5f],"
                "\"std_deg\":%.4f,\"rate_hz\":%.1f,\"lost\":%llu,\"web_dropped\":%llu,",
                r.t_s, r.euler_deg[0], r.euler_deg[1], r.euler_deg[2], r.q[0], r.q[1], r.q[2],
                r.q[3], r.flags, r.gyro_bias_radps[0] * kDegPerRad,
                r.gyro_bias_radps[1] * kDegPerRad, r.gyro_bias_radps[2] * kDegPerRad,
                r.attitude_std_deg, rate_hz, static_cast<unsigned long long>(lost_total),
                static_cast<unsigned long long>(web_dropped));
  std::string out = head;
  out += "\"link\":";
  append_string(out, context.link);
  out += ",\"status\":";
  append_string(out, context.status_line);
  out += ",\"cal\":";
  append_string(out, calibration_source);
  out += '}';
  return out;
}

}  // namespace ahrs::web
