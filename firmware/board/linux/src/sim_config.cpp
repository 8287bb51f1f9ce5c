// Scenario TOML file, nominal calibration TOML (see docs/simulated-board.md).
#include "sim_config.hpp"

#include <toml++/toml.h>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace ahrs::board {
namespace {

using sim::TriadErrors;
using sim::Vec3;

bool get_double(const toml::table& t, const char* key, double& out, std::string& err) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  if (auto v = n->value<double>()) {
    if (!std::isfinite(*v)) {
      err = std::string("key '") + key + "' is not finite";
      return false;
    }
    out = *v;
    return true;
  }
  err = std::string("key '") + key + "' must be a number";
  return false;
}

bool get_vec3(const toml::table& t, const char* key, Vec3& out, std::string& err) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  const toml::array* a = n->as_array();
  if (a == nullptr || a->size() != 3) {
    err = std::string("key '") + key + "' must be an array of 3 numbers";
    return false;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const toml::node* e = a->get(i);
    const std::optional<double> v = e != nullptr ? e->value<double>() : std::nullopt;
    if (!v || !std::isfinite(*v)) {
      err = std::string("key '") + key + "' must be an array of 3 numbers";
      return false;
    }
    out[i] = *v;
  }
  return true;
}

bool get_mat3(const toml::table& t, const char* key, sim::Mat3& out, std::string& err) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  const toml::array* a = n->as_array();
  bool ok = a != nullptr && a->size() == 3;
  for (std::size_t r = 0; ok && r < 3; ++r) {
    const toml::node* rn = a->get(r);
    const toml::array* row = rn != nullptr ? rn->as_array() : nullptr;
    ok = row != nullptr && row->size() == 3;
    for (std::size_t c = 0; ok && c < 3; ++c) {
      const toml::node* cn = row->get(c);
      const std::optional<double> v = cn != nullptr ? cn->value<double>() : std::nullopt;
      ok = v.has_value() && std::isfinite(*v);
      if (ok) out[r][c] = *v;
    }
  }
  if (!ok) err = std::string("key '") + key + "' must be a 3x3 array of numbers";
  return ok;
}

bool get_triad(const toml::table& root, const char* name, const char* sens_key,
               const char* bias_key, const char* noise_key, TriadErrors& e, std::string& err) {
  const toml::table* t = root[name].as_table();
  if (t == nullptr) return true;
  return get_double(*t, sens_key, e.sensitivity, err) && get_double(*t, "null_v", e.null_v, err) &&
         get_vec3(*t, bias_key, e.bias, err) && get_vec3(*t, "scale_error", e.scale_error, err) &&
         get_mat3(*t, "misalignment_rad", e.misalignment, err) &&
         get_double(*t, noise_key, e.noise_density, err);
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

}  // namespace

