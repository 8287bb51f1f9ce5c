#include "ahrs/eval/runner.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace ahrs::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 180.0 / std::numbers::pi;

void put(std::string& out, double v, std::chars_format fmt, int precision) {
  if (!std::isfinite(v)) {
    out += std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    return;
  }
  char buf[48];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v, fmt, precision);
  if (ec != std::errc{}) {
    out += "nan";
    return;
  }
  out.append(buf, ptr);
}

}  // namespace

bool parse_nav_frame(std::string_view s, NavFrame& out) {
  if (s == "ned") {
    out = NavFrame::kNed;
    return true;
  }
  if (s == "enu") {
    out = NavFrame::kEnu;
    return true;
  }
  return false;
}

est::ImuSample to_sample(const ImuCsvRow& in) {
  est::ImuSample s;
  s.t_s = in.t_s;
  s.accel_mps2 = Eigen::Vector3d(in.accel_mps2[0], in.accel_mps2[1], in.accel_mps2[2]);
  s.gyro_radps = Eigen::Vector3d(in.gyro_radps[0], in.gyro_radps[1], in.gyro_radps[2]);
  s.mag_valid = in.has_mag;
  if (in.has_mag) s.mag = Eigen::Vector3d(in.mag[0], in.mag[1], in.mag[2]);
  return s;
}

void fill_row(const est::Estimate& e, NavFrame frame, AttitudeRow& out) {
  double w = e.q_nb.w(), x = e.q_nb.x(), y = e.q_nb.y(), z = e.q_nb.z();
  if (frame == NavFrame::kEnu) {
    // [0, h, h, 0] (x) q in closed form (est::ned_to_enu without its normalisation).
    constexpr double h = 0.70710678118654752440;
    const double w2 = -h * (x + y), x2 = h * (w + z), y2 = h * (w - z), z2 = h * (y - x);
    w = w2;
    x = x2;
    y = y2;
    z = z2;
  }
  if (w < 0.0) {
    w = -w;
    x = -x;
    y = -y;
    z = -z;
  }
  out.q = Eigen::Quaterniond(w, x, y, z);
  // Euler ZYX, paper eqs (5)-(7) with arcsin for pitch. atan2 returns [-pi, pi]; -pi only for a
  // -0.0 numerator, which is the same angle as pi.
  double roll = std::atan2(2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y));
  const double pitch = -std::asin(std::clamp(2.0 * (x * z - w * y), -1.0, 1.0));
  double yaw = std::atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z));
  if (roll <= -std::numbers::pi) roll = std::numbers::pi;
  if (yaw <= -std::numbers::pi) yaw = std::numbers::pi;
  out.euler_deg = Eigen::Vector3d(roll, pitch, yaw) * kDeg;
  out.gyro_bias_radps = e.gyro_bias_radps;
  out.attitude_std_deg = std::sqrt(std::max(0.0, e.attitude_cov_rad2.trace())) * kDeg;
  out.flags = e.flags;
  out.valid = true;
}

namespace {
void set_invalid(AttitudeRow& out) {
  out.q = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
  out.euler_deg.setConstant(kNaN);
  out.gyro_bias_radps.setConstant(kNaN);
  out.attitude_std_deg = kNaN;
}

constexpr std::array<std::string_view, est::Filters::kNames.size() + 1> kAllNames = [] {
  std::array<std::string_view, est::Filters::kNames.size() + 1> a{};
  for (std::size_t i = 0; i < est::Filters::kNames.size(); ++i) a[i] = est::Filters::kNames[i];
  a.back() = est::MekfSmoother::kName;
  return a;
}();
}  // namespace

std::span<const std::string_view> filter_names() { return kAllNames; }

bool is_offline(std::string_view filter_name) { return filter_name == est::MekfSmoother::kName; }

