// Scenario TOML file, nominal calibration TOML (see docs/simulated-board.md).
#include "sim_config.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string_view>
#include <vector>

#include "ahrs/host/toml_reader.hpp"

namespace ahrs::board {
namespace {

using host::Expected;
using host::Range;
using host::TomlTable;
using sim::TriadErrors;

// In the order of sim::ScenarioKind.
constexpr std::array<std::string_view, 7> kScenarioNames = {
    "still", "turn", "cart", "fast-rotation", "carried-magnet", "tapping", "positions"};
constexpr Range kPositive{0, 1e308, /*lo_open=*/true};
constexpr Range kNonNegative{0, 1e308};

// One sensor's errors: [gyro], [accel], [mag] with the unit-named keys of that sensor.
struct TriadKeys {
  const char* table;
  const char* sensitivity;
  const char* bias;
  const char* noise;
  bool gyro;  ///< also drift_dps_per_s and bias_walk_dps_per_sqrt_s
};
constexpr TriadKeys kGyroKeys{"gyro", "sensitivity_mv_per_dps", "bias_dps", "noise_dps_per_sqrt_hz",
                              true};
constexpr TriadKeys kAccelKeys{"accel", "sensitivity_v_per_g", "bias_g", "noise_g_per_sqrt_hz",
                               false};
constexpr TriadKeys kMagKeys{"mag", "sensitivity_v_per_gauss", "bias_gauss",
                             "noise_gauss_per_sqrt_hz", false};

Expected<void> read_triad(const TomlTable& t, const TriadKeys& k, TriadErrors& e) {
  return t.get(k.sensitivity, e.sensitivity, kPositive)
      .and_then([&] { return t.get("null_v", e.null_v); })
      .and_then([&] { return t.get(k.bias, e.bias); })
      .and_then([&] { return t.get("scale_error", e.scale_error); })
      .and_then([&] { return t.get("misalignment_rad", e.misalignment); })
      .and_then([&] { return t.get(k.noise, e.noise_density, kNonNegative); });
}

Expected<void> read_sensor(const TomlTable& root, const TriadKeys& k, sim::SensorModelConfig& sm,
                           TriadErrors& e) {
  auto t = root.table(k.table);
  if (!t) return t.error();
  if (!*t) return {};
  const TomlTable& st = **t;
  std::vector<std::string_view> known = {k.sensitivity, "null_v",           k.bias,
                                         "scale_error", "misalignment_rad", k.noise};
  if (k.gyro) {
    known.push_back("drift_dps_per_s");
    known.push_back("bias_walk_dps_per_sqrt_s");
  }
  return st.only(known)
      .and_then([&] { return read_triad(st, k, e); })
      .and_then([&]() -> Expected<void> {
        if (!k.gyro) return {};
        return st.get("drift_dps_per_s", sm.gyro_drift_dps_per_s).and_then([&] {
          return st.get("bias_walk_dps_per_sqrt_s", sm.gyro_bias_walk_dps_per_sqrt_s);
        });
      });
}

// Reads table `name` of the root (absent: nothing) with `known` keys and `read(table)`.
template <typename F>
Expected<void> read_table(const TomlTable& root, const char* name,
                          std::initializer_list<std::string_view> known, F&& read) {
  auto t = root.table(name);
  if (!t) return t.error();
  if (!*t) return {};
  return (*t)->only(known).and_then([&] { return read(**t); });
}

Expected<void> read_mounting(const TomlTable& root, sim::SensorModelConfig& sm) {
  return read_table(root, "mounting", {"matrix"}, [&](const TomlTable& t) -> Expected<void> {
    if (!t.has("matrix")) return {};
    sim::Mat3 m{};
    if (auto s = t.get("matrix", m, Range{-1, 1}); !s) return s;
    // A signed permutation: entries -1/0/1, one non-zero per row and per column.
    std::array<int, 3> row_count{}, col_count{};
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t c = 0; c < 3; ++c) {
        const double v = m[r][c];
        if (v != 0 && v != 1 && v != -1) row_count[r] = 99;
        if (v != 0) {
          ++row_count[r];
          ++col_count[c];
        }
      }
    }
    if (row_count != std::array<int, 3>{1, 1, 1} || col_count != std::array<int, 3>{1, 1, 1}) {
      return t.error("matrix", "must be a signed permutation (entries -1/0/1)");
    }
    const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                       m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if (det != 1) return t.error("matrix", "determinant -1: a reflection, not a rotation");
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t c = 0; c < 3; ++c) sm.mounting[r][c] = static_cast<int>(m[r][c]);
    }
    return {};
  });
}