Status load_scenario_file(const std::string& path, SimOptions& opt, std::string& error) {
  toml::table root;
  try {
    root = toml::parse_file(path);  // this build of toml++ reports errors by exception
  } catch (const toml::parse_error& pe) {
    std::ostringstream os;
    os << path << ":" << pe.source().begin.line << ": " << pe.description();
    error = os.str();
    return StatusCode::kInvalidArgument;
  }
  std::string err;
  auto fail = [&](const std::string& where) {
    error = path + ": " + where + (err.empty() ? "" : ": " + err);
    return Status(StatusCode::kInvalidArgument);
  };
  sim::ScenarioConfig& sc = opt.scenario;
  if (auto s = root["scenario"].value<std::string>()) {
    if (!sim::parse_scenario_kind(s->c_str(), sc.kind)) {
      err = "'" + *s + "' (still, turn, cart, fast-rotation, carried-magnet or tapping)";
      return fail("scenario");
    }
    sim::apply_scenario_defaults(sc.kind, opt.sensors);  // the file's sensor keys come after
  }
  if (auto s = root["seed"].value<std::int64_t>()) {
    sc.seed = static_cast<std::uint64_t>(*s);
    opt.sensors.seed = static_cast<std::uint64_t>(*s) + 1000;
  }
  if (!get_double(root, "g_mps2", sc.g_mps2, err) ||
      !get_double(root, "heading_deg", sc.heading_deg, err)) {
    return fail("top level");
  }
  if (const toml::table* t = root["still"].as_table()) {
    if (!get_double(*t, "duration_s", sc.still_duration_s, err) ||
        !get_double(*t, "roll_deg", sc.still_roll_deg, err) ||
        !get_double(*t, "pitch_deg", sc.still_pitch_deg, err)) {
      return fail("[still]");
    }
  }
  if (const toml::table* t = root["turn"].as_table()) {
    if (!get_double(*t, "rate_dps", sc.turn_rate_dps, err) ||
        !get_double(*t, "angle_deg", sc.turn_angle_deg, err) ||
        !get_double(*t, "lead_in_s", sc.lead_in_s, err) ||
        !get_double(*t, "lead_out_s", sc.lead_out_s, err)) {
      return fail("[turn]");
    }
  }
  if (const toml::table* t = root["cart"].as_table()) {
    if (!get_double(*t, "radius_m", sc.radius_m, err) ||
        !get_double(*t, "speed_mps", sc.speed_mps, err) ||
        !get_double(*t, "ramp_s", sc.ramp_s, err) ||
        !get_double(*t, "lead_in_s", sc.lead_in_s, err) ||
        !get_double(*t, "lead_out_s", sc.lead_out_s, err) ||
        !get_double(*t, "roll_jitter_deg", sc.roll_jitter_deg, err) ||
        !get_double(*t, "pitch_jitter_deg", sc.pitch_jitter_deg, err)) {
      return fail("[cart]");
    }
    if (sc.radius_m <= 0 || sc.speed_mps <= 0) {
      err = "radius_m and speed_mps must be > 0";
      return fail("[cart]");
    }
  }
  if (const toml::table* t = root["fast_rotation"].as_table()) {
    double bursts = sc.bursts;
    if (!get_double(*t, "bursts", bursts, err) ||
        !get_double(*t, "peak_dps", sc.burst_peak_dps, err) ||
        !get_double(*t, "burst_s", sc.burst_s, err) ||
        !get_double(*t, "rest_s", sc.burst_rest_s, err) ||
        !get_double(*t, "lead_in_s", sc.lead_in_s, err)) {
      return fail("[fast_rotation]");
    }
    sc.bursts = static_cast<int>(bursts);
    if (sc.bursts < 0 || sc.burst_s <= 0 || sc.burst_rest_s < 0) {
      err = "bursts must be >= 0, burst_s > 0, rest_s >= 0";
      return fail("[fast_rotation]");
    }
  }
  if (const toml::table* t = root["carried_magnet"].as_table()) {
    if (!get_double(*t, "start_s", sc.magnet_start_s, err) ||
        !get_double(*t, "duration_s", sc.magnet_s, err) ||
        !get_double(*t, "fraction", sc.magnet_fraction, err) ||
        !get_double(*t, "lead_in_s", sc.lead_in_s, err) ||
        !get_double(*t, "lead_out_s", sc.lead_out_s, err)) {
      return fail("[carried_magnet]");
    }
  }
  if (const toml::table* t = root["tapping"].as_table()) {
    if (!get_double(*t, "period_s", sc.tap_period_s, err) ||
        !get_double(*t, "accel_mps2", sc.tap_mps2, err) ||
        !get_double(*t, "duration_s", sc.tapping_s, err) ||
        !get_double(*t, "lead_in_s", sc.lead_in_s, err) ||
        !get_double(*t, "lead_out_s", sc.lead_out_s, err)) {
      return fail("[tapping]");
    }
    if (sc.tap_period_s <= 0.01) {
      err = "period_s must be > 0.01";
      return fail("[tapping]");
    }
  }
  if (const toml::table* t = root["field"].as_table()) {
    if (!get_double(*t, "strength_gauss", sc.field.strength_gauss, err) ||
        !get_double(*t, "dip_deg", sc.field.dip_deg, err) ||
        !get_double(*t, "declination_deg", sc.field.declination_deg, err)) {
      return fail("[field]");
    }
  }
  sim::SensorModelConfig& sm = opt.sensors;
  if (!get_triad(root, "gyro", "sensitivity_mv_per_dps", "bias_dps", "noise_dps_per_sqrt_hz",
                 sm.gyro, err)) {
    return fail("[gyro]");
  }
  if (const toml::table* t = root["gyro"].as_table()) {
    if (!get_vec3(*t, "drift_dps_per_s", sm.gyro_drift_dps_per_s, err) ||
        !get_double(*t, "bias_walk_dps_per_sqrt_s", sm.gyro_bias_walk_dps_per_sqrt_s, err)) {
      return fail("[gyro]");
    }
  }
  if (!get_triad(root, "accel", "sensitivity_v_per_g", "bias_g", "noise_g_per_sqrt_hz", sm.accel,
                 err)) {
    return fail("[accel]");
  }
  if (!get_triad(root, "mag", "sensitivity_v_per_gauss", "bias_gauss", "noise_gauss_per_sqrt_hz",
                 sm.mag, err)) {
    return fail("[mag]");
  }
  if (const toml::table* t = root["mounting"].as_table()) {
    sim::Mat3 m{};
    if (!get_mat3(*t, "matrix", m, err)) return fail("[mounting]");
    if (t->get("matrix") != nullptr) {
      // A signed permutation: entries -1/0/1, one non-zero per row and per column.
      int rows_ok = 0;
      std::array<int, 3> col_count{};
      for (std::size_t r = 0; r < 3; ++r) {
        int nz = 0;
        for (std::size_t c = 0; c < 3; ++c) {
          const double v = m[r][c];
          if (v != 0 && v != 1 && v != -1) nz = 99;
          if (v != 0) {
            ++nz;
            ++col_count[c];
          }
          sm.mounting[r][c] = static_cast<int>(v);
        }
        rows_ok += nz == 1 ? 1 : 0;
      }
      if (rows_ok != 3 || col_count != std::array<int, 3>{1, 1, 1}) {
        err = "matrix must be a signed permutation (entries -1/0/1)";
        return fail("[mounting]");
      }
    }
  }
  for (const TriadErrors* e : {&sm.gyro, &sm.accel, &sm.mag}) {
    if (e->sensitivity <= 0 || e->noise_density < 0) {
      err = "sensitivity must be > 0 and noise >= 0";
      return fail("sensor errors");
    }
  }
  return Status::Ok();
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
