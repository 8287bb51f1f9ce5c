// TOML configuration file of the host program (see config.hpp).
#include "ahrs/io/config.hpp"

#include <toml++/toml.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "ahrs/est/filters.hpp"

namespace ahrs::io {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

struct Ctx {
  std::string_view source;
  std::string* error;

  bool fail(const std::string& key, const std::string& what, const toml::node* at) const {
    std::string e(source);
    if (at != nullptr && at->source().begin.line > 0) {
      e += ":" + std::to_string(at->source().begin.line);
    }
    e += ": " + key + ": " + what;
    *error = e;
    return false;
  }
};

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    default:
      return "a date/time";
  }
}

bool check_keys(const Ctx& c, const toml::table& t, const std::string& prefix,
                const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (allowed.count(key) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      return c.fail(prefix + key, "unknown key (known here: " + list + ")", &v);
    }
  }
  return true;
}

bool get_string(const Ctx& c, const toml::table& t, const std::string& prefix, const char* key,
                std::string& out) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  if (const auto* s = n->as_string()) {
    out = s->get();
    return true;
  }
  return c.fail(prefix + key, "expected a string, got " + type_name(*n), n);
}

bool get_number(const Ctx& c, const toml::table& t, const std::string& prefix, const char* key,
                double lo, double hi, double& out) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  double v = 0;
  if (const auto* i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else if (const auto* f = n->as_floating_point()) {
    v = f->get();
  } else {
    return c.fail(prefix + key, "expected a number, got " + type_name(*n), n);
  }
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream os;
    os << "value " << v << " out of range " << lo << " .. " << hi;
    return c.fail(prefix + key, os.str(), n);
  }
  out = v;
  return true;
}

template <typename Int>
bool get_int(const Ctx& c, const toml::table& t, const std::string& prefix, const char* key,
             std::int64_t lo, std::int64_t hi, Int& out) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  const auto* i = n->as_integer();
  if (i == nullptr) return c.fail(prefix + key, "expected an integer, got " + type_name(*n), n);
  const std::int64_t v = i->get();
  if (v < lo || v > hi) {
    return c.fail(prefix + key,
                  "value " + std::to_string(v) + " out of range " + std::to_string(lo) + " .. " +
                      std::to_string(hi),
                  n);
  }
  out = static_cast<Int>(v);
  return true;
}

bool get_bool(const Ctx& c, const toml::table& t, const std::string& prefix, const char* key,
              bool& out) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return true;
  if (const auto* b = n->as_boolean()) {
    out = b->get();
    return true;
  }
  return c.fail(prefix + key, "expected true or false, got " + type_name(*n), n);
}

template <typename E>
bool get_enum(const Ctx& c, const toml::table& t, const std::string& prefix, const char* key,
              bool (*parse)(std::string_view, E&), const char* choices, E& out) {
  std::string s;
  const bool had = t.get(key) != nullptr;
  if (!get_string(c, t, prefix, key, s)) return false;
  if (!had) return true;
  if (!parse(s, out)) {
    return c.fail(prefix + key, std::string("expected ") + choices + ", got \"" + s + "\"",
                  t.get(key));
  }
  return true;
}

const toml::table* sub_table(const Ctx& c, const toml::table& root, const char* key, bool& ok) {
  const toml::node* n = root.get(key);
  if (n == nullptr) return nullptr;
  if (const auto* t = n->as_table()) return t;
  ok = c.fail(key, "expected a table ([" + std::string(key) + "]), got " + type_name(*n), n);
  return nullptr;
}

struct DoubleParam {
  const char* name;
  double est::FilterConfig::*member;
  double lo;
  double hi;
};
struct BoolParam {
  const char* name;
  bool est::FilterConfig::*member;
};

