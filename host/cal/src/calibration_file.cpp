// Calibration file, schema v1 (calibration_file.hpp): parse with toml++, write by hand (with
// comments and shortest round-trip doubles).
#include "ahrs/cal/calibration_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include <toml++/toml.h>

namespace ahrs::cal {
namespace {

// Collects the first error with the key path and line.
class Ctx {
 public:
  explicit Ctx(std::string_view source) : source_(source) {}

  Error error(const std::string& key, const std::string& what, const toml::node* at) const {
    std::string m = std::string(source_) + ": " + key + ": " + what;
    if (at != nullptr && at->source().begin.line > 0) {
      m += " (line " + std::to_string(at->source().begin.line) + ")";
    }
    return Error{m};
  }
  [[nodiscard]] std::string_view source() const { return source_; }

 private:
  std::string_view source_;
};

using Allowed = std::set<std::string_view>;

std::optional<Error> check_keys(const Ctx& ctx, const toml::table& t, const std::string& prefix,
                                const Allowed& allowed) {
  for (auto&& [k, v] : t) {
    if (allowed.count(k.str()) == 0) {
      return ctx.error(prefix + std::string(k.str()), "unknown key", &v);
    }
  }
  return std::nullopt;
}

std::string join(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

// A number (integer or float) node as a finite double.
std::optional<double> number(const toml::node& n) {
  if (auto i = n.as_integer()) return static_cast<double>(i->get());
  if (auto f = n.as_floating_point()) {
    if (std::isfinite(f->get())) return f->get();
  }
  return std::nullopt;
}

Expected<const toml::table*> table_at(const Ctx& ctx, const toml::table& root, std::string_view key,
                                      bool required, const std::string& prefix = "") {
  const toml::node* n = root.get(key);
  if (n == nullptr) {
    if (required) return ctx.error(join(prefix, key), "missing (required table)", nullptr);
    return static_cast<const toml::table*>(nullptr);
  }
  if (!n->is_table()) return ctx.error(join(prefix, key), "expected a table", n);
  return n->as_table();
}

Expected<std::array<std::uint16_t, 3>> code_triple(const Ctx& ctx, const toml::table& t,
                                                   const std::string& key_path,
                                                   std::string_view key) {
  const char* what = "expected integer 0..65535";
  const toml::node* n = t.get(key);
  if (n == nullptr) return ctx.error(key_path, "missing (expected [x, y, z] codes)", nullptr);
  const toml::array* a = n->as_array();
  if (a == nullptr || a->size() != 3) {
    return ctx.error(key_path, "expected an array of 3 integers 0..65535", n);
  }
  std::array<std::uint16_t, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const toml::node& e = (*a)[i];
    const std::string ek = key_path + "[" + std::to_string(i) + "]";
    auto v = e.as_integer();
    if (v == nullptr || v->get() < 0 || v->get() > 65535) return ctx.error(ek, what, &e);
    out[i] = static_cast<std::uint16_t>(v->get());
  }
  return out;
}

Expected<Vector3> number_triple(const Ctx& ctx, const toml::table& t, const std::string& key_path,
                                std::string_view key, double lo, double hi, bool lo_open,
                                const char* what) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return ctx.error(key_path, std::string("missing (") + what + ")", nullptr);
  const toml::array* a = n->as_array();
  if (a == nullptr || a->size() != 3) {
    return ctx.error(key_path, std::string("expected an array of 3 numbers (") + what + ")", n);
  }
  Vector3 out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const toml::node& e = (*a)[i];
    const std::string ek = key_path + "[" + std::to_string(i) + "]";
    auto v = number(e);
    if (!v || (lo_open ? *v <= lo : *v < lo) || *v > hi) return ctx.error(ek, what, &e);
    out[i] = *v;
  }
  return out;
}

