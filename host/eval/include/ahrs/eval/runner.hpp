// Running a filter over IMU CSV rows: the glue between the IMU CSV reader (imu_csv.hpp) and the
// estimator, used by `ahrs estimate`, `ahrs eval` and the replay tests.
//
// One output row per input row, in order (the fixed interface of `ahrs estimate`):
//  - a finite row is fed to the filter (a row without finite magnetometer fields as a 6-axis
//    sample) and the output is the filter's estimate after it;
//  - a non-finite row (t, accel or gyro empty / NaN / inf) is NOT fed; its output row carries the
//    previous estimate with `used = 0` (NaN attitude if there is no estimate yet);
//  - a row the filter itself refused (flag sample_rejected) also has `used = 0`.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdio>
#include <string>
#include <string_view>

#include "ahrs/est/filters.hpp"
#include "ahrs/eval/imu_csv.hpp"

namespace ahrs::eval {

/// Navigation frame of the output attitude.
enum class NavFrame { kNed, kEnu };

/// Parses "ned" / "enu"; false for anything else.
bool parse_nav_frame(std::string_view s, NavFrame& out);

/// One output row.
struct AttitudeRow {
  double t_s = 0.0;                                           ///< the input row's t
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();      ///< sensor -> nav frame, w >= 0
  Eigen::Vector3d euler_deg = Eigen::Vector3d::Zero();        ///< roll, pitch, yaw (ZYX) of q, deg
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();  ///< body frame
  double attitude_std_deg = 0.0;  ///< sqrt(trace) of the attitude error covariance, deg
  est::Flags flags;               ///< of the last sample fed
  bool used = false;              ///< this input row was fed to the filter and accepted
  bool valid = false;             ///< an estimate exists (false: attitude fields are NaN)
};

/// Counters of one run.
struct RunStats {
  std::size_t rows = 0;              ///< input rows = output rows
  std::size_t skipped_rows = 0;      ///< non-finite rows, not fed
  std::size_t rejected_rows = 0;     ///< fed but refused by the filter
  std::size_t mag_missing_rows = 0;  ///< fed as 6-axis because the mag fields were not finite
};

/// Feeds rows one at a time to a filter and produces the output row for each.
class FilterRunner {
 public:
  FilterRunner(est::AnyFilter filter, NavFrame frame) : filter_(std::move(filter)), frame_(frame) {}

  /// The output row for input `in`; no allocation.
  const AttitudeRow& step(const ImuCsvRow& in);

  [[nodiscard]] const RunStats& stats() const { return stats_; }
  [[nodiscard]] const est::AnyFilter& filter() const { return filter_; }

 private:
  void refresh_from_estimate();
  est::AnyFilter filter_;
  NavFrame frame_;
  AttitudeRow out_;
  RunStats stats_;
};

/// The output CSV of `ahrs estimate`. Columns (header line first):
///   t, qw, qx, qy, qz               q sensor -> nav frame (scalar first, Hamilton, w >= 0)
///   roll, pitch, yaw                ZYX Euler angles of q, degrees, yaw in (-180, 180]
///   gyro_bias_x, _y, _z             estimated gyro bias, sensor frame, rad/s (0 for paper, gyro)
///   attitude_std_deg                sqrt(trace(attitude covariance)), degrees
///   initialised, at_rest, mag_disturbed, accel_rejected, gated    filter flags, 0/1
///   used                            1: this row was fed to the filter and accepted
/// Non-finite values are written "nan". Numbers are locale independent.
class AttitudeCsvWriter {
 public:
  AttitudeCsvWriter() = default;
  ~AttitudeCsvWriter();
  AttitudeCsvWriter(const AttitudeCsvWriter&) = delete;
  AttitudeCsvWriter& operator=(const AttitudeCsvWriter&) = delete;

  /// "-" writes to stdout. Writes the header.
  Status open(const std::string& path);
  Status write(const AttitudeRow& row);
  Status close();
  [[nodiscard]] const std::string& error() const { return error_; }

  /// The header line, without newline.
  static const char* header();
  /// Formats one row (without newline) onto `out`.
  static void format(const AttitudeRow& row, std::string& out);

 private:
  std::FILE* file_ = nullptr;
  bool is_stdout_ = false;
  std::string path_;
  std::string line_;
  std::string error_;
};

}  // namespace ahrs::eval
