// Sphere coverage of a magnetometer sweep: how much of the sphere of field directions the
// samples reach, judged independently of the ellipsoid fit.
//
// The sphere is cut into kCoverageCells = 48 cells of equal area: 6 bands of equal height in the
// direction's z component (equal height is equal area on a sphere) times 8 sectors of 45 deg in
// longitude. A sample counts for its cell when it lies "on the sphere": its distance from the
// centre, in units of the expected radius per axis (half the span between the paper's max and
// min codes), is between 0.5 and 2. A cell is covered when kCellMinSamples samples fell in it.
//
// Why the radius test: a still board gives a tight cloud of noise, and an ellipsoid fitted to
// noise maps that cloud onto a sphere whose directions look uniform. Measured against the
// expected radius (known before any fit), such a cloud lies at 1 % of the radius and covers no
// cell. A full turn in one plane covers about one ring of cells (12 to 16 of 48); kMinCoverage
// (one half) asks for the board to be turned about two axes at least, which is what the 9
// parameters of the ellipsoid need to be determined from the data rather than from noise.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/host/expected.hpp"

namespace ahrs::cal {

inline constexpr std::size_t kCoverageBands = 6;
inline constexpr std::size_t kCoverageSectors = 8;
inline constexpr std::size_t kCoverageCells = kCoverageBands * kCoverageSectors;
inline constexpr std::size_t kCellMinSamples = 2;
inline constexpr double kMinCoverage = 0.5;

class SphereCoverage {
 public:
  /// `centre` codes; `radius` codes per axis (all > 0).
  SphereCoverage(const Vector3& centre, const Vector3& radius);

  /// Adds one sample's codes. false when it does not lie on the sphere (not counted).
  bool add(const Vector3& codes);

  [[nodiscard]] std::size_t cells_covered() const;
  [[nodiscard]] double fraction() const {
    return static_cast<double>(cells_covered()) / static_cast<double>(kCoverageCells);
  }
  [[nodiscard]] std::size_t on_sphere() const { return on_sphere_; }
  [[nodiscard]] std::size_t off_sphere() const { return off_sphere_; }
  /// The cells as text: one line per band (top band first), '#' covered, '.' not.
  [[nodiscard]] std::string map() const;

 private:
  Vector3 centre_;
  Vector3 radius_;
  std::array<std::size_t, kCoverageCells> count_{};
  std::size_t on_sphere_ = 0;
  std::size_t off_sphere_ = 0;
};

/// The expected centre and radius of the magnetometer codes from a calibration file's paper
/// max/min: centre (max + min) / 2, radius (max - min) / 2.
void expected_mag_sphere(const CalibrationFile& f, Vector3& centre, Vector3& radius);

/// The coverage of `codes` about `centre` with `radius`, or kFailedPrecondition when it is below
/// kMinCoverage: the message gives the coverage, the threshold, how many samples lay off the
/// sphere, and what to do.
host::Expected<SphereCoverage> require_coverage(const std::vector<Vector3>& codes,
                                                const Vector3& centre, const Vector3& radius);

}  // namespace ahrs::cal
