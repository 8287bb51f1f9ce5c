// Calibration fits beyond the paper, on raw ADC codes:
//
//  - six-position accelerometer least squares: the board rests in (at least) the six positions
//    "axis down" and "axis up" for x, y and z; each still position is averaged. The fit solves
//    v_k = T c_k + b in the least-squares sense, v_k the paper value (+g e_i for axis i down,
//    -g e_i for axis i up), c_k the averaged codes. T diagonal (per-axis scale, the paper's
//    model) or full (scale + misalignment + cross-axis).
//  - magnetometer ellipsoid fit (hard and soft iron): codes from a sweep through many
//    orientations lie on an ellipsoid (c - o)^T A (c - o) = 1; the fit (algebraic least squares
//    on normalised codes, then Gauss-Newton on the geometric residual |W (c - o)| - F) gives the
//    centre o (hard iron) and W = F * sqrt(A) (symmetric; soft iron and scale), so that
//    v = W (c - o) has magnitude F = the assumed field.
//
// Both end in the same affine model in the paper's sensor axes, v = T c + b, which
// to_paper_and_correction() splits into the paper's integer max/min codes (diagonal, for the
// board and the fixed-point step) and an AffineCorrection applied after the fixed-point step in
// body FRD (calibration_file.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/host/expected.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::cal {

/// An affine model in the paper's sensor axes: v = matrix * codes + offset (paper sign).
struct AffineModel {
  Matrix3 matrix{};
  Vector3 offset{};
  /// RMS of the fit residual (accel: m/s^2 per component; mag: gauss of |v| - F).
  double rms_residual = 0;
  std::size_t points = 0;
};

// -------------------------------------------------------------------------------------------
// Still positions from a recording.

struct StillSegmentConfig {
  std::size_t window = 50;        ///< samples per window (0.5 s at 100 Hz)
  double max_std_codes = 8.0;     ///< a window is still when every accel axis std is below
  double max_gyro_std_codes = 0;  ///< ... and every gyro axis std (0: gyro not checked)
  std::size_t min_windows = 2;    ///< a still segment needs this many consecutive windows
  double merge_codes = 40.0;      ///< consecutive still windows closer than this merge
};

/// A still segment: mean codes (RawSample order, double), sample range [begin, end).
struct StillSegment {
  std::array<double, kChannelCount> mean{};
  std::size_t begin = 0;
  std::size_t end = 0;
};

/// Splits a recording into still segments (accelerometer std below the bound per window).
std::vector<StillSegment> find_still_segments(const std::vector<RawSample>& samples,
                                              const StillSegmentConfig& config = {});

/// The accelerometer's noise in a recording: the lower quartile over the windows of `window`
/// samples of the largest accel axis std, codes. In a calibration recording most of the time is
/// still, so the quietest quarter of the windows is the sensor's noise, not the handling.
/// 0 for fewer than one window.
double accel_noise_codes(const std::vector<RawSample>& samples, std::size_t window);

/// The still threshold for a noise level: kStillNoiseFactor times the noise, at least `floor`.
inline constexpr double kStillNoiseFactor = 3.0;
double still_threshold_codes(double noise_codes, double floor);

// -------------------------------------------------------------------------------------------
// Accelerometer.

struct AccelPosition {
  Vector3 codes{};    ///< averaged accel codes of one still position
  int axis = -1;      ///< 0..2: the axis along gravity (filled by label_positions)
  bool down = false;  ///< true: that axis points down (the paper's max)
};

/// Labels each position by its dominant axis and direction. Error when a position is not within
/// `max_tilt_deg` of an axis, or when one of the six labels is missing.
host::Expected<std::vector<AccelPosition>> label_positions(const std::vector<Vector3>& codes,
                                                           double max_tilt_deg = 20.0);

/// Least squares v = T c + b over labelled positions (at least one of each of the six).
/// `misalignment` false: T diagonal (2 unknowns per axis); true: T full (4 per axis).
host::Expected<AffineModel> fit_accel_six_position(const std::vector<AccelPosition>& positions,
                                                   double g_mps2, bool misalignment);

// -------------------------------------------------------------------------------------------
// Magnetometer.

struct EllipsoidFitConfig {
  double field_gauss = 0.6;  ///< |v| after calibration
  std::size_t min_points = 50;
  int gauss_newton_iterations = 20;
};

/// Ellipsoid fit of magnetometer codes (a rotation sweep). Errors: too few points, points that
/// do not span an ellipsoid (a flat sweep), a non-positive-definite solution.
host::Expected<AffineModel> fit_mag_ellipsoid(const std::vector<Vector3>& mag_codes,
                                              const EllipsoidFitConfig& config = {});

/// The codes where the model gives zero: -T^-1 b (the ellipsoid's centre, the hard iron).
Vector3 zero_codes(const AffineModel& model);

// -------------------------------------------------------------------------------------------
// Into the calibration file.

/// The paper-format part (integer max/min codes from the diagonal of the model) and the exact
/// remainder as a body-FRD correction, for one sensor. `reference` is g (accel) or the field
/// (mag) used in the file; `sensor` kAccel or kMag; `mounting` the file's mounting matrix.
struct PaperSplit {
  std::array<std::uint16_t, 3> max{};
  std::array<std::uint16_t, 3> min{};
  AffineCorrection correction{};
};
host::Expected<PaperSplit> to_paper_and_correction(
    const AffineModel& model, double reference, Sensor sensor,
    const std::array<std::array<int, 3>, 3>& mounting);

}  // namespace ahrs::cal
