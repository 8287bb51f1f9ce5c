// Scenarios and the sensor model: the truth is self-consistent (rates integrate to the attitude),
// the paper's sign convention holds, the noise has the configured size, and the nominal
// calibration the simulator writes calibrates its own codes back to the truth.
#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <cmath>
#include <numbers>

#include "ahrs/calibration.hpp"
#include "ahrs/sim/scenario.hpp"
#include "ahrs/sim/sensor_model.hpp"
#include "sim_config.hpp"

namespace ahrs {
namespace {

using sim::Scenario;
using sim::ScenarioConfig;
using sim::ScenarioKind;
using sim::SensorModel;
using sim::SensorModelConfig;
using sim::Truth;

constexpr double kDeg = std::numbers::pi / 180.0;

using Quat = std::array<double, 4>;
using sim::quat_mul;
double angle_between_deg(const Quat& a, const Quat& b) {
  const double d = std::fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
  return 2 * std::acos(std::min(1.0, d)) / kDeg;
}

// Integrates the truth's body rates (exact rotation per step) and compares with its attitude.
double integration_error_deg(const Scenario& s, double dt) {
  Quat q = s.at(0).q;
  double worst = 0;
  for (double t = 0; t < s.duration_s(); t += dt) {
    const Truth a = s.at(t + dt / 2);  // midpoint rate
    const double wx = a.rate_radps[0], wy = a.rate_radps[1], wz = a.rate_radps[2];
    const double w = std::sqrt(wx * wx + wy * wy + wz * wz);
    Quat dq{1, 0, 0, 0};
    if (w > 0) {
      const double h = w * dt / 2, k = std::sin(h) / w;
      dq = {std::cos(h), wx * k, wy * k, wz * k};
    }
    q = quat_mul(q, dq);
    worst = std::max(worst, angle_between_deg(q, s.at(t + dt).q));
  }
  return worst;
}

TEST(Scenario, StillIsLevelWithGravityAndDippingField) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kStill;
  const Scenario s(c);
  const Truth t = s.at(3.0);
  EXPECT_NEAR(t.q[0], 1.0, 1e-12);
  EXPECT_NEAR(t.specific_force_mps2[2], -9.81, 1e-12);
  EXPECT_NEAR(t.specific_force_mps2[0], 0, 1e-12);
  EXPECT_NEAR(t.field_gauss[0], 0.5 * std::cos(60 * kDeg), 1e-12);
  EXPECT_NEAR(t.field_gauss[1], 0, 1e-12);
  EXPECT_NEAR(t.field_gauss[2], 0.5 * std::sin(60 * kDeg), 1e-12);
  for (double w : t.rate_radps) EXPECT_EQ(w, 0);
}

TEST(Scenario, TurnHasConstantBodyRateAndEndsWhereItShould) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kTurn;
  c.turn_rate_dps = 45;
  c.turn_angle_deg = 270;
  c.heading_deg = 10;
  const Scenario s(c);
  EXPECT_NEAR(s.duration_s(), 10 + 6 + 10, 1e-9);
  EXPECT_NEAR(s.at(13).rate_radps[2], 45 * kDeg, 1e-12);
  EXPECT_NEAR(s.at(25).yaw_deg, -80, 1e-9);  // 10 + 270 = 280 -> -80
  EXPECT_LT(integration_error_deg(s, 0.01), 0.05);
}

