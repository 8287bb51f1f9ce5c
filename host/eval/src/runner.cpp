#include "ahrs/eval/runner.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "ahrs/est/frames.hpp"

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

void FilterRunner::refresh_from_estimate() {
  const est::Estimate& e = filter_.estimate();
  Eigen::Quaterniond q = e.q_nb.normalized();
  if (frame_ == NavFrame::kEnu) q = est::ned_to_enu(q);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  out_.q = q;
  out_.euler_deg = est::euler_zyx(q) * kDeg;
  out_.gyro_bias_radps = e.gyro_bias_radps;
  out_.attitude_std_deg = std::sqrt(std::max(0.0, e.attitude_cov_rad2.trace())) * kDeg;
  out_.flags = e.flags;
  out_.valid = true;
}

const AttitudeRow& FilterRunner::step(const ImuCsvRow& in) {
  ++stats_.rows;
  out_.t_s = in.t_s;
  out_.used = false;
  if (!in.finite) {
    ++stats_.skipped_rows;
  } else {
    est::ImuSample s;
    s.t_s = in.t_s;
    s.accel_mps2 = Eigen::Vector3d(in.accel_mps2[0], in.accel_mps2[1], in.accel_mps2[2]);
    s.gyro_radps = Eigen::Vector3d(in.gyro_radps[0], in.gyro_radps[1], in.gyro_radps[2]);
    s.mag_valid = in.has_mag;
    if (in.has_mag) {
      s.mag = Eigen::Vector3d(in.mag[0], in.mag[1], in.mag[2]);
    } else {
      s.mag.setZero();
    }
    const est::Estimate& e = filter_.update(s);
    if (e.flags.sample_rejected) {
      ++stats_.rejected_rows;
    } else {
      out_.used = true;
      if (!in.has_mag) ++stats_.mag_missing_rows;
    }
    if (e.flags.initialised) refresh_from_estimate();
  }
  if (!out_.valid) {
    out_.q = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
    out_.euler_deg.setConstant(kNaN);
    out_.gyro_bias_radps.setConstant(kNaN);
    out_.attitude_std_deg = kNaN;
  }
  return out_;
}

// ---------------------------------------------------------------------------------------------

AttitudeCsvWriter::~AttitudeCsvWriter() { (void)close(); }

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
    put(out, r.euler_deg[i], std::chars_format::fixed, 6);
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

Status AttitudeCsvWriter::open(const std::string& path) {
  path_ = path;
  error_.clear();
  if (path == "-") {
    file_ = stdout;
    is_stdout_ = true;
  } else {
    file_ = std::fopen(path.c_str(), "wb");
    is_stdout_ = false;
    if (file_ == nullptr) {
      error_ = path + ": cannot create: " + std::strerror(errno);
      return StatusCode::kUnavailable;
    }
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 16);
  }
  line_ = header();
  line_ += '\n';
  if (std::fwrite(line_.data(), 1, line_.size(), file_) != line_.size()) {
    error_ = path + ": write failed: " + std::strerror(errno);
    return StatusCode::kUnavailable;
  }
  return Status::Ok();
}

Status AttitudeCsvWriter::write(const AttitudeRow& row) {
  if (file_ == nullptr) {
    error_ = path_ + ": not open";
    return StatusCode::kFailedPrecondition;
  }
  line_.clear();
  format(row, line_);
  line_ += '\n';
  if (std::fwrite(line_.data(), 1, line_.size(), file_) != line_.size()) {
    error_ =
        (is_stdout_ ? std::string("stdout") : path_) + ": write failed: " + std::strerror(errno);
    return StatusCode::kUnavailable;
  }
  return Status::Ok();
}

Status AttitudeCsvWriter::close() {
  if (file_ == nullptr) return Status::Ok();
  bool ok = std::fflush(file_) == 0;
  if (!is_stdout_) ok = (std::fclose(file_) == 0) && ok;
  file_ = nullptr;
  if (!ok) {
    error_ =
        (is_stdout_ ? std::string("stdout") : path_) + ": write failed: " + std::strerror(errno);
    return StatusCode::kUnavailable;
  }
  return Status::Ok();
}

}  // namespace ahrs::eval