constexpr DoubleParam kDoubleParams[] = {
    {"max_gap_s", &est::FilterConfig::max_gap_s, 0.0, 3600.0},
    {"gravity_mps2", &est::FilterConfig::gravity_mps2, 1.0, 20.0},
    {"gyro_noise_radps_rthz", &est::FilterConfig::gyro_noise_radps_rthz, 0.0, 10.0},
    {"paper_roll_pitch_std_rad", &est::FilterConfig::paper_roll_pitch_std_rad, 1e-9, 10.0},
    {"paper_yaw_std_rad", &est::FilterConfig::paper_yaw_std_rad, 1e-9, 10.0},
    {"paper_singular_cos", &est::FilterConfig::paper_singular_cos, 0.0, 1.0},
    {"gyro_bias_rw_radps2_rthz", &est::FilterConfig::gyro_bias_rw_radps2_rthz, 0.0, 1.0},
    {"gyro_bias_init_std_radps", &est::FilterConfig::gyro_bias_init_std_radps, 0.0, 10.0},
    {"accel_std_mps2", &est::FilterConfig::accel_std_mps2, 1e-9, 100.0},
    {"mag_heading_std_rad", &est::FilterConfig::mag_heading_std_rad, 1e-9, 10.0},
    {"accel_reject_mps2", &est::FilterConfig::accel_reject_mps2, 0.0, 100.0},
    {"gate_sigma", &est::FilterConfig::gate_sigma, 0.0, 1000.0},
    {"mag_norm_tol", &est::FilterConfig::mag_norm_tol, 0.0, 10.0},
    {"mag_dip_tol_rad", &est::FilterConfig::mag_dip_tol_rad, 0.0, 3.2},
    {"mag_reject_timeout_s", &est::FilterConfig::mag_reject_timeout_s, 0.0, 1e6},
    {"gyro_scale_noise", &est::FilterConfig::gyro_scale_noise, 0.0, 1.0},
    {"mag_heading_rest_std_rad", &est::FilterConfig::mag_heading_rest_std_rad, 1e-9, 10.0},
    {"smooth_mag_heading_std_rad", &est::FilterConfig::smooth_mag_heading_std_rad, 1e-9, 100.0},
    {"mag_delay_tau_s", &est::FilterConfig::mag_delay_tau_s, 1e-3, 1e6},
    {"mag_new_turn_rad", &est::FilterConfig::mag_new_turn_rad, 0.0, 1000.0},
    {"mag_min_clean_s", &est::FilterConfig::mag_min_clean_s, 0.0, 3600.0},
};
constexpr BoolParam kBoolParams[] = {
    {"mag_enabled", &est::FilterConfig::mag_enabled},
    {"bias_estimation", &est::FilterConfig::bias_estimation},
    {"rest_detection", &est::FilterConfig::rest_detection},
    {"gyro_noise_learning", &est::FilterConfig::gyro_noise_learning},
    {"mag_delay_learning", &est::FilterConfig::mag_delay_learning},
};

