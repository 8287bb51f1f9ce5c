// The parameters of est::FilterConfig described for configuration files and tools: the name a
// file gives each field, the member, the valid range, the unit and a help line. The default is
// the member's value in a default FilterConfig (types.hpp), so it is written once.
//
// The host's option table (ahrs/io/options.hpp) reads every entry generically: all of them are
// settable from the configuration file ([filter.params], declination_deg in [filter]).
//
// Adding a field to FilterConfig: add its entry here. The static checks below fail the build
// while a field has no entry (the aggregate's field count), and when two entries share a key or a
// member.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>
#include <utility>

#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// One FilterConfig field: exactly one of `number` and `flag` is set.
struct FilterParam {
  std::string_view key;                    ///< its name in files
  double FilterConfig::*number = nullptr;  ///< a number field, or
  bool FilterConfig::*flag = nullptr;      ///< a boolean field
  double lo = 0.0;                         ///< valid range of the file's value (numbers)
  double hi = 0.0;
  std::string_view unit = {};  ///< the file's unit ("" for booleans and ratios)
  double scale = 1.0;          ///< member = file value * scale (degrees in the file, rad inside)
  std::string_view help = {};  ///< one line; which filters read it
};

inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// clang-format off
inline constexpr std::array kFilterParams = {
    // ---- all filters
    FilterParam{.key = "declination_deg", .number = &FilterConfig::declination_rad, .lo = -180, .hi = 180, .unit = "deg", .scale = kDegToRad,
                .help = "magnetic declination, east positive (true = magnetic + declination)"},
    FilterParam{.key = "max_gap_s", .number = &FilterConfig::max_gap_s, .lo = 0, .hi = 3600, .unit = "s",
                .help = "a gap longer than this re-initialises from accel/mag"},
    FilterParam{.key = "gravity_mps2", .number = &FilterConfig::gravity_mps2, .lo = 1, .hi = 20, .unit = "m/s^2",
                .help = "magnitude of gravity"},
    FilterParam{.key = "gyro_noise_radps_rthz", .number = &FilterConfig::gyro_noise_radps_rthz, .lo = 0, .hi = 10, .unit = "rad/s/sqrt(Hz)",
                .help = "gyro white-noise density"},
    // ---- paper
    FilterParam{.key = "paper_roll_pitch_std_rad", .number = &FilterConfig::paper_roll_pitch_std_rad, .lo = 1e-9, .hi = 10, .unit = "rad",
                .help = "paper: std dev of the accelerometer's roll and pitch"},
    FilterParam{.key = "paper_yaw_std_rad", .number = &FilterConfig::paper_yaw_std_rad, .lo = 1e-9, .hi = 10, .unit = "rad",
                .help = "paper: std dev of the magnetometer's yaw"},
    FilterParam{.key = "paper_singular_cos", .number = &FilterConfig::paper_singular_cos, .lo = 0, .hi = 1,
                .help = "paper: |cos(pitch)| below this drops the roll and yaw rows"},
    // ---- mekf
    FilterParam{.key = "gyro_scale_noise", .number = &FilterConfig::gyro_scale_noise, .lo = 0, .hi = 1, .unit = "1/sqrt(s)",
                .help = "mekf: rate-proportional gyro error the scale state leaves (misalignment), as process noise (relative)"},
    FilterParam{.key = "gyro_scale_init_std", .number = &FilterConfig::gyro_scale_init_std, .lo = 0, .hi = 0.5,
                .help = "mekf: initial uncertainty of the gyro scale correction (1 sigma, relative)"},
    FilterParam{.key = "gyro_scale_rw_rthz", .number = &FilterConfig::gyro_scale_rw_rthz, .lo = 0, .hi = 1, .unit = "1/sqrt(s)",
                .help = "mekf: random walk of the gyro scale correction"},
    FilterParam{.key = "gyro_bias_rw_radps2_rthz", .number = &FilterConfig::gyro_bias_rw_radps2_rthz, .lo = 0, .hi = 1, .unit = "rad/s^2/sqrt(Hz)",
                .help = "mekf: gyro bias random walk"},
    FilterParam{.key = "gyro_bias_init_std_radps", .number = &FilterConfig::gyro_bias_init_std_radps, .lo = 0, .hi = 10, .unit = "rad/s",
                .help = "mekf: initial gyro bias uncertainty (1 sigma)"},
    FilterParam{.key = "accel_std_mps2", .number = &FilterConfig::accel_std_mps2, .lo = 1e-9, .hi = 100, .unit = "m/s^2",
                .help = "mekf: noise of the low-passed NED specific force per update"},
    FilterParam{.key = "accel_lp_tau_s", .number = &FilterConfig::accel_lp_tau_s, .lo = 0, .hi = 3600, .unit = "s",
                .help = "mekf: time constant of the NED-frame accelerometer low-pass"},
    FilterParam{.key = "mag_heading_std_rad", .number = &FilterConfig::mag_heading_std_rad, .lo = 1e-9, .hi = 10, .unit = "rad",
                .help = "mekf: heading noise of the magnetometer per update in motion"},
    FilterParam{.key = "mag_heading_rest_std_rad", .number = &FilterConfig::mag_heading_rest_std_rad, .lo = 1e-9, .hi = 10, .unit = "rad",
                .help = "mekf: heading noise of the magnetometer per update at rest"},
    FilterParam{.key = "smooth_mag_heading_std_rad", .number = &FilterConfig::smooth_mag_heading_std_rad, .lo = 1e-9, .hi = 100, .unit = "rad",
                .help = "mekf-smooth: mag_heading_std_rad of the offline smoother's backward pass"},
    FilterParam{.key = "smooth_mag_heading_rest_std_rad", .number = &FilterConfig::smooth_mag_heading_rest_std_rad, .lo = 1e-9, .hi = 100, .unit = "rad",
                .help = "mekf-smooth: mag_heading_rest_std_rad of the offline smoother's backward pass"},
    FilterParam{.key = "smooth_gyro_scale_noise", .number = &FilterConfig::smooth_gyro_scale_noise, .lo = 0, .hi = 1, .unit = "1/sqrt(s)",
                .help = "mekf-smooth: gyro_scale_noise of the offline smoother's backward pass"},
    FilterParam{.key = "mag_delay_tau_s", .number = &FilterConfig::mag_delay_tau_s, .lo = 1e-3, .hi = 1e6, .unit = "s",
                .help = "mekf: memory of the magnetometer-delay fit"},
    FilterParam{.key = "accel_reject_mps2", .number = &FilterConfig::accel_reject_mps2, .lo = 0, .hi = 100, .unit = "m/s^2",
                .help = "mekf: | |f| - g | above this: accelerometer not used"},
    FilterParam{.key = "gate_sigma", .number = &FilterConfig::gate_sigma, .lo = 0, .hi = 1000, .unit = "sigma",
                .help = "mekf: Mahalanobis innovation gate"},
    FilterParam{.key = "mag_norm_tol", .number = &FilterConfig::mag_norm_tol, .lo = 0, .hi = 10,
                .help = "mekf: relative field-norm deviation tolerated"},
    FilterParam{.key = "mag_dip_tol_rad", .number = &FilterConfig::mag_dip_tol_rad, .lo = 0, .hi = 3.2, .unit = "rad",
                .help = "mekf: field dip deviation tolerated"},
    FilterParam{.key = "gyro_delay_s", .number = &FilterConfig::gyro_delay_s, .lo = -0.1, .hi = 0.1, .unit = "s",
                .help = "mekf: the gyro lags the motion by this; the attitude output is predicted over it"},
    FilterParam{.key = "mag_heading_tol_rad", .number = &FilterConfig::mag_heading_tol_rad, .lo = 0, .hi = 3.2, .unit = "rad",
                .help = "mekf: field azimuth deviation from the heading tolerated, plus 3 sigma (0: off)"},
    FilterParam{.key = "mag_reject_timeout_s", .number = &FilterConfig::mag_reject_timeout_s, .lo = 0, .hi = 1e6, .unit = "s",
                .help = "mekf: after this long disturbed, the field is used anyway (4 x the variance)"},
    FilterParam{.key = "mag_new_turn_rad", .number = &FilterConfig::mag_new_turn_rad, .lo = 0, .hi = 1000, .unit = "rad",
                .help = "mekf: a new field must stay consistent through this much rotation to be accepted"},
    FilterParam{.key = "mag_min_clean_s", .number = &FilterConfig::mag_min_clean_s, .lo = 0, .hi = 3600, .unit = "s",
                .help = "mekf: after a disturbance the field must match the reference this long"},
    FilterParam{.key = "mag_ref_tau_s", .number = &FilterConfig::mag_ref_tau_s, .lo = 0, .hi = 1e6, .unit = "s",
                .help = "mekf: time constant of the reference field's (norm, dip) tracking"},
    FilterParam{.key = "update_period_s", .number = &FilterConfig::update_period_s, .lo = 0, .hi = 10, .unit = "s",
                .help = "mekf: measurement update period (0: every sample)"},
    FilterParam{.key = "rest_gyro_th_radps", .number = &FilterConfig::rest_gyro_th_radps, .lo = 0, .hi = 10, .unit = "rad/s",
                .help = "mekf: rest when the gyro stays within this of its low-pass"},
    FilterParam{.key = "rest_rate_th_radps", .number = &FilterConfig::rest_rate_th_radps, .lo = 0, .hi = 10, .unit = "rad/s",
                .help = "mekf: rest when the low-passed rate stays within this"},
    FilterParam{.key = "mag_init_time_s", .number = &FilterConfig::mag_init_time_s, .lo = 0, .hi = 1e6, .unit = "s",
                .help = "mekf: after (re)initialisation every field is accepted this long"},
    FilterParam{.key = "rest_accel_th_mps2", .number = &FilterConfig::rest_accel_th_mps2, .lo = 0, .hi = 100, .unit = "m/s^2",
                .help = "mekf: rest when the accelerometer stays within this of its low-pass"},
    FilterParam{.key = "rest_min_time_s", .number = &FilterConfig::rest_min_time_s, .lo = 0, .hi = 3600, .unit = "s",
                .help = "mekf: rest declared after the conditions hold this long"},
    FilterParam{.key = "rest_bias_reopen_std_radps", .number = &FilterConfig::rest_bias_reopen_std_radps, .lo = 0, .hi = 10, .unit = "rad/s",
                .help = "mekf: bias uncertainty added at the onset of each rest"},
    FilterParam{.key = "rest_bias_std_radps", .number = &FilterConfig::rest_bias_std_radps, .lo = 1e-9, .hi = 10, .unit = "rad/s",
                .help = "mekf: noise of the \"rate is zero\" bias measurement at rest"},
    FilterParam{.key = "mag_enabled", .flag = &FilterConfig::mag_enabled,
                .help = "false: 6-axis operation even when a magnetometer is given"},
    FilterParam{.key = "bias_estimation", .flag = &FilterConfig::bias_estimation,
                .help = "mekf: false freezes the gyro bias state at zero"},
    FilterParam{.key = "rest_detection", .flag = &FilterConfig::rest_detection,
                .help = "mekf: rest detection (bias at rest, noise measurement)"},
    FilterParam{.key = "gyro_noise_learning", .flag = &FilterConfig::gyro_noise_learning,
                .help = "mekf: measure the gyro white noise at rest (gyro_noise_radps_rthz until then)"},
    FilterParam{.key = "mag_delay_learning", .flag = &FilterConfig::mag_delay_learning,
                .help = "mekf: learn the magnetometer's delay behind the gyro in motion"},
    FilterParam{.key = "gyro_scale_estimation", .flag = &FilterConfig::gyro_scale_estimation,
                .help = "mekf: learn a scale correction per gyro axis (a state of the filter)"},
    FilterParam{.key = "smooth_gyro_scale_estimation", .flag = &FilterConfig::smooth_gyro_scale_estimation,
                .help = "mekf-smooth: gyro_scale_estimation of the offline smoother's backward pass"},
};
// clang-format on