Expected<AffineCorrection> correction_at(const Ctx& ctx, const toml::table& t,
                                         const std::string& prefix) {
  if (auto e = check_keys(ctx, t, prefix + ".", {"matrix", "offset"})) return *e;
  AffineCorrection c;
  if (const toml::node* m = t.get("matrix")) {
    const toml::array* rows = m->as_array();
    if (rows == nullptr || rows->size() != 3) {
      return ctx.error(prefix + ".matrix", "expected 3 rows of 3 numbers", m);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::array* row = (*rows)[i].as_array();
      if (row == nullptr || row->size() != 3) {
        return ctx.error(prefix + ".matrix[" + std::to_string(i) + "]", "expected 3 numbers",
                         &(*rows)[i]);
      }
      for (std::size_t j = 0; j < 3; ++j) {
        auto v = number((*row)[j]);
        if (!v) {
          return ctx.error(prefix + ".matrix[" + std::to_string(i) + "][" + std::to_string(j) + "]",
                           "expected a finite number", &(*row)[j]);
        }
        c.matrix[i][j] = *v;
      }
    }
  }
  if (t.get("offset") != nullptr) {
    auto o = number_triple(ctx, t, prefix + ".offset", "offset", -1e6, 1e6, false,
                           "expected a finite number");
    if (!o) return Error{o.error()};
    c.offset = *o;
  }
  return c;
}

Expected<CalibrationFile> parse_table(const Ctx& ctx, const toml::table& root) {
  CalibrationFile f;
  if (auto e = check_keys(
          ctx, root, "",
          {"version", "g_mps2", "mag_field_gauss", "accel", "mag", "gyro", "mounting"})) {
    return *e;
  }
  // version
  {
    const toml::node* n = root.get("version");
    if (n == nullptr) return ctx.error("version", "missing (expected 1)", nullptr);
    auto v = n->as_integer();
    if (v == nullptr) return ctx.error("version", "expected integer 1", n);
    if (v->get() != 1) {
      return ctx.error("version",
                       "unsupported schema version " + std::to_string(v->get()) +
                           " (this program reads version 1)",
                       n);
    }
  }
  auto scalar = [&](std::string_view key, double def, double hi,
                    const char* what) -> Expected<double> {
    const toml::node* n = root.get(key);
    if (n == nullptr) return def;
    auto v = number(*n);
    if (!v || *v <= 0 || *v >= hi) return ctx.error(std::string(key), what, n);
    return *v;
  };
  auto g = scalar("g_mps2", 9.81, 2048.0, "expected a number 0 < g < 2048");
  if (!g) return Error{g.error()};
  f.g_mps2 = *g;
  auto field = scalar("mag_field_gauss", 0.6, 2048.0, "expected a number 0 < field < 2048");
  if (!field) return Error{field.error()};
  f.mag_field_gauss = *field;

  for (const char* sensor : {"accel", "mag"}) {
    auto t = table_at(ctx, root, sensor, true);
    if (!t) return Error{t.error()};
    const std::string p(sensor);
    if (auto e = check_keys(ctx, **t, p + ".", {"max", "min", "correction"})) return *e;
    auto mx = code_triple(ctx, **t, p + ".max", "max");
    if (!mx) return Error{mx.error()};
    auto mn = code_triple(ctx, **t, p + ".min", "min");
    if (!mn) return Error{mn.error()};
    for (std::size_t i = 0; i < 3; ++i) {
      if ((*mx)[i] <= (*mn)[i]) {
        return ctx.error(p + ".max[" + std::to_string(i) + "]",
                         "must be greater than " + p + ".min[" + std::to_string(i) + "] (got " +
                             std::to_string((*mx)[i]) + " <= " + std::to_string((*mn)[i]) + ")",
                         (*t)->get("max"));
      }
    }
    auto c = table_at(ctx, **t, "correction", false, p);
    if (!c) return Error{c.error()};
    std::optional<AffineCorrection> corr;
    if (*c != nullptr) {
      auto cc = correction_at(ctx, **c, p + ".correction");
      if (!cc) return Error{cc.error()};
      corr = *cc;
    }
    if (p == "accel") {
      f.accel_max = *mx;
      f.accel_min = *mn;
      f.accel_correction = corr;
    } else {
      f.mag_max = *mx;
      f.mag_min = *mn;
      f.mag_correction = corr;
    }
  }

  {
    auto t = table_at(ctx, root, "gyro", true);
    if (!t) return Error{t.error()};
    if (auto e = check_keys(ctx, **t, "gyro.", {"sensitivity_mv_per_dps", "null"})) return *e;
    auto s = number_triple(ctx, **t, "gyro.sensitivity_mv_per_dps", "sensitivity_mv_per_dps", 0,
                           4294.967295, true, "expected a number 0 < S <= 4294.967295 mV/(deg/s)");
    if (!s) return Error{s.error()};
    f.gyro_sensitivity_mv_per_dps = *s;
    if ((*t)->get("null") != nullptr) {
      auto n = number_triple(ctx, **t, "gyro.null", "null", 0, 65535, false,
                             "expected a number 0..65535 (codes)");
      if (!n) return Error{n.error()};
      f.gyro_null_codes = *n;
    }
  }

  {
    auto t = table_at(ctx, root, "mounting", false);
    if (!t) return Error{t.error()};
    if (*t != nullptr) {
      if (auto e = check_keys(ctx, **t, "mounting.", {"matrix"})) return *e;
      const toml::node* m = (*t)->get("matrix");
      if (m == nullptr) return ctx.error("mounting.matrix", "missing", nullptr);
      const toml::array* rows = m->as_array();
      if (rows == nullptr || rows->size() != 3) {
        return ctx.error("mounting.matrix", "expected 3 rows of 3 integers -1/0/1", m);
      }
      for (std::size_t i = 0; i < 3; ++i) {
        const toml::array* row = (*rows)[i].as_array();
        const std::string rk = "mounting.matrix[" + std::to_string(i) + "]";
        if (row == nullptr || row->size() != 3) {
          return ctx.error(rk, "expected 3 integers -1/0/1", &(*rows)[i]);
        }
        for (std::size_t j = 0; j < 3; ++j) {
          auto v = (*row)[j].as_integer();
          if (v == nullptr || v->get() < -1 || v->get() > 1) {
            return ctx.error(rk + "[" + std::to_string(j) + "]", "expected integer -1, 0 or 1",
                             &(*row)[j]);
          }
          f.mounting[i][j] = static_cast<int>(v->get());
        }
      }
      Mounting mt;
      for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t j = 0; j < 3; ++j)
          mt.matrix[i][j] = static_cast<std::int8_t>(f.mounting[i][j]);
      }
      if (!mt.validate().ok()) {
        return ctx.error("mounting.matrix",
                         "not a signed permutation (each row and each column needs exactly one "
                         "non-zero entry, -1 or 1)",
                         m);
      }
    }
  }
  return f;
}