TEST(Scenario, CartGoesOnceAroundThroughPlusMinus180WithJitter) {
  ScenarioConfig c;  // defaults: the paper's flower bed
  const Scenario s(c);
  EXPECT_GT(s.duration_s(), 60);
  bool near_plus = false, near_minus = false;
  double yaw_travel = 0, prev = s.at(0).yaw_deg;
  double roll_sq = 0, pitch_sq = 0;
  int moving = 0;
  for (double t = 0; t <= s.duration_s(); t += 0.01) {
    const Truth tr = s.at(t);
    near_plus |= tr.yaw_deg > 175;
    near_minus |= tr.yaw_deg < -175;
    double d = tr.yaw_deg - prev;
    if (d > 180) d -= 360;
    if (d < -180) d += 360;
    yaw_travel += d;
    prev = tr.yaw_deg;
    if (t < c.lead_in_s) {
      EXPECT_EQ(tr.roll_deg, 0);
      EXPECT_NEAR(tr.specific_force_mps2[2], -9.81, 1e-12);
    }
    if (t > c.lead_in_s + c.ramp_s && t < s.duration_s() - c.lead_out_s - c.ramp_s) {
      roll_sq += tr.roll_deg * tr.roll_deg;
      pitch_sq += tr.pitch_deg * tr.pitch_deg;
      ++moving;
    }
  }
  EXPECT_TRUE(near_plus && near_minus);
  EXPECT_NEAR(yaw_travel, 360, 1e-6);
  const double roll_rms = std::sqrt(roll_sq / moving), pitch_rms = std::sqrt(pitch_sq / moving);
  EXPECT_GT(roll_rms, 0.6);
  EXPECT_LT(roll_rms, 1.4);
  EXPECT_GT(pitch_rms, 0.6);
  EXPECT_LT(pitch_rms, 1.4);
  EXPECT_LT(integration_error_deg(s, 0.005), 0.05);
}

TEST(Scenario, CartCentripetalAccelerationPointsInward) {
  ScenarioConfig c;
  c.roll_jitter_deg = c.pitch_jitter_deg = 0;
  const Scenario s(c);
  const Truth t = s.at(c.lead_in_s + 20);
  EXPECT_NEAR(t.specific_force_mps2[1], c.speed_mps * c.speed_mps / c.radius_m, 1e-9);
  EXPECT_NEAR(t.specific_force_mps2[0], 0, 1e-9);
}

SensorModelConfig noiseless() {
  SensorModelConfig m;
  m.gyro.noise_density = m.accel.noise_density = m.mag.noise_density = 0;
  m.gyro_bias_walk_dps_per_sqrt_s = 0;
  return m;
}

double norm3(const sim::Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

TEST(Scenario, FastRotationReaches1500DegPerSecondWithRestBreaks) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kFastRotation;
  const Scenario s(c);
  EXPECT_NEAR(s.duration_s(), 10 + 3 * (10 + 30), 1e-9);
  double peak = 0;
  for (double t = 0; t <= s.duration_s(); t += 0.001)
    peak = std::max(peak, norm3(s.at(t).rate_radps));
  EXPECT_NEAR(peak / kDeg, 1500.0, 1.0);
  for (double rest : {5.0, 30.0, 70.0, 110.0}) {  // lead-in and the three rests
    EXPECT_EQ(norm3(s.at(rest).rate_radps), 0.0) << rest;
    EXPECT_NEAR(s.at(rest).specific_force_mps2[0] * s.at(rest).specific_force_mps2[0] +
                    s.at(rest).specific_force_mps2[1] * s.at(rest).specific_force_mps2[1] +
                    s.at(rest).specific_force_mps2[2] * s.at(rest).specific_force_mps2[2],
                9.81 * 9.81, 1e-9);
  }
  EXPECT_LT(integration_error_deg(s, 0.0005), 0.05);
  // Its sensors: a gyro range beyond 1500 deg/s and the 0.3 % scale error on z only.
  SensorModelConfig m;
  sim::apply_scenario_defaults(ScenarioKind::kFastRotation, m);
  EXPECT_GT(2.5 / (m.gyro.sensitivity * 1e-3), 1500.0);  // volts of half range / V per deg/s
  EXPECT_EQ(m.gyro.scale_error, (sim::Vec3{0.0, 0.0, 0.003}));
}

TEST(Scenario, CarriedMagnetChangesNormAndDirectionWhileTurning) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kCarriedMagnet;
  const Scenario s(c);
  const double on = c.lead_in_s + c.magnet_start_s, off = on + c.magnet_s;
  ScenarioConfig clean = c;
  clean.magnet_fraction = 0.0;
  const Scenario earth(clean);
  double max_norm = 0, max_dir_deg = 0;
  for (double t = 0; t <= s.duration_s(); t += 0.01) {
    const sim::Vec3 m = s.at(t).field_gauss, e = earth.at(t).field_gauss;
    if (t < on || t >= off) {
      for (int i = 0; i < 3; ++i) ASSERT_EQ(m[i], e[i]) << t;
      continue;
    }
    max_norm = std::max(max_norm, std::fabs(norm3(m) / norm3(e) - 1.0));
    const double dot = (m[0] * e[0] + m[1] * e[1] + m[2] * e[2]) / (norm3(m) * norm3(e));
    max_dir_deg = std::max(max_dir_deg, std::acos(std::min(1.0, dot)) / kDeg);
  }
  EXPECT_GT(max_norm, 0.25);
  EXPECT_LT(max_norm, 0.36);
  EXPECT_GT(max_dir_deg, 18.0);
  EXPECT_LT(integration_error_deg(s, 0.005), 0.05);
}

