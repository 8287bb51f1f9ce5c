// Calibration file, schema v1 (calibration_file.hpp): parse with toml++, write by hand (with
// comments and shortest round-trip doubles).
#include "ahrs/cal/calibration_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>

#include "ahrs/host/output_file.hpp"
#include "ahrs/host/toml_reader.hpp"

namespace ahrs::cal {
namespace {

using host::Error;
using host::Expected;
using host::Range;
using host::TomlTable;

constexpr Range kCodeRange{0, 65535};
constexpr Range kReferenceRange{0, 2048, /*lo_open=*/true, /*hi_open=*/true};
constexpr Range kSensitivityRange{0, 4294.967295, /*lo_open=*/true, false, "mV/(deg/s)"};
constexpr Range kNullRange{0, 65535, false, false, "codes"};
constexpr Range kOffsetRange{-1e6, 1e6};
constexpr Range kMountingRange{-1, 1};

/// The matrix as common's Mounting (entries already range-checked to -1..1).
Mounting to_mounting(const std::array<std::array<int, 3>, 3>& m) {
  Mounting out;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) out.matrix[i][j] = static_cast<std::int8_t>(m[i][j]);
  }
  return out;
}

/// Why common's Mounting::validate() refuses the matrix, or nullptr when it accepts it. A signed
/// permutation that is refused is a reflection (negating one row makes it a rotation).
const char* mounting_problem(const Mounting& m) {
  if (m.validate().ok()) return nullptr;
  if (m.determinant() == -1) {
    Mounting flipped = m;
    for (auto& e : flipped.matrix[0]) e = static_cast<std::int8_t>(-e);
    if (flipped.validate().ok()) {
      return "determinant -1: a reflection, not a rotation (a board cannot be mounted mirrored; "
             "a swapped pair of axes needs one of them negated)";
    }
  }
  return "not a signed permutation (each row and each column needs exactly one non-zero entry, "
         "-1 or 1)";
}

Expected<void> read_version(const TomlTable& root) {
  std::int64_t v = 0;
  return root.get_required("version", v, Range{}).and_then([&]() -> Expected<void> {
    if (v == 1) return {};
    return root.error("version", "unsupported schema version " + std::to_string(v) +
                                     " (this program reads version 1)");
  });
}

// [accel.correction] / [mag.correction]: absent leaves `out` empty.
Expected<void> read_correction(const TomlTable& sensor, std::optional<AffineCorrection>& out) {
  auto t = sensor.table("correction");
  if (!t) return t.error();
  if (!*t) return {};
  AffineCorrection c;
  const TomlTable& ct = **t;
  return ct.only({"matrix", "offset"})
      .and_then([&] { return ct.get("matrix", c.matrix); })
      .and_then([&] { return ct.get("offset", c.offset, kOffsetRange); })
      .and_then([&]() -> Expected<void> {
        out = c;
        return {};
      });
}

// [accel] / [mag]: max and min codes (max > min per axis) and the optional correction.
Expected<void> read_max_min(const TomlTable& root, const char* sensor,
                            std::array<std::uint16_t, 3>& max, std::array<std::uint16_t, 3>& min,
                            std::optional<AffineCorrection>& correction) {
  auto t = root.required_table(sensor);
  if (!t) return t.error();
  auto max_above_min = [&]() -> Expected<void> {
    for (std::size_t i = 0; i < 3; ++i) {
      if (max[i] > min[i]) continue;
      const std::string axis = "[" + std::to_string(i) + "]";
      return t->error_at(t->key_of("max") + axis, t->node("max"),
                         "must be greater than " + t->key_of("min") + axis + " (got " +
                             std::to_string(max[i]) + " <= " + std::to_string(min[i]) + ")");
    }
    return {};
  };
  return t->only({"max", "min", "correction"})
      .and_then([&] { return t->get_required("max", max, kCodeRange); })
      .and_then([&] { return t->get_required("min", min, kCodeRange); })
      .and_then(max_above_min)
      .and_then([&] { return read_correction(*t, correction); });
}

Expected<void> read_gyro(const TomlTable& root, CalibrationFile& f) {
  auto t = root.required_table("gyro");
  if (!t) return t.error();
  return t->only({"sensitivity_mv_per_dps", "null"})
      .and_then([&] {
        return t->get_required("sensitivity_mv_per_dps", f.gyro_sensitivity_mv_per_dps,
                               kSensitivityRange);
      })
      .and_then([&]() -> Expected<void> {
        if (!t->has("null")) return {};
        Vector3 null{};
        auto s = t->get("null", null, kNullRange);
        if (s) f.gyro_null_codes = null;
        return s;
      });
}