std::string fmt(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  // TOML floats need a '.' or an exponent.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

template <typename T>
std::string triple(const std::array<T, 3>& a) {
  std::ostringstream o;
  o << "[";
  for (std::size_t i = 0; i < 3; ++i) {
    if (i) o << ", ";
    if constexpr (std::is_floating_point_v<T>) {
      o << fmt(a[i]);
    } else {
      o << static_cast<long long>(a[i]);
    }
  }
  o << "]";
  return o.str();
}

void write_correction(std::ostringstream& o, const char* name, const AffineCorrection& c,
                      const char* unit) {
  o << "\n[" << name
    << ".correction]   # v1 extension, host only: x' = matrix * x + offset (body "
       "FRD)\n";
  o << "matrix = [" << triple(c.matrix[0]) << ", " << triple(c.matrix[1]) << ", "
    << triple(c.matrix[2]) << "]\n";
  o << "offset = " << triple(c.offset) << "   # " << unit << "\n";
}

std::optional<std::uint32_t> to_micro(double v) {
  const double m = std::round(v * 1e6);
  if (!(m >= 1.0) || m > 4294967295.0) return std::nullopt;
  return static_cast<std::uint32_t>(m);
}

}  // namespace

Vector3 AffineCorrection::apply(const Vector3& x) const {
  Vector3 y{};
  for (std::size_t i = 0; i < 3; ++i) {
    y[i] = offset[i];
    for (std::size_t j = 0; j < 3; ++j) y[i] += matrix[i][j] * x[j];
  }
  return y;
}

Expected<CalibrationFile> parse_calibration_toml(std::string_view text,
                                                 std::string_view source_name) {
  const Ctx ctx(source_name);
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::string m = std::string(source_name) + ":" + std::to_string(e.source().begin.line) +
                    ": TOML syntax error: " + std::string(e.description());
    return Error{m};
  }
  return parse_table(ctx, root);
}

Expected<CalibrationFile> load_calibration_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error{path.string() +
                 ": cannot open: " + std::error_code(errno, std::generic_category()).message()};
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_calibration_toml(ss.str(), path.string());
}

