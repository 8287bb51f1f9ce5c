// The host's output record: one per sample set that went through the estimator.
//
// The same record feeds every output: CSV and JSON lines (output.hpp), UDP datagrams and the C++
// API (session.hpp). Field meanings and the flag bits are the documented output schema
// (docs/host.md).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace ahrs::io {

/// Navigation frame of the output attitude.
enum class NavFrame : std::uint8_t { kNed, kEnu };

/// Which link form a sample came in.
enum class InputForm : std::uint8_t {
  kPaper = 0,    ///< $GPADC paper frame (no counter: timing from the configured rate)
  kChecked = 1,  ///< $GPADC checked frame (counter)
  kCan = 2,      ///< CAN sample set (counter)
};

constexpr std::string_view to_string(InputForm f) {
  switch (f) {
    case InputForm::kPaper:
      return "paper";
    case InputForm::kChecked:
      return "checked";
    case InputForm::kCan:
      return "can";
  }
  return "unknown";
}

/// Bits of AttitudeRecord::flags.
enum AttitudeFlag : std::uint32_t {
  kFlagInitialised = 1u << 0,      ///< the filter has an attitude
  kFlagAtRest = 1u << 1,           ///< rest detected
  kFlagMagDisturbed = 1u << 2,     ///< magnetometer rejected as disturbed
  kFlagAccelRejected = 1u << 3,    ///< accelerometer not used (manoeuvre)
  kFlagGated = 1u << 4,            ///< a measurement failed the innovation gate
  kFlagReinitialised = 1u << 5,    ///< this sample (re)initialised the filter
  kFlagMagUsed = 1u << 6,          ///< the magnetometer corrected heading
  kFlagGap = 1u << 7,              ///< samples were lost right before this one (see `lost`)
  kFlagNullNominal = 1u << 8,      ///< gyro null not measured (no still start-up): nominal 2.5 V
  kFlagRailed = 1u << 9,           ///< an ADC code was at a rail (0 or 65535): sensor out of range
  kFlagSaturated = 1u << 10,       ///< a calibrated value saturated the fixed-point range
  kFlagSampleRejected = 1u << 11,  ///< the filter refused this sample (state unchanged)
};

/// Names of the flag bits, index = bit number (for JSON and docs).
inline constexpr std::array<std::string_view, 12> kFlagNames = {
    "initialised", "at_rest", "mag_disturbed", "accel_rejected", "gated",     "reinitialised",
    "mag_used",    "gap",     "null_nominal",  "railed",         "saturated", "sample_rejected"};

/// Attitude after one sample.
struct AttitudeRecord {
  double t_s = 0.0;           ///< sample time on the board's clock (counter / rate), s since epoch
  double t_host_s = 0.0;      ///< host receive time of the frame (CLOCK_REALTIME), s since epoch
  std::uint64_t counter = 0;  ///< unwrapped board sample counter; paper form: sample index
  std::array<double, 4> q{1, 0, 0, 0};      ///< w, x, y, z: body (FRD) -> nav frame, w >= 0
  std::array<double, 3> euler_deg{};        ///< roll, pitch, yaw (ZYX) of q, deg; yaw (-180, 180]
  std::array<double, 3> gyro_bias_radps{};  ///< estimated gyro bias, body, rad/s
  double attitude_std_deg = 0.0;            ///< sqrt(trace(attitude covariance)), deg
  std::uint32_t lost = 0;   ///< samples lost between the previous record and this one
  std::uint32_t flags = 0;  ///< AttitudeFlag bits
  InputForm form = InputForm::kChecked;
};

}  // namespace ahrs::io