Expected<void> read_mounting(const TomlTable& root, CalibrationFile& f) {
  auto t = root.table("mounting");
  if (!t) return t.error();
  if (!*t) return {};
  const TomlTable& mt = **t;
  auto signed_permutation = [&]() -> Expected<void> {
    if (const char* why = mounting_problem(to_mounting(f.mounting))) return mt.error("matrix", why);
    return {};
  };
  return mt.only({"matrix"})
      .and_then([&] { return mt.get_required("matrix", f.mounting, kMountingRange); })
      .and_then(signed_permutation);
}

Expected<CalibrationFile> parse_table(const TomlTable& root) {
  CalibrationFile f;
  auto s =
      root.only({"version", "g_mps2", "mag_field_gauss", "accel", "mag", "gyro", "mounting"})
          .and_then([&] { return read_version(root); })
          .and_then([&] { return root.get("g_mps2", f.g_mps2, kReferenceRange); })
          .and_then([&] { return root.get("mag_field_gauss", f.mag_field_gauss, kReferenceRange); })
          .and_then([&] {
            return read_max_min(root, "accel", f.accel_max, f.accel_min, f.accel_correction);
          })
          .and_then(
              [&] { return read_max_min(root, "mag", f.mag_max, f.mag_min, f.mag_correction); })
          .and_then([&] { return read_gyro(root, f); })
          .and_then([&] { return read_mounting(root, f); });
  if (!s) return s.error();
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
  auto doc = host::TomlDocument::parse(text, source_name);
  if (!doc) return doc.error();
  return parse_table(doc->root());
}

Expected<CalibrationFile> load_calibration_file(const std::filesystem::path& path) {
  auto doc = host::TomlDocument::load(path);
  if (!doc) return doc.error();
  return parse_table(doc->root());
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

Expected<void> save_calibration_file(const std::filesystem::path& path,
                                     const CalibrationFile& file) {
  // Written beside the target and renamed into place: a failure leaves the old file as it was.
  host::OutputFile out;
  if (auto s = out.open(path.string(), host::WriteMode::kReplace); !s) return s;
  if (auto s = out.write(to_toml(file)); !s) return s;
  return out.commit();
}

Expected<CalibrationInput> to_input(const CalibrationFile& f, std::string_view source_name) {
  // Checks after parsing: the key is named, the line is not known any more.
  auto error = [&](const std::string& key, const std::string& what) {
    return Error::at(StatusCode::kInvalidArgument, source_name, 0, key, what);
  };
  CalibrationInput in;
  auto g = to_micro(f.g_mps2);
  if (!g || *g > kReferenceMaxMicro) return error("g_mps2", "expected " + kReferenceRange.text());
  in.gravity_umps2 = *g;
  auto fld = to_micro(f.mag_field_gauss);
  if (!fld || *fld > kReferenceMaxMicro) {
    return error("mag_field_gauss", "expected " + kReferenceRange.text());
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
        return error(
            std::string(name) + ".max[" + std::to_string(i) + "]",
            "must be greater than " + std::string(name) + ".min[" + std::to_string(i) + "]");
      }
    }
    auto s = to_micro(f.gyro_sensitivity_mv_per_dps[i]);
    if (!s) {
      return error("gyro.sensitivity_mv_per_dps[" + std::to_string(i) + "]",
                   "expected " + kSensitivityRange.text() + " (1e-6 resolution)");
    }
    in.gyro_sensitivity_nv_per_dps[i] = *s;
  }
  if (f.gyro_null_codes) {
    std::array<std::int32_t, 3> n{};
    for (std::size_t i = 0; i < 3; ++i) {
      const double q = std::round((*f.gyro_null_codes)[i] * 32768.0);
      if (!(q >= 0) || q > kNullMaxQ15) {
        return error("gyro.null[" + std::to_string(i) + "]", "expected " + kNullRange.text());
      }
      n[i] = static_cast<std::int32_t>(q);
    }
    in.gyro_null_q15 = n;
  }
  in.mounting = to_mounting(f.mounting);
  if (const char* why = mounting_problem(in.mounting)) return error("mounting.matrix", why);
  return in;
}

}  // namespace ahrs::cal