const AttitudeRow& FilterRunner::step(const ImuCsvRow& in) {
  ++stats_.rows;
  out_.t_s = in.t_s;
  out_.used = false;
  if (!in.finite) {
    ++stats_.skipped_rows;
  } else {
    const est::Estimate& e = filter_.update(to_sample(in));
    if (e.flags.sample_rejected) {
      ++stats_.rejected_rows;
    } else {
      out_.used = true;
      if (!in.has_mag) ++stats_.mag_missing_rows;
    }
    if (e.flags.initialised) fill_row(e, frame_, out_);
  }
  if (!out_.valid) set_invalid(out_);
  return out_;
}

void SmootherRunner::add(const ImuCsvRow& in) {
  ++stats_.rows;
  t_s_.push_back(in.t_s);
  if (!in.finite) {
    ++stats_.skipped_rows;
    fed_.push_back(kNotFed);
    return;
  }
  fed_.push_back(static_cast<std::uint32_t>(smoother_.size()));
  const est::Estimate& e = smoother_.add(to_sample(in));
  if (e.flags.sample_rejected) {
    ++stats_.rejected_rows;
  } else if (!in.has_mag) {
    ++stats_.mag_missing_rows;
  }
}

const AttitudeRow& SmootherRunner::row(std::size_t i) {
  out_.t_s = t_s_[i];
  out_.used = false;
  if (i == 0) out_.valid = false;
  if (fed_[i] != kNotFed) {
    const est::Estimate e = smoother_.estimate(fed_[i]);
    out_.used = !e.flags.sample_rejected;
    if (e.flags.initialised) fill_row(e, frame_, out_);
  }
  if (!out_.valid) set_invalid(out_);
  return out_;
}

// ---------------------------------------------------------------------------------------------

AttitudeCsvWriter::~AttitudeCsvWriter() = default;

const char* AttitudeCsvWriter::header() {
  return "t,qw,qx,qy,qz,roll,pitch,yaw,gyro_bias_x,gyro_bias_y,gyro_bias_z,attitude_std_deg,"
         "initialised,at_rest,mag_disturbed,accel_rejected,gated,used";
}

void AttitudeCsvWriter::format(const AttitudeRow& r, std::string& out) {
  // Time: shortest exact form. q: 9 significant digits (~1e-9, far below any sensor's noise).
  // Angles: 6 decimals (1e-6 deg). Bias: 9 significant digits.
  char buf[32];
  if (std::isfinite(r.t_s)) {
    auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, r.t_s);
    out.append(buf, ec == std::errc{} ? ptr : buf);
  } else {
    out += "nan";
  }
  const double q[4] = {r.q.w(), r.q.x(), r.q.y(), r.q.z()};
  for (double v : q) {
    out += ',';
    put(out, v, std::chars_format::general, 9);
  }
  for (int i = 0; i < 3; ++i) {
    out += ',';
    // Written with 6 decimals: an angle that would print as -180.000000 is the same as 180.
    const double a = r.euler_deg[i] < -179.9999995 ? r.euler_deg[i] + 360.0 : r.euler_deg[i];
    put(out, a, std::chars_format::fixed, 6);
  }
  for (int i = 0; i < 3; ++i) {
    out += ',';
    put(out, r.gyro_bias_radps[i], std::chars_format::general, 9);
  }
  out += ',';
  put(out, r.attitude_std_deg, std::chars_format::general, 6);
  const bool bits[6] = {r.flags.initialised,    r.flags.at_rest, r.flags.mag_disturbed,
                        r.flags.accel_rejected, r.flags.gated,   r.used};
  for (bool b : bits) {
    out += ',';
    out += b ? '1' : '0';
  }
}

host::Expected<void> AttitudeCsvWriter::open(const std::string& path) {
  if (auto s = file_.open(path, host::WriteMode::kReplace); !s) return s;
  line_ = header();
  line_ += '\n';
  return file_.write(line_);
}

host::Expected<void> AttitudeCsvWriter::write(const AttitudeRow& row) {
  line_.clear();
  format(row, line_);
  line_ += '\n';
  return file_.write(line_);
}

host::Expected<void> AttitudeCsvWriter::close() { return file_.commit(); }

}  // namespace ahrs::eval
