// Sphere coverage of a magnetometer sweep (coverage.hpp).
#include "ahrs/cal/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace ahrs::cal {

SphereCoverage::SphereCoverage(const Vector3& centre, const Vector3& radius)
    : centre_(centre), radius_(radius) {}

bool SphereCoverage::add(const Vector3& codes) {
  Vector3 u{};
  double r2 = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    u[i] = (codes[i] - centre_[i]) / radius_[i];
    r2 += u[i] * u[i];
  }
  const double r = std::sqrt(r2);
  if (!(r >= 0.5 && r <= 2.0)) {
    ++off_sphere_;
    return false;
  }
  ++on_sphere_;
  const double z = std::clamp(u[2] / r, -1.0, 1.0);
  const auto band = std::min<std::size_t>(
      kCoverageBands - 1, static_cast<std::size_t>((1.0 - z) / 2.0 * kCoverageBands));
  const double lon = std::atan2(u[1], u[0]) + std::numbers::pi;  // 0 .. 2 pi
  const auto sector = std::min<std::size_t>(
      kCoverageSectors - 1,
      static_cast<std::size_t>(lon / (2 * std::numbers::pi) * kCoverageSectors));
  ++count_[band * kCoverageSectors + sector];
  return true;
}

std::size_t SphereCoverage::cells_covered() const {
  return static_cast<std::size_t>(std::count_if(
      count_.begin(), count_.end(), [](std::size_t n) { return n >= kCellMinSamples; }));
}

std::string SphereCoverage::map() const {
  std::string s;
  for (std::size_t b = 0; b < kCoverageBands; ++b) {
    for (std::size_t k = 0; k < kCoverageSectors; ++k) {
      s += count_[b * kCoverageSectors + k] >= kCellMinSamples ? '#' : '.';
    }
    s += '\n';
  }
  return s;
}

void expected_mag_sphere(const CalibrationFile& f, Vector3& centre, Vector3& radius) {
  for (std::size_t i = 0; i < 3; ++i) {
    centre[i] = (static_cast<double>(f.mag_max[i]) + f.mag_min[i]) / 2.0;
    radius[i] = std::max(1.0, (static_cast<double>(f.mag_max[i]) - f.mag_min[i]) / 2.0);
  }
}

host::Expected<SphereCoverage> require_coverage(const std::vector<Vector3>& codes,
                                                const Vector3& centre, const Vector3& radius) {
  SphereCoverage c(centre, radius);
  for (const Vector3& p : codes) c.add(p);
  if (c.fraction() >= kMinCoverage) return c;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "sphere coverage %.0f %% (%zu of %zu cells) is below the %.0f %% required; %zu of "
                "%zu samples lie on the sphere (0.5 to 2 times the radius the [mag] max/min "
                "give): turn the board slowly through all orientations (about two axes at "
                "least, both ways up)",
                100.0 * c.fraction(), c.cells_covered(), kCoverageCells, 100.0 * kMinCoverage,
                c.on_sphere(), codes.size());
  return host::Error{StatusCode::kFailedPrecondition, buf};
}

}  // namespace ahrs::cal