TEST(Scenario, TappingHasShortImpulsesInMotionAndRest) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kTapping;
  const Scenario s(c);
  ScenarioConfig untapped = c;
  untapped.tap_mps2 = 0.0;
  const Scenario u(untapped);
  int pulses = 0;
  bool in_pulse = false;
  double dv = 0.0, largest = 0.0;  // velocity the taps give along body y, m/s
  constexpr double kStep = 0.0005;
  for (double t = c.lead_in_s; t <= s.duration_s(); t += kStep) {
    const sim::Vec3 f = s.at(t).specific_force_mps2;
    const bool pulse = std::fabs(norm3(f) - 9.81) > 5.0;
    pulses += pulse && !in_pulse ? 1 : 0;
    in_pulse = pulse;
    dv += (f[1] - u.at(t).specific_force_mps2[1]) * kStep;
    largest = std::max(largest, std::fabs(dv));
  }
  // Each tap is an impulse and its recoil: two pulses, and no velocity left after them (a
  // one-sided impulse would leave 0.127 m/s per tap, 16 m/s over the run).
  const int expected = static_cast<int>((s.duration_s() - c.lead_in_s) / c.tap_period_s);
  EXPECT_NEAR(pulses, 2 * expected, 4);
  EXPECT_NEAR(dv, 0.0, 0.01);
  EXPECT_LT(largest, 0.2);
  SensorModelConfig m;
  sim::apply_scenario_defaults(ScenarioKind::kTapping, m);
  EXPECT_GT(2.5 / m.accel.sensitivity, (9.81 + c.tap_mps2) / 9.81);  // in range, in g
}

TEST(SensorModel, PaperSignConvention) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kStill;
  c.still_pitch_deg = 30;  // nose up
  const Scenario s(c);
  SensorModel m(noiseless(), 100, 9.81);
  const auto v = m.expected_volts(s.at(1));
  // Accelerometer: z (pointing down-ish) high, x (nose up: f_x = +g sin 30) below the null.
  EXPECT_GT(v[2], 2.5 + 0.8);
  EXPECT_NEAR(v[0], 2.5 - 0.5, 0.02);
  // Magnetometer, level heading north: field along +x and +z -> both below the null.
  ScenarioConfig lc;
  lc.kind = ScenarioKind::kStill;
  const auto vl = m.expected_volts(Scenario(lc).at(1));
  EXPECT_NEAR(vl[6], 2.5 - 2.0 * 0.25, 0.03);
  EXPECT_NEAR(vl[8], 2.5 - 2.0 * 0.433, 0.03);
  EXPECT_NEAR(vl[7], 2.5, 0.03);
  // Gyro: a positive yaw rate raises the z code.
  ScenarioConfig tc;
  tc.kind = ScenarioKind::kTurn;
  tc.turn_rate_dps = 100;
  const auto vt = m.expected_volts(Scenario(tc).at(tc.lead_in_s + 1));
  EXPECT_NEAR(vt[5] - 2.5, 0.0125 * (100 * 1.002 + 0.30 + 0.003 * 11), 0.004);
}

TEST(SensorModel, NoiseHasTheConfiguredSize) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kStill;
  const Scenario s(c);
  SensorModelConfig cfg;
  cfg.gyro_bias_walk_dps_per_sqrt_s = 0;
  cfg.gyro_drift_dps_per_s = {0, 0, 0};
  SensorModel m(cfg, 200, 9.81);
  const auto sigma = m.noise_sigma_v();
  const Truth t = s.at(1);
  const auto mean = m.expected_volts(t);
  std::array<double, kChannelCount> sq{};
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const auto v = m.volts(t);
    for (std::size_t ch = 0; ch < kChannelCount; ++ch)
      sq[ch] += (v[ch] - mean[ch]) * (v[ch] - mean[ch]);
  }
  for (std::size_t ch = 0; ch < kChannelCount; ++ch)
    EXPECT_NEAR(std::sqrt(sq[ch] / n), sigma[ch], 0.05 * sigma[ch]) << "channel " << ch;
  EXPECT_NEAR(sigma[3], 0.02 * std::sqrt(200.0) * 0.0125, 1e-12);
}

