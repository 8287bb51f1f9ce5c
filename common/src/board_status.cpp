// The $GPSTS status sentence (grammar in board_status.hpp).
#include "ahrs/board_status.hpp"

#include <array>
#include <limits>

#include "ahrs/checksum.hpp"

namespace ahrs {
namespace {

// Appends the decimal digits of v at p; returns the new end.
char* put_dec(char* p, std::uint32_t v) {
  char tmp[10];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  while (n > 0) {
    *p++ = tmp[--n];
  }
  return p;
}

// Parses an unsigned decimal in [begin, end) that must not exceed `max`.
std::optional<std::uint32_t> parse_dec(const char* begin, const char* end, std::uint32_t max) {
  if (begin == end || end - begin > 10) {
    return std::nullopt;
  }
  std::uint64_t v = 0;
  for (const char* p = begin; p != end; ++p) {
    if (*p < '0' || *p > '9') {
      return std::nullopt;
    }
    v = v * 10 + static_cast<std::uint64_t>(*p - '0');
  }
  if (v > max) {
    return std::nullopt;
  }
  return static_cast<std::uint32_t>(v);
}

constexpr std::size_t kStatusFields = 17;
constexpr std::size_t kVersionField = 4;
constexpr std::uint32_t k32 = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint32_t k16 = std::numeric_limits<std::uint16_t>::max();
constexpr std::uint32_t k8 = std::numeric_limits<std::uint8_t>::max();

/// The numeric fields in sentence order (the version, field 4, is "major.minor"), each with its
/// largest value; single-digit fields (max < 10) must be exactly one digit.
constexpr std::array<std::uint32_t, kStatusFields> kFieldMax{
    k32, k32, k32, k32, 0,   k16, k16, kCalibrationStateCount - 1, 1, 1, kCanStateCount - 1,
    k32, k16, k8,  k8,  k32, k32};

std::array<std::uint32_t, kStatusFields> fields_of(const BoardStatus& s) {
  return {s.uptime_s,
          s.samples,
          s.uart_frames_dropped,
          s.spi_faults,
          0,  // version, written separately
          s.watchdog_resets,
          s.sample_rate_hz,
          static_cast<std::uint32_t>(s.calibration_state),
          s.clock_fallback ? 1U : 0U,
          s.sample_gap ? 1U : 0U,
          static_cast<std::uint32_t>(s.can_state),
          s.can_sets_dropped,
          s.can_tx_aborted,
          s.can_bus_off,
          s.can_rx_overruns,
          s.uart_rx_bytes,
          s.uart_rx_overruns};
}

BoardStatus status_of(const std::array<std::uint32_t, kStatusFields>& v, std::uint16_t version) {
  BoardStatus s;
  s.uptime_s = v[0];
  s.samples = v[1];
  s.uart_frames_dropped = v[2];
  s.spi_faults = v[3];
  s.firmware_version = version;
  s.watchdog_resets = static_cast<std::uint16_t>(v[5]);
  s.sample_rate_hz = static_cast<std::uint16_t>(v[6]);
  s.calibration_state = static_cast<CalibrationState>(v[7]);
  s.clock_fallback = v[8] != 0;
  s.sample_gap = v[9] != 0;
  s.can_state = static_cast<CanState>(v[10]);
  s.can_sets_dropped = v[11];
  s.can_tx_aborted = static_cast<std::uint16_t>(v[12]);
  s.can_bus_off = static_cast<std::uint8_t>(v[13]);
  s.can_rx_overruns = static_cast<std::uint8_t>(v[14]);
  s.uart_rx_bytes = v[15];
  s.uart_rx_overruns = v[16];
  return s;
}

}  // namespace

std::size_t encode_status(const BoardStatus& s, std::span<char> out) {
  char tmp[kMaxStatusLength];
  char* const begin = tmp;
  char* p = begin;
  for (char c : {'$', 'G', 'P', 'S', 'T', 'S'}) {
    *p++ = c;
  }
  const auto values = fields_of(s);
  for (std::size_t i = 0; i < kStatusFields; ++i) {
    *p++ = ',';
    if (i == kVersionField) {
      p = put_dec(p, s.firmware_version >> 8);
      *p++ = '.';
      p = put_dec(p, s.firmware_version & 0xFFu);
    } else {
      p = put_dec(p, values[i]);
    }
  }
  const std::uint8_t sum =
      nmea_checksum(std::span<const char>(begin + 1, static_cast<std::size_t>(p - begin - 1)));
  *p++ = '*';
  *p++ = hex_digit(sum >> 4);
  *p++ = hex_digit(sum);
  *p++ = '\r';
  *p++ = '\n';
  const auto n = static_cast<std::size_t>(p - begin);
  if (out.size() < n) {
    return 0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = tmp[i];
  }
  return n;
}

std::optional<BoardStatus> parse_status_fields(std::span<const char> fields) {
  // Split at ','.
  std::array<const char*, kStatusFields + 1> start{};
  std::size_t count = 0;
  const char* const begin = fields.data();
  const char* const end = begin + fields.size();
  start[count++] = begin;
  for (const char* p = begin; p != end; ++p) {
    if (*p == ',') {
      if (count == kStatusFields) {
        return std::nullopt;
      }
      start[count++] = p + 1;
    }
  }
  if (count != kStatusFields) {
    return std::nullopt;
  }
  auto field_end = [&](std::size_t i) { return i + 1 < kStatusFields ? start[i + 1] - 1 : end; };

  std::array<std::uint32_t, kStatusFields> values{};
  for (std::size_t i = 0; i < kStatusFields; ++i) {
    if (i == kVersionField) {
      continue;
    }
    const auto v = parse_dec(start[i], field_end(i), kFieldMax[i]);
    // A field whose range is one digit must be exactly one digit (no "01").
    if (!v || (kFieldMax[i] < 10 && field_end(i) - start[i] != 1)) {
      return std::nullopt;
    }
    values[i] = *v;
  }
  // The version "major.minor".
  const char* dot = start[kVersionField];
  while (dot != field_end(kVersionField) && *dot != '.') {
    ++dot;
  }
  if (dot == field_end(kVersionField)) {
    return std::nullopt;
  }
  const auto major = parse_dec(start[kVersionField], dot, 255);
  const auto minor = parse_dec(dot + 1, field_end(kVersionField), 255);
  if (!major || !minor) {
    return std::nullopt;
  }
  return status_of(values, make_firmware_version(static_cast<std::uint8_t>(*major),
                                                 static_cast<std::uint8_t>(*minor)));
}

}  // namespace ahrs
