// Sensor model of the simulated board: true body-frame rate, specific force and field -> the
// nine sensor output voltages that the ADS8344 emulator digitises.
//
// The board may be mounted rotated in the vehicle: `mounting` is the signed permutation from board
// axes to body FRD (body = M board, the calibration file's [mounting] matrix); the sensors see
// board = M^T body. Per sensor triple, in board axes:
//   m = (I + M) diag(1 + scale_error) x + bias(t) + noise      (M: misalignment, off-diagonal)
//   gyro:  x = rate in deg/s; bias(t) = bias + drift * t + random walk (the paper's zero drift)
//   accel: x = specific force in g (g = the scenario's g)
//   mag:   x = field in gauss
// The paper's sign convention (its calibration procedure; docs/calibration.md): the per-axis paper
// value v is v = +m for the gyro, v = -m for the accelerometer (axis pointing down -> maximum code)
// and v = -m for the magnetometer (axis pointing north -> minimum code). Then
//   V = null_v + sensitivity * v    (gyro mV/(deg/s), accel V/g, mag V/gauss), clipped by the ADC.
// Defaults fit the 0..5 V range: gyro 12.5 mV/(deg/s) around 2.5 V (+-200 deg/s), accel 1 V/g
// (+-2.5 g), magnetometer 2 V/gauss (+-1.25 gauss). White noise is given as a density; the
// per-sample standard deviation at rate fs is density * sqrt(fs).
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "ahrs/sample.hpp"
#include "ahrs/sim/scenario.hpp"

namespace ahrs::sim {

using Mat3 = std::array<Vec3, 3>;

struct TriadErrors {
  double sensitivity = 1.0;  ///< per unit of the paper value (V/g, V/gauss; gyro: mV/(deg/s))
  double null_v = 2.5;       ///< output at zero input, volts
  Vec3 bias{};               ///< in input units (deg/s, g, gauss)
  Vec3 scale_error{};        ///< fraction (0.01 = +1 %)
  Mat3 misalignment{};       ///< off-diagonal small angles (rad); the diagonal is ignored
  double noise_density = 0;  ///< input units per sqrt(Hz)
};

struct SensorModelConfig {
  TriadErrors gyro{12.5, 2.5, {0.35, -0.25, 0.30}, {0.002, -0.003, 0.002}, {}, 0.02};
  TriadErrors accel{1.0, 2.5, {0.004, -0.003, 0.005}, {0.003, -0.002, 0.004}, {}, 150e-6};
  TriadErrors mag{2.0, 2.5, {0.010, -0.008, 0.006}, {0.004, 0.002, -0.003}, {}, 0.0003};
  Vec3 gyro_drift_dps_per_s{0.002, -0.0015, 0.003};  ///< linear bias drift (zero drift)
  double gyro_bias_walk_dps_per_sqrt_s = 0.003;      ///< bias random walk
  double vref_v = 5.0;
  std::uint64_t seed = 1;
  /// Board axes -> body FRD, entries -1/0/+1, a signed permutation (identity: aligned).
  std::array<std::array<int, 3>, 3> mounting{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

  SensorModelConfig() {
    const double a = 0.002;  // ~0.1 deg axis misalignment
    gyro.misalignment = {{{0, a, -a}, {-a, 0, a}, {a, -a, 0}}};
    accel.misalignment = {{{0, -a, a}, {a, 0, -a}, {-a, a, 0}}};
    mag.misalignment = {{{0, a, a}, {-a, 0, -a}, {a, a, 0}}};
  }
};

/// The sensor errors a scenario needs beyond the defaults (scenario.hpp): fast-rotation a
/// +-2000 deg/s gyro (1.25 mV/(deg/s)) with +0.3 % scale error on z and none on x and y; tapping a
/// +-6 g accelerometer (0.4 V/g). Others unchanged. Applied before a scenario file's keys.
void apply_scenario_defaults(ScenarioKind kind, SensorModelConfig& c);

/// The nominal calibration inputs of the model (schema v1 of the calibration TOML): what a
/// perfect paper calibration (six positions, no noise) of this particular simulated board finds.
struct NominalCalibration {
  double g_mps2 = 9.81;
  double mag_field_gauss = 0.5;
  std::array<std::uint16_t, 3> accel_max{}, accel_min{}, mag_max{}, mag_min{};
  Vec3 gyro_sensitivity_mv_per_dps{};
  std::array<std::uint16_t, 3> gyro_null{};  ///< codes at zero rate with the initial bias
};

class SensorModel {
 public:
  SensorModel(const SensorModelConfig& config, double sample_rate_hz, double g_mps2);

  /// The nine output voltages for `truth` (channel order of ahrs::RawSample). Call once per
  /// sample, in time order: it advances the noise and the bias random walk.
  std::array<double, kChannelCount> volts(const Truth& truth);

  /// The ideal (noise-free, floor) ADC code of a voltage.
  [[nodiscard]] std::uint16_t code(double v) const;

  /// Noise-free voltages for `truth` with the bias at time truth.t_s and no random walk: the
  /// expectation that tests compare codes against.
  [[nodiscard]] std::array<double, kChannelCount> expected_volts(const Truth& truth) const;

  [[nodiscard]] NominalCalibration nominal_calibration(double field_gauss) const;
  [[nodiscard]] const SensorModelConfig& config() const { return cfg_; }
  /// Per-sample noise standard deviation of each channel, volts.
  [[nodiscard]] std::array<double, kChannelCount> noise_sigma_v() const;

 private:
  Vec3 apply(const TriadErrors& e, const Vec3& x, const Vec3& bias) const;
  Vec3 to_board(const Vec3& body) const;

  SensorModelConfig cfg_;
  double rate_hz_;
  double g_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Vec3 walk_{};
};

}  // namespace ahrs::sim