namespace detail {

/// Converts to any field type; only used unevaluated, to count an aggregate's fields.
struct AnyField {
  template <typename T>
  constexpr operator T() const;  // NOLINT(google-explicit-constructor)
};

template <typename T, std::size_t... I>
constexpr bool brace_constructible(std::index_sequence<I...> /*unused*/) {
  return requires { T{(static_cast<void>(I), AnyField{})...}; };
}

/// The number of fields of the aggregate T (fields of scalar type: no brace elision).
template <typename T, std::size_t N = 0>
constexpr std::size_t field_count() {
  if constexpr (brace_constructible<T>(std::make_index_sequence<N + 1>{})) {
    return field_count<T, N + 1>();
  } else {
    return N;
  }
}

constexpr bool params_well_formed() {
  for (std::size_t i = 0; i < kFilterParams.size(); ++i) {
    const FilterParam& a = kFilterParams[i];
    if (a.key.empty() || (a.number == nullptr) == (a.flag == nullptr)) return false;
    for (std::size_t j = i + 1; j < kFilterParams.size(); ++j) {
      const FilterParam& b = kFilterParams[j];
      if (a.key == b.key) return false;
      if (a.number != nullptr && a.number == b.number) return false;
      if (a.flag != nullptr && a.flag == b.flag) return false;
    }
  }
  return true;
}

/// Every number's default (FilterConfig{}) lies in its range.
constexpr bool defaults_in_range() {
  const FilterConfig defaults{};
  for (const FilterParam& p : kFilterParams) {
    if (p.number == nullptr) continue;
    const double v = defaults.*(p.number) / p.scale;
    if (!(v >= p.lo && v <= p.hi)) return false;
  }
  return true;
}

}  // namespace detail

static_assert(detail::field_count<FilterConfig>() == kFilterParams.size(),
              "every FilterConfig field needs its entry in kFilterParams (filter_params.hpp)");
static_assert(detail::params_well_formed(),
              "kFilterParams: one member per entry, keys and members unique");
static_assert(detail::defaults_in_range(), "kFilterParams: a default lies outside its range");

}  // namespace ahrs::est
