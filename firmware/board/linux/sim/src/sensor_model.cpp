// Sensor model (see sensor_model.hpp).
#include "ahrs/sim/sensor_model.hpp"

#include <cmath>
#include <numbers>

namespace ahrs::sim {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

}  // namespace

SensorModel::SensorModel(const SensorModelConfig& config, double sample_rate_hz, double g_mps2)
    : cfg_(config), rate_hz_(sample_rate_hz), g_(g_mps2), rng_(config.seed) {}

Vec3 SensorModel::apply(const TriadErrors& e, const Vec3& x, const Vec3& bias) const {
  Vec3 m{};
  for (std::size_t i = 0; i < 3; ++i) {
    double acc = bias[i];
    for (std::size_t j = 0; j < 3; ++j) {
      const double k = (i == j ? 1.0 : e.misalignment[i][j]) * (1.0 + e.scale_error[j]);
      acc += k * x[j];
    }
    m[i] = acc;
  }
  return m;
}

Vec3 SensorModel::to_board(const Vec3& body) const {
  // body = M board  ->  board = M^T body (M is orthogonal).
  Vec3 b{};
  for (std::size_t j = 0; j < 3; ++j) {
    for (std::size_t i = 0; i < 3; ++i) b[j] += cfg_.mounting[i][j] * body[i];
  }
  return b;
}

std::uint16_t SensorModel::code(double v) const {
  if (!(v > 0)) return 0;
  const double c = std::floor(v / cfg_.vref_v * 65536.0);
  return c >= 65535.0 ? 65535 : static_cast<std::uint16_t>(c);
}

std::array<double, kChannelCount> SensorModel::noise_sigma_v() const {
  const double k = std::sqrt(rate_hz_);
  std::array<double, kChannelCount> s{};
  for (std::size_t i = 0; i < 3; ++i) {
    s[i] = cfg_.accel.noise_density * k * cfg_.accel.sensitivity;
    s[3 + i] = cfg_.gyro.noise_density * k * cfg_.gyro.sensitivity / 1000.0;
    s[6 + i] = cfg_.mag.noise_density * k * cfg_.mag.sensitivity;
  }
  return s;
}

std::array<double, kChannelCount> SensorModel::expected_volts(const Truth& truth) const {
  Vec3 gyro_bias{};
  for (std::size_t i = 0; i < 3; ++i) {
    gyro_bias[i] = cfg_.gyro.bias[i] + cfg_.gyro_drift_dps_per_s[i] * truth.t_s;
  }
  Vec3 w_dps{}, f_g{};
  const Vec3 rate_b = to_board(truth.rate_radps);
  const Vec3 force_b = to_board(truth.specific_force_mps2);
  const Vec3 field_b = to_board(truth.field_gauss);
  for (std::size_t i = 0; i < 3; ++i) {
    w_dps[i] = rate_b[i] * kRadToDeg;
    f_g[i] = force_b[i] / g_;
  }
  const Vec3 mg = apply(cfg_.gyro, w_dps, gyro_bias);
  const Vec3 ma = apply(cfg_.accel, f_g, cfg_.accel.bias);
  const Vec3 mm = apply(cfg_.mag, field_b, cfg_.mag.bias);
  std::array<double, kChannelCount> v{};
  for (std::size_t i = 0; i < 3; ++i) {
    v[i] = cfg_.accel.null_v + cfg_.accel.sensitivity * -ma[i];            // paper v = -m
    v[3 + i] = cfg_.gyro.null_v + cfg_.gyro.sensitivity / 1000.0 * mg[i];  // paper v = +m
    v[6 + i] = cfg_.mag.null_v + cfg_.mag.sensitivity * -mm[i];            // paper v = -m
  }
  return v;
}

std::array<double, kChannelCount> SensorModel::volts(const Truth& truth) {
  const double dt = 1.0 / rate_hz_;
  for (double& w : walk_) w += cfg_.gyro_bias_walk_dps_per_sqrt_s * std::sqrt(dt) * normal_(rng_);
  std::array<double, kChannelCount> v = expected_volts(truth);
  const std::array<double, kChannelCount> sigma = noise_sigma_v();
  for (std::size_t i = 0; i < 3; ++i) v[3 + i] += cfg_.gyro.sensitivity / 1000.0 * walk_[i];
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) v[ch] += sigma[ch] * normal_(rng_);
  return v;
}

NominalCalibration SensorModel::nominal_calibration(double field_gauss) const {
  NominalCalibration n;
  n.g_mps2 = g_;
  n.mag_field_gauss = field_gauss;
  for (std::size_t i = 0; i < 3; ++i) {
    const TriadErrors& a = cfg_.accel;
    const double ka = 1.0 + a.scale_error[i];
    // Axis down: input -1 g, paper v = -m = ka - bias (maximum); axis up: v = -ka - bias.
    n.accel_max[i] = code(a.null_v + a.sensitivity * (ka - a.bias[i]));
    n.accel_min[i] = code(a.null_v + a.sensitivity * (-ka - a.bias[i]));
    const TriadErrors& m = cfg_.mag;
    const double km = 1.0 + m.scale_error[i];
    // Axis along the field ("north"): input +B, v = -(km B + bias) (minimum); reversed: maximum.
    n.mag_min[i] = code(m.null_v + m.sensitivity * -(km * field_gauss + m.bias[i]));
    n.mag_max[i] = code(m.null_v + m.sensitivity * -(-km * field_gauss + m.bias[i]));
    n.gyro_sensitivity_mv_per_dps[i] = cfg_.gyro.sensitivity;
    n.gyro_null[i] = code(cfg_.gyro.null_v + cfg_.gyro.sensitivity / 1000.0 * cfg_.gyro.bias[i]);
  }
  return n;
}

void apply_scenario_defaults(ScenarioKind kind, SensorModelConfig& c) {
  if (kind == ScenarioKind::kFastRotation) {
    c.gyro.sensitivity = 1.25;
    c.gyro.scale_error = {0.0, 0.0, 0.003};
  } else if (kind == ScenarioKind::kTapping) {
    c.accel.sensitivity = 0.4;
  }
  // The field and the taps of BROAD's trials, on BROAD's kind of gyro: a MEMS gyro whose bias
  // walks but has no warm-up ramp. With the analog gyros' ramp (0.003 deg/s per s) a field
  // rejected for 60 s costs any filter with a random-walk bias r T^2 / 2 = 5.4 deg by itself.
  if (kind == ScenarioKind::kCarriedMagnet || kind == ScenarioKind::kTapping) {
    c.gyro_drift_dps_per_s = {0.0, 0.0, 0.0};
  }
}

}  // namespace ahrs::sim