TEST(SensorModel, GyroZeroDriftGrowsWithTime) {
  ScenarioConfig c;
  c.kind = ScenarioKind::kStill;
  const Scenario s(c);
  SensorModel m(noiseless(), 100, 9.81);
  const double early = m.expected_volts(s.at(0))[3];
  const double late = m.expected_volts(s.at(50))[3];
  EXPECT_NEAR(late - early, 0.0125 * 0.002 * 50, 1e-9);
}

// The calibration TOML the simulator writes, fed through common's fixed-point calibration,
// turns the simulator's own noise-free codes back into the truth.
class NominalCalibration : public ::testing::TestWithParam<std::array<std::array<int, 3>, 3>> {};

TEST_P(NominalCalibration, RecoversTheTruth) {
  board::SimOptions opt;
  opt.sensors = noiseless();
  opt.sensors.mounting = GetParam();
  const toml::table t = toml::parse(board::calibration_toml(opt));
  ASSERT_EQ(t["version"].value<int64_t>(), 1);
  ahrs::CalibrationInput in;
  in.gravity_umps2 = static_cast<std::uint32_t>(std::lround(*t["g_mps2"].value<double>() * 1e6));
  in.field_ugauss =
      static_cast<std::uint32_t>(std::lround(*t["mag_field_gauss"].value<double>() * 1e6));
  for (std::size_t i = 0; i < 3; ++i) {
    in.accel_max[i] = static_cast<std::uint16_t>(*t["accel"]["max"][i].value<int64_t>());
    in.accel_min[i] = static_cast<std::uint16_t>(*t["accel"]["min"][i].value<int64_t>());
    in.mag_max[i] = static_cast<std::uint16_t>(*t["mag"]["max"][i].value<int64_t>());
    in.mag_min[i] = static_cast<std::uint16_t>(*t["mag"]["min"][i].value<int64_t>());
    in.gyro_sensitivity_nv_per_dps[i] = static_cast<std::uint32_t>(
        std::lround(*t["gyro"]["sensitivity_mv_per_dps"][i].value<double>() * 1e6));
    for (std::size_t j = 0; j < 3; ++j)
      in.mounting.matrix[i][j] =
          static_cast<std::int8_t>(*t["mounting"]["matrix"][i][j].value<int64_t>());
  }
  const Result<ahrs::Calibration> calib = ahrs::compute_calibration(in);
  ASSERT_TRUE(calib.ok()) << calib.status().str();

  ScenarioConfig c;
  c.kind = ScenarioKind::kStill;
  c.still_roll_deg = 20;
  c.still_pitch_deg = -15;
  c.heading_deg = 70;
  const Truth truth = Scenario(c).at(1);
  SensorModel m(opt.sensors, 100, 9.81);
  const auto v = m.expected_volts(truth);
  RawSample raw;
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) raw.codes[ch] = m.code(v[ch]);
  const ahrs::PhysicalSample p = ahrs::to_physical(ahrs::calibrate(*calib, raw));
  for (std::size_t i = 0; i < 3; ++i) {
    // Misalignment (0.002 rad) is not in the paper's calibration: allow its size.
    EXPECT_NEAR(p.accel_mps2[i], truth.specific_force_mps2[i], 0.04) << "accel " << i;
    EXPECT_NEAR(p.mag_gauss[i], truth.field_gauss[i], 0.004) << "mag " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Mountings, NominalCalibration,
    ::testing::Values(std::array<std::array<int, 3>, 3>{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
                      // board turned 90 deg about z and flipped: body x = board y, ...
                      std::array<std::array<int, 3>, 3>{{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}},
                      std::array<std::array<int, 3>, 3>{{{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}}}));

TEST(SimConfig, FaultSpecs) {
  board::FaultSpec f;
  ASSERT_TRUE(board::parse_fault("dead:4@2.5", f));
  EXPECT_EQ(f.kind, board::FaultSpec::Kind::kDead);
  EXPECT_EQ(f.channel, 4);
  EXPECT_DOUBLE_EQ(f.at_s, 2.5);
  ASSERT_TRUE(board::parse_fault("miso-float:1", f));
  EXPECT_EQ(f.chip, 1);
  EXPECT_FALSE(board::parse_fault("dead:9", f));
  EXPECT_FALSE(board::parse_fault("miso-high:2", f));
  EXPECT_FALSE(board::parse_fault("melt:1", f));
  EXPECT_FALSE(board::parse_fault("dead:1@x", f));
}

}  // namespace
}  // namespace ahrs