Expected<void> read_top_level(const TomlTable& root, SimOptions& opt) {
  sim::ScenarioConfig& sc = opt.scenario;
  std::size_t kind = static_cast<std::size_t>(sc.kind);
  std::int64_t seed = 0;
  return root.get_choice("scenario", kScenarioNames, kind)
      .and_then([&]() -> Expected<void> {
        sc.kind = static_cast<sim::ScenarioKind>(kind);
        // The scenario's sensor defaults; the file's sensor keys are read after them.
        if (root.has("scenario")) sim::apply_scenario_defaults(sc.kind, opt.sensors);
        if (!root.has("seed")) return {};
        auto s = root.get("seed", seed);
        if (s) {
          sc.seed = static_cast<std::uint64_t>(seed);
          opt.sensors.seed = static_cast<std::uint64_t>(seed) + 1000;
        }
        return s;
      })
      .and_then([&] { return root.get("g_mps2", sc.g_mps2); })
      .and_then([&] { return root.get("heading_deg", sc.heading_deg); });
}

// [fast_rotation], [carried_magnet], [tapping]: the motions of the failure-class scenarios.
Expected<void> read_failure_classes(const TomlTable& root, sim::ScenarioConfig& sc) {
  return read_table(root, "fast_rotation", {"bursts", "peak_dps", "burst_s", "rest_s", "lead_in_s"},
                    [&](const TomlTable& t) {
                      return t.get("bursts", sc.bursts, Range{0, 1e6})
                          .and_then([&] { return t.get("peak_dps", sc.burst_peak_dps); })
                          .and_then([&] { return t.get("burst_s", sc.burst_s, kPositive); })
                          .and_then([&] { return t.get("rest_s", sc.burst_rest_s, kNonNegative); })
                          .and_then([&] { return t.get("lead_in_s", sc.lead_in_s, kNonNegative); });
                    })
      .and_then([&] {
        return read_table(
            root, "carried_magnet",
            {"start_s", "duration_s", "fraction", "lead_in_s", "lead_out_s"},
            [&](const TomlTable& t) {
              return t.get("start_s", sc.magnet_start_s, kNonNegative)
                  .and_then([&] { return t.get("duration_s", sc.magnet_s, kNonNegative); })
                  .and_then([&] { return t.get("fraction", sc.magnet_fraction); })
                  .and_then([&] { return t.get("lead_in_s", sc.lead_in_s, kNonNegative); })
                  .and_then([&] { return t.get("lead_out_s", sc.lead_out_s, kNonNegative); });
            });
      })
      .and_then([&] {
        return read_table(
            root, "tapping", {"period_s", "accel_mps2", "duration_s", "lead_in_s", "lead_out_s"},
            [&](const TomlTable& t) {
              return t.get("period_s", sc.tap_period_s, Range{0.01, 1e308, /*lo_open=*/true})
                  .and_then([&] { return t.get("accel_mps2", sc.tap_mps2); })
                  .and_then([&] { return t.get("duration_s", sc.tapping_s, kNonNegative); })
                  .and_then([&] { return t.get("lead_in_s", sc.lead_in_s, kNonNegative); })
                  .and_then([&] { return t.get("lead_out_s", sc.lead_out_s, kNonNegative); });
            });
      });
}