bool apply_table(const Ctx& c, const toml::table& root, const std::string& base_dir,
                 RunOptions& o) {
  if (!check_keys(c, root, "", {"input", "calibration", "filter", "output", "record"})) {
    return false;
  }
  bool ok = true;
  if (const auto* t = sub_table(c, root, "input", ok)) {
    const std::string p = "input.";
    if (!check_keys(c, *t, p,
                    {"serial", "baud", "can", "can_base_id", "rate_hz", "adopt_board_rate",
                     "wait_for_device"}) ||
        !get_string(c, *t, p, "serial", o.serial) ||
        !get_int(c, *t, p, "baud", 9600, 4000000, o.baud) || !get_string(c, *t, p, "can", o.can) ||
        !get_int(c, *t, p, "can_base_id", 0, 0x7F6, o.can_base_id) ||
        !get_number(c, *t, p, "rate_hz", 0.1, 10000.0, o.rate_hz) ||
        !get_bool(c, *t, p, "adopt_board_rate", o.adopt_board_rate) ||
        !get_bool(c, *t, p, "wait_for_device", o.wait_for_device)) {
      return false;
    }
    if (t->get("serial") != nullptr && t->get("can") != nullptr) {
      return c.fail("input", "give either input.serial or input.can, not both", t->get("can"));
    }
  }
  if (!ok) return false;
  if (const auto* t = sub_table(c, root, "calibration", ok)) {
    const std::string p = "calibration.";
    std::string file;
    if (!check_keys(c, *t, p,
                    {"file", "still_s", "still_timeout_s", "still_max_p2p_codes",
                     "still_max_variance_codes2"}) ||
        !get_string(c, *t, p, "file", file) ||
        !get_number(c, *t, p, "still_s", 0.01, 300.0, o.still_s) ||
        !get_number(c, *t, p, "still_timeout_s", -1.0, 86400.0, o.still_timeout_s) ||
        !get_int(c, *t, p, "still_max_p2p_codes", 1, 65535, o.still_max_p2p_codes) ||
        !get_int(c, *t, p, "still_max_variance_codes2", 1, 1000000000,
                 o.still_max_variance_codes2)) {
      return false;
    }
    if (!file.empty()) {
      std::filesystem::path fp(file);
      if (fp.is_relative() && !base_dir.empty()) fp = std::filesystem::path(base_dir) / fp;
      o.calibration_file = fp.string();
    }
  }
  if (!ok) return false;
  if (const auto* t = sub_table(c, root, "filter", ok)) {
    const std::string p = "filter.";
    double decl_deg = o.filter_config.declination_rad / kDegToRad;
    if (!check_keys(c, *t, p, {"name", "frame", "declination_deg", "params"}) ||
        !get_string(c, *t, p, "name", o.filter) ||
        !get_enum(c, *t, p, "frame", &parse_nav_frame, "\"ned\" or \"enu\"", o.frame) ||
        !get_number(c, *t, p, "declination_deg", -180.0, 180.0, decl_deg)) {
      return false;
    }
    o.filter_config.declination_rad = decl_deg * kDegToRad;
    if (t->get("name") != nullptr) {
      bool known = false;
      std::string names;
      for (auto n : est::AnyFilter::names()) {
        known = known || n == o.filter;
        names += (names.empty() ? "" : ", ") + std::string(n);
      }
      if (!known) {
        return c.fail("filter.name", "unknown filter \"" + o.filter + "\" (valid: " + names + ")",
                      t->get("name"));
      }
    }
    if (const toml::node* pn = t->get("params")) {
      const auto* pt = pn->as_table();
      if (pt == nullptr) return c.fail("filter.params", "expected a table", pn);
      const std::string pp = "filter.params.";
      std::set<std::string> allowed;
      for (const auto& d : kDoubleParams) allowed.insert(d.name);
      for (const auto& b : kBoolParams) allowed.insert(b.name);
      if (!check_keys(c, *pt, pp, allowed)) return false;
      for (const auto& d : kDoubleParams) {
        if (!get_number(c, *pt, pp, d.name, d.lo, d.hi, o.filter_config.*(d.member))) return false;
      }
      for (const auto& b : kBoolParams) {
        if (!get_bool(c, *pt, pp, b.name, o.filter_config.*(b.member))) return false;
      }
    }
  }
  if (!ok) return false;
  if (const auto* t = sub_table(c, root, "output", ok)) {
    const std::string p = "output.";
    if (!check_keys(c, *t, p, {"file", "format", "udp", "udp_format", "status_interval_s"}) ||
        !get_string(c, *t, p, "file", o.out) ||
        !get_enum(c, *t, p, "format", &parse_output_format, "\"csv\" or \"jsonl\"", o.format) ||
        !get_string(c, *t, p, "udp", o.udp) ||
        !get_enum(c, *t, p, "udp_format", &parse_udp_format, "\"binary\" or \"jsonl\"",
                  o.udp_format) ||
        !get_number(c, *t, p, "status_interval_s", 0.0, 86400.0, o.status_interval_s)) {
      return false;
    }
    if (!o.udp.empty()) {
      sockaddr_in addr{};
      std::string e;
      if (!parse_udp_target(o.udp, addr, e)) return c.fail("output.udp", e, t->get("udp"));
    }
  }
  if (!ok) return false;
  if (const auto* t = sub_table(c, root, "record", ok)) {
    if (!check_keys(c, *t, "record.", {"file"}) ||
        !get_string(c, *t, "record.", "file", o.record)) {
      return false;
    }
  }
  return ok;
}

}  // namespace

