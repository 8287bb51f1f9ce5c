// The calibration file (TOML), schema v1, and the host calibration built from it.
//
//   version = 1                  # required, must be 1
//   g_mps2 = 9.81                # optional (default 9.81), eq. (3); 0 < g < 2048, 1e-6 steps
//   mag_field_gauss = 0.6        # optional (default 0.6), the paper's assumed field
//   [accel]                      # required
//   max = [cx, cy, cz]           # integer ADC codes 0..65535, axis pointing down (eq. 2, 3)
//   min = [cx, cy, cz]           # axis pointing up; max > min per axis
//   [mag]                        # required
//   max = [cx, cy, cz]           # axis pointing south
//   min = [cx, cy, cz]           # axis pointing north
//   [gyro]                       # required
//   sensitivity_mv_per_dps = [sx, sy, sz]   # > 0, <= 4294.967295, 1e-6 steps
//   null = [cx, cy, cz]          # optional: codes 0..65535, may be fractional (a mean);
//                                # absent = measured at start-up (GyroNullEstimator)
//   [mounting]                   # optional (default identity)
//   matrix = [[1,0,0],[0,1,0],[0,0,1]]   # board axes -> body FRD, a signed permutation
//
// Optional v1 extensions (written by `ahrs calibrate accel|mag`, ignored by the board):
//   [accel.correction]           # host-only refinement after the fixed-point step
//   matrix = [[..],[..],[..]]    # 3x3, dimensionless
//   offset = [ox, oy, oz]        # m/s^2 (accel) / gauss (mag)
//   [mag.correction]             # the same for the magnetometer (soft and hard iron)
//   matrix = ...
//   offset = ...
// The correction acts on the body-FRD output of the fixed-point step, in double:
//   x_corrected = matrix * x_fixed + offset
// It carries what the paper's diagonal model and the integer max/min codes cannot hold: the
// misalignment (accelerometer), the soft-iron matrix (magnetometer) and the sub-code residual of
// rounding the fitted null and span to integer codes.
//
// Unknown keys, wrong types and out-of-range values are errors that name the file, the line and
// the key (ahrs/host/toml_reader.hpp), e.g.
//   "calibration.toml:6: accel.max[2]: value 70000 out of range: expected 0 <= value <= 65535"
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "ahrs/calibration.hpp"
#include "ahrs/host/expected.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::cal {

using Matrix3 = std::array<std::array<double, 3>, 3>;
using Vector3 = std::array<double, 3>;

inline constexpr Matrix3 kIdentity3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

/// x' = matrix * x + offset, body FRD, in the sensor's output units.
struct AffineCorrection {
  Matrix3 matrix = kIdentity3;
  Vector3 offset{};

  [[nodiscard]] Vector3 apply(const Vector3& x) const;
  friend bool operator==(const AffineCorrection&, const AffineCorrection&) = default;
};

/// The file's contents, in the file's units.
struct CalibrationFile {
  int version = 1;
  double g_mps2 = 9.81;
  double mag_field_gauss = 0.6;
  std::array<std::uint16_t, 3> accel_max{};
  std::array<std::uint16_t, 3> accel_min{};
  std::array<std::uint16_t, 3> mag_max{};
  std::array<std::uint16_t, 3> mag_min{};
  Vector3 gyro_sensitivity_mv_per_dps{};
  std::optional<Vector3> gyro_null_codes{};
  std::array<std::array<int, 3>, 3> mounting{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::optional<AffineCorrection> accel_correction{};
  std::optional<AffineCorrection> mag_correction{};

  friend bool operator==(const CalibrationFile&, const CalibrationFile&) = default;
};

/// Parses schema v1 text. `source_name` prefixes every error message.
host::Expected<CalibrationFile> parse_calibration_toml(
    std::string_view text, std::string_view source_name = "calibration.toml");
/// Reads and parses a file (errors name the path).
host::Expected<CalibrationFile> load_calibration_file(const std::filesystem::path& path);

/// Schema v1 text with comments; parse_calibration_toml(to_toml(f)) == f (doubles round-trip).
std::string to_toml(const CalibrationFile& file);
/// Writes to_toml(file) to `path` (via a temporary file and rename).
host::Expected<void> save_calibration_file(const std::filesystem::path& path,
                                           const CalibrationFile& file);

/// The file's values in the fixed-point inputs' integer units (g and field in micro units,
/// sensitivity in nV/(deg/s), gyro null in Q16.15), with range checks naming the key.
host::Expected<CalibrationInput> to_input(const CalibrationFile& file,
                                          std::string_view source_name = "calibration.toml");

/// What the host applies to every raw sample: the fixed-point step of common/ (identical to the
/// board's) and then, in double, the optional corrections.
class HostCalibration {
 public:
  /// Validates and converts a file (errors as to_input(), plus the fixed-point rejections).
  static host::Expected<HostCalibration> from_file(
      const CalibrationFile& file, std::string_view source_name = "calibration.toml");
  /// Loads a file and converts it.
  static host::Expected<HostCalibration> load(const std::filesystem::path& path);

  /// The fixed-point calibration (the board's record holds exactly this).
  [[nodiscard]] const Calibration& fixed() const { return fixed_; }
  /// True when the gyro nulls still have to be measured at start-up.
  [[nodiscard]] bool needs_gyro_null() const { return !fixed_.gyro_null_valid; }
  /// Installs a start-up gyro null (GyroNullEstimator::null_q15()).
  Status set_gyro_null(const std::array<std::int32_t, 3>& null_q15);

  /// Fixed-point step, then the corrections. `fixed_out`, when given, receives the fixed-point
  /// sample with its flags (saturated, railed, nominal gyro null).
  PhysicalSample apply(const RawSample& raw, CalibratedSample* fixed_out = nullptr) const;

  [[nodiscard]] const std::optional<AffineCorrection>& accel_correction() const {
    return accel_correction_;
  }
  [[nodiscard]] const std::optional<AffineCorrection>& mag_correction() const {
    return mag_correction_;
  }

 private:
  Calibration fixed_{};
  std::optional<AffineCorrection> accel_correction_{};
  std::optional<AffineCorrection> mag_correction_{};
};

}  // namespace ahrs::cal