// [positions]: the guided calibration session the simulated board follows.
Expected<void> read_positions(const TomlTable& root, sim::ScenarioConfig& sc) {
  return read_table(
      root, "positions", {"steps", "hold_s", "move_s", "sweep_s", "lead_in_s", "lead_out_s"},
      [&](const TomlTable& t) {
        std::string steps;
        return t.get("steps", steps)
            .and_then([&]() -> Expected<void> {
              if (!t.has("steps")) return {};
              std::string bad;
              if (sim::parse_poses(steps, sc.poses, bad)) return {};
              return t.error("steps", "\"" + bad +
                                          "\" is not a step (x-down x-up y-down y-up z-down z-up "
                                          "level sweep, separated by spaces)");
            })
            .and_then([&] { return t.get("hold_s", sc.hold_s, kPositive); })
            .and_then([&] { return t.get("move_s", sc.move_s, kPositive); })
            .and_then([&] { return t.get("sweep_s", sc.sweep_s, kPositive); })
            .and_then([&] { return t.get("lead_in_s", sc.lead_in_s, kNonNegative); })
            .and_then([&] { return t.get("lead_out_s", sc.lead_out_s, kNonNegative); });
      });
}

Expected<void> read_motion(const TomlTable& root, sim::ScenarioConfig& sc) {
  return read_table(root, "still", {"duration_s", "roll_deg", "pitch_deg"},
                    [&](const TomlTable& t) {
                      return t.get("duration_s", sc.still_duration_s, kPositive)
                          .and_then([&] { return t.get("roll_deg", sc.still_roll_deg); })
                          .and_then([&] { return t.get("pitch_deg", sc.still_pitch_deg); });
                    })
      .and_then([&] {
        return read_table(
            root, "turn", {"rate_dps", "angle_deg", "lead_in_s", "lead_out_s"},
            [&](const TomlTable& t) {
              return t.get("rate_dps", sc.turn_rate_dps)
                  .and_then([&] { return t.get("angle_deg", sc.turn_angle_deg); })
                  .and_then([&] { return t.get("lead_in_s", sc.lead_in_s, kNonNegative); })
                  .and_then([&] { return t.get("lead_out_s", sc.lead_out_s, kNonNegative); });
            });
      })
      .and_then([&] {
        return read_table(
            root, "cart",
            {"radius_m", "speed_mps", "ramp_s", "lead_in_s", "lead_out_s", "roll_jitter_deg",
             "pitch_jitter_deg"},
            [&](const TomlTable& t) {
              return t.get("radius_m", sc.radius_m, kPositive)
                  .and_then([&] { return t.get("speed_mps", sc.speed_mps, kPositive); })
                  .and_then([&] { return t.get("ramp_s", sc.ramp_s, kNonNegative); })
                  .and_then([&] { return t.get("lead_in_s", sc.lead_in_s, kNonNegative); })
                  .and_then([&] { return t.get("lead_out_s", sc.lead_out_s, kNonNegative); })
                  .and_then([&] { return t.get("roll_jitter_deg", sc.roll_jitter_deg); })
                  .and_then([&] { return t.get("pitch_jitter_deg", sc.pitch_jitter_deg); });
            });
      })
      .and_then([&] { return read_failure_classes(root, sc); })
      .and_then([&] { return read_positions(root, sc); })
      .and_then([&] {
        return read_table(
            root, "field", {"strength_gauss", "dip_deg", "declination_deg"},
            [&](const TomlTable& t) {
              return t.get("strength_gauss", sc.field.strength_gauss)
                  .and_then([&] { return t.get("dip_deg", sc.field.dip_deg); })
                  .and_then([&] { return t.get("declination_deg", sc.field.declination_deg); });
            });
      });
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

}  // namespace

host::Expected<void> load_scenario_file(const std::string& path, SimOptions& opt) {
  auto doc = host::TomlDocument::load(path);
  if (!doc) return doc.error();
  const TomlTable root = doc->root();
  SimOptions o = opt;  // all or nothing
  sim::SensorModelConfig& sm = o.sensors;
  auto s = root.only({"scenario", "seed", "g_mps2", "heading_deg", "still", "turn", "cart",
                      "fast_rotation", "carried_magnet", "tapping", "positions", "field", "gyro",
                      "accel", "mag", "mounting"})
               .and_then([&] { return read_top_level(root, o); })
               .and_then([&] { return read_motion(root, o.scenario); })
               .and_then([&] { return read_sensor(root, kGyroKeys, sm, sm.gyro); })
               .and_then([&] { return read_sensor(root, kAccelKeys, sm, sm.accel); })
               .and_then([&] { return read_sensor(root, kMagKeys, sm, sm.mag); })
               .and_then([&] { return read_mounting(root, sm); });
  if (!s) return s;
  opt = o;
  return {};
}