bool parse_nav_frame(std::string_view s, NavFrame& out) {
  if (s == "ned") {
    out = NavFrame::kNed;
  } else if (s == "enu") {
    out = NavFrame::kEnu;
  } else {
    return false;
  }
  return true;
}

bool parse_output_format(std::string_view s, OutputFormat& out) {
  if (s == "csv") {
    out = OutputFormat::kCsv;
  } else if (s == "jsonl") {
    out = OutputFormat::kJsonl;
  } else {
    return false;
  }
  return true;
}

bool parse_udp_format(std::string_view s, UdpFormat& out) {
  if (s == "binary") {
    out = UdpFormat::kBinary;
  } else if (s == "jsonl") {
    out = UdpFormat::kJsonl;
  } else {
    return false;
  }
  return true;
}

bool apply_config_text(std::string_view text, std::string_view source_name,
                       const std::string& base_dir, RunOptions& opts, std::string& error) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    error = std::string(source_name) + ":" + std::to_string(e.source().begin.line) +
            ": TOML syntax error: " + std::string(e.description());
    return false;
  }
  RunOptions tmp = opts;  // all or nothing
  const Ctx c{source_name, &error};
  if (!apply_table(c, root, base_dir, tmp)) return false;
  opts = tmp;
  return true;
}

bool load_config_file(const std::string& path, RunOptions& opts, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = path + ": cannot open the configuration file";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::filesystem::path p(path);
  return apply_config_text(ss.str(), path, p.parent_path().string(), opts, error);
}

}  // namespace ahrs::io

namespace ahrs::io {

bool make_session_config(const RunOptions& o, InputKind kind, const std::string& device,
                         bool calibration_optional, SessionConfig& out, std::string& error) {
  out = SessionConfig{};
  out.input = kind;
  out.device = device;
  out.baud = o.baud;
  out.wait_for_device = o.wait_for_device;
  if (o.calibration_file.empty()) {
    if (!calibration_optional) {
      error =
          "no calibration: give --calibration FILE (or calibration.file in --config); "
          "`ahrs-board-sim --write-calibration FILE` writes the simulated board's";
      return false;
    }
  } else {
    auto cal = cal::HostCalibration::load(o.calibration_file);
    if (!cal) {
      error = cal.error();
      return false;
    }
    out.pipeline.calibration = *cal;
  }
  bool known = false;
  for (auto n : est::AnyFilter::names()) known = known || n == o.filter;
  if (!known) {
    error = "unknown filter '" + o.filter + "'";
    return false;
  }
  out.pipeline.filter = o.filter;
  out.pipeline.filter_config = o.filter_config;
  out.pipeline.frame = o.frame;
  out.pipeline.rate_hz = o.rate_hz;
  out.pipeline.adopt_board_rate = o.adopt_board_rate;
  out.pipeline.can_layout.base_id = o.can_base_id;
  out.pipeline.still_s = o.still_s;
  out.pipeline.still_timeout_s = o.still_timeout_s;
  out.pipeline.still_max_p2p_codes = o.still_max_p2p_codes;
  out.pipeline.still_max_variance_codes2 = o.still_max_variance_codes2;
  out.out_path = o.out;
  out.out_format = o.format;
  out.udp_target = o.udp;
  out.udp_format = o.udp_format;
  out.record_path = o.record;
  out.status_interval_s = o.status_interval_s;
  return true;
}

}  // namespace ahrs::io