std::string to_toml(const CalibrationFile& f) {
  std::ostringstream o;
  o << "# Calibration file, schema v1 (docs/calibration.md).\n";
  o << "version = 1\n";
  o << "g_mps2 = " << fmt(f.g_mps2) << "                # eq. (3) accel units\n";
  o << "mag_field_gauss = " << fmt(f.mag_field_gauss) << "       # the paper's assumed field\n";
  o << "\n[accel]\n";
  o << "max = " << triple(f.accel_max) << "   # ADC codes, axis pointing down\n";
  o << "min = " << triple(f.accel_min) << "   # ADC codes, axis pointing up\n";
  if (f.accel_correction) write_correction(o, "accel", *f.accel_correction, "m/s^2");
  o << "\n[mag]\n";
  o << "max = " << triple(f.mag_max) << "   # axis pointing south\n";
  o << "min = " << triple(f.mag_min) << "   # axis pointing north\n";
  if (f.mag_correction) write_correction(o, "mag", *f.mag_correction, "gauss");
  o << "\n[gyro]\n";
  o << "sensitivity_mv_per_dps = " << triple(f.gyro_sensitivity_mv_per_dps) << "\n";
  if (f.gyro_null_codes) {
    o << "null = " << triple(*f.gyro_null_codes) << "   # codes\n";
  } else {
    o << "# null absent: measured at start-up (still period)\n";
  }
  o << "\n[mounting]\n";
  o << "matrix = [" << triple(f.mounting[0]) << ", " << triple(f.mounting[1]) << ", "
    << triple(f.mounting[2]) << "]   # board axes -> body FRD\n";
  return o.str();
}

Done save_calibration_file(const std::filesystem::path& path, const CalibrationFile& file) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Error{tmp.string() +
                   ": cannot create: " + std::error_code(errno, std::generic_category()).message()};
    }
    out << to_toml(file);
    out.flush();
    if (!out) return Error{tmp.string() + ": write failed"};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{path.string() + ": cannot rename " + tmp.string() + ": " + ec.message()};
  return std::monostate{};
}

Expected<CalibrationInput> to_input(const CalibrationFile& f, std::string_view source_name) {
  const Ctx ctx(source_name);
  CalibrationInput in;
  auto g = to_micro(f.g_mps2);
  if (!g || *g > kReferenceMaxMicro) return ctx.error("g_mps2", "expected 0 < g < 2048", nullptr);
  in.gravity_umps2 = *g;
  auto fld = to_micro(f.mag_field_gauss);
  if (!fld || *fld > kReferenceMaxMicro) {
    return ctx.error("mag_field_gauss", "expected 0 < field < 2048", nullptr);
  }
  in.field_ugauss = *fld;
  in.accel_max = f.accel_max;
  in.accel_min = f.accel_min;
  in.mag_max = f.mag_max;
  in.mag_min = f.mag_min;
  for (std::size_t i = 0; i < 3; ++i) {
    for (const auto& [name, mx, mn] : {std::tuple{"accel", f.accel_max[i], f.accel_min[i]},
                                       std::tuple{"mag", f.mag_max[i], f.mag_min[i]}}) {
      if (mx <= mn) {
        return ctx.error(
            std::string(name) + ".max[" + std::to_string(i) + "]",
            "must be greater than " + std::string(name) + ".min[" + std::to_string(i) + "]",
            nullptr);
      }
    }
    auto s = to_micro(f.gyro_sensitivity_mv_per_dps[i]);
    if (!s) {
      return ctx.error("gyro.sensitivity_mv_per_dps[" + std::to_string(i) + "]",
                       "expected 0 < S <= 4294.967295 mV/(deg/s) (1e-6 resolution)", nullptr);
    }
    in.gyro_sensitivity_nv_per_dps[i] = *s;
  }
  if (f.gyro_null_codes) {
    std::array<std::int32_t, 3> n{};
    for (std::size_t i = 0; i < 3; ++i) {
      const double q = std::round((*f.gyro_null_codes)[i] * 32768.0);
      if (!(q >= 0) || q > kNullMaxQ15) {
        return ctx.error("gyro.null[" + std::to_string(i) + "]", "expected a number 0..65535",
                         nullptr);
      }
      n[i] = static_cast<std::int32_t>(q);
    }
    in.gyro_null_q15 = n;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      in.mounting.matrix[i][j] = static_cast<std::int8_t>(f.mounting[i][j]);
    }
  }
  if (!in.mounting.validate().ok()) {
    return ctx.error("mounting.matrix", "not a signed permutation", nullptr);
  }
  return in;
}

}  // namespace ahrs::cal