std::string calibration_toml(const SimOptions& opt) {
  const sim::SensorModel model(opt.sensors, opt.rate_hz, opt.scenario.g_mps2);
  const sim::NominalCalibration n = model.nominal_calibration(opt.scenario.field.strength_gauss);
  auto codes = [](const std::array<std::uint16_t, 3>& c) {
    return "[" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) +
           "]";
  };
  std::ostringstream os;
  os << "# Nominal calibration of the simulated board (ahrs-board-sim --write-calibration).\n"
     << "# Codes a perfect six-position paper calibration of its sensor model finds (bias and\n"
     << "# scale errors included, no noise). Gyro null absent: measure it at start-up.\n"
     << "version = 1\n"
     << "g_mps2 = " << fmt(n.g_mps2) << "\n"
     << "mag_field_gauss = " << fmt(n.mag_field_gauss) << "\n\n"
     << "[accel]\n"
     << "max = " << codes(n.accel_max) << "   # axis pointing down\n"
     << "min = " << codes(n.accel_min) << "   # axis pointing up\n\n"
     << "[mag]\n"
     << "max = " << codes(n.mag_max) << "   # axis pointing against the field (south)\n"
     << "min = " << codes(n.mag_min) << "   # axis pointing along the field (north)\n\n"
     << "[gyro]\n"
     << "sensitivity_mv_per_dps = [" << fmt(n.gyro_sensitivity_mv_per_dps[0]) << ", "
     << fmt(n.gyro_sensitivity_mv_per_dps[1]) << ", " << fmt(n.gyro_sensitivity_mv_per_dps[2])
     << "]\n"
     << "# null = " << codes(n.gyro_null) << "   # initial zero-rate codes (drift not included)\n\n"
     << "[mounting]\n"
     << "matrix = [";
  for (std::size_t r = 0; r < 3; ++r) {
    os << (r ? ", [" : "[");
    for (std::size_t c = 0; c < 3; ++c) os << (c ? ", " : "") << opt.sensors.mounting[r][c];
    os << "]";
  }
  os << "]   # board axes -> body FRD\n";
  return os.str();
}

bool parse_fault(const std::string& text, FaultSpec& out) {
  std::string spec = text;
  FaultSpec f;
  if (const auto at = spec.find('@'); at != std::string::npos) {
    char* end = nullptr;
    f.at_s = std::strtod(spec.c_str() + at + 1, &end);
    if (end == spec.c_str() + at + 1 || *end != '\0' || f.at_s < 0) return false;
    spec.resize(at);
  }
  const auto colon = spec.find(':');
  if (colon == std::string::npos) return false;
  const std::string kind = spec.substr(0, colon);
  char* end = nullptr;
  const long arg = std::strtol(spec.c_str() + colon + 1, &end, 10);
  if (end == spec.c_str() + colon + 1 || *end != '\0') return false;
  using K = FaultSpec::Kind;
  if (kind == "dead" || kind == "saturated") {
    if (arg < 0 || arg > 8) return false;
    f.kind = kind == "dead" ? K::kDead : K::kSaturated;
    f.channel = static_cast<int>(arg);
  } else if (kind == "miso-low" || kind == "miso-high" || kind == "miso-float") {
    if (arg < 0 || arg > 1) return false;
    f.kind = kind == "miso-low" ? K::kMisoStuckLow
                                : (kind == "miso-high" ? K::kMisoStuckHigh : K::kMisoFloating);
    f.chip = static_cast<int>(arg);
  } else {
    return false;
  }
  out = f;
  return true;
}

}  // namespace ahrs::board