namespace ahrs {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/fw_sm_" + name;
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fputs(text.c_str(), f);
  std::fclose(f);
  return path;
}

TEST(ScenarioFile, OverridesOnlyTheKeysGiven) {
  const std::string path = write_temp("ok.toml", R"(
scenario = "turn"
seed = 42
[turn]
rate_dps = -20
[field]
dip_deg = 45
[gyro]
bias_dps = [1, 2, 3]
noise_dps_per_sqrt_hz = 0
[mounting]
matrix = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]
)");
  board::SimOptions opt;
  const auto loaded = board::load_scenario_file(path, opt);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  EXPECT_EQ(opt.scenario.kind, sim::ScenarioKind::kTurn);
  EXPECT_EQ(opt.scenario.seed, 42u);
  EXPECT_EQ(opt.scenario.turn_rate_dps, -20);
  EXPECT_EQ(opt.scenario.turn_angle_deg, 360);  // untouched default
  EXPECT_EQ(opt.scenario.field.dip_deg, 45);
  EXPECT_EQ(opt.sensors.gyro.bias[2], 3);
  EXPECT_EQ(opt.sensors.gyro.noise_density, 0);
  EXPECT_EQ(opt.sensors.accel.sensitivity, 1.0);
  EXPECT_EQ(opt.sensors.mounting[2][2], -1);
  std::remove(path.c_str());
}

// Loads `text` as the scenario file fw_sm_bad.toml.
host::Expected<void> load_scenario_text(const char* text) {
  const std::string path = write_temp("bad.toml", text);
  board::SimOptions opt;
  auto r = board::load_scenario_file(path, opt);
  std::remove(path.c_str());
  return r;
}

TEST(ScenarioFile, ErrorsNameTheProblem) {
  const struct {
    const char* text;
    const char* needle;
  } cases[] = {
      {"scenario = \"moon\"\n", "moon"},
      {"[cart]\nradius_m = \"big\"\n", "radius_m"},
      {"[gyro]\nbias_dps = [1, 2]\n", "bias_dps"},
      {"[mounting]\nmatrix = [[1, 1, 0], [0, 1, 0], [0, 0, 1]]\n", "signed permutation"},
      {"[mounting]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n", "determinant -1"},
      {"[accel]\nsensitivity_v_per_g = -1\n", "sensitivity"},
      {"this is not toml\n", "fw_sm_bad.toml:1"},
  };
  for (const auto& c : cases) {
    const auto r = load_scenario_text(c.text);
    EXPECT_EQ(r.status(), Status(StatusCode::kInvalidArgument)) << c.text;
    EXPECT_NE(r.message().find(c.needle), std::string::npos) << r.error();
  }
}

// A misspelt key is an error that names it (it was silently ignored before the one TOML reader).
TEST(ScenarioFile, UnknownKeysAreErrors) {
  const std::string top = load_scenario_text("sede = 4\n").message();
  EXPECT_NE(top.find("fw_sm_bad.toml:1: sede: unknown key (known here: "), std::string::npos)
      << top;
  const std::string in_table = load_scenario_text("[turn]\nrate_dps = 5\nspeed = 1\n").message();
  EXPECT_NE(in_table.find("fw_sm_bad.toml:3: turn.speed: unknown key"), std::string::npos)
      << in_table;
  const std::string sensor = load_scenario_text("[gyro]\nbias = [1, 2, 3]\n").message();
  EXPECT_NE(sensor.find("fw_sm_bad.toml:2: gyro.bias: unknown key"), std::string::npos) << sensor;
}

}  // namespace
}  // namespace ahrs
