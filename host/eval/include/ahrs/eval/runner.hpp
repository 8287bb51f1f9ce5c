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
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/est/any_filter.hpp"
#include "ahrs/est/mekf_smoother.hpp"
#include "ahrs/eval/imu_csv.hpp"
#include "ahrs/host/expected.hpp"
#include "ahrs/host/output_file.hpp"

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

/// The sample a finite row feeds to a filter (a row without finite magnetometer fields as a
/// 6-axis sample).
est::ImuSample to_sample(const ImuCsvRow& in);

/// Fills the attitude fields of `out` from a filter estimate: q in `frame` with w >= 0, Euler
/// angles of it in degrees with yaw and roll in (-180, 180], bias, attitude std, flags; `valid`.
/// Estimate::q_nb is unit (every filter normalises it), so nothing is normalised here.
void fill_row(const est::Estimate& e, NavFrame frame, AttitudeRow& out);

/// Feeds rows one at a time to a causal filter and produces the output row for each.
class FilterRunner {
 public:
  FilterRunner(est::AnyFilter filter, NavFrame frame) : filter_(std::move(filter)), frame_(frame) {}

  /// The output row for input `in`; no allocation.
  const AttitudeRow& step(const ImuCsvRow& in);

  [[nodiscard]] const RunStats& stats() const { return stats_; }
  [[nodiscard]] const est::AnyFilter& filter() const { return filter_; }

 private:
  est::AnyFilter filter_;
  NavFrame frame_;
  AttitudeRow out_;
  RunStats stats_;
};

/// The offline smoother (`mekf-smooth`) over a whole file: add() every row, finish(), then row(i)
/// in order. The same output rules as FilterRunner (non-finite rows are not fed and carry the
/// previous estimate with used = 0). Memory: est::MekfSmoother::kBytesPerSample per fed row plus
/// kBytesPerRow per row.
class SmootherRunner {
 public:
  static constexpr std::size_t kBytesPerRow = sizeof(double) + sizeof(std::uint32_t);

  SmootherRunner(const est::FilterConfig& cfg, NavFrame frame) : smoother_(cfg), frame_(frame) {}

  void add(const ImuCsvRow& in);
  /// The backward pass; call once after the last add().
  void finish() { smoother_.smooth(); }
  [[nodiscard]] std::size_t rows() const { return t_s_.size(); }
  /// The output row for the i-th row added (i in order; valid until the next call).
  const AttitudeRow& row(std::size_t i);

  [[nodiscard]] const RunStats& stats() const { return stats_; }
  [[nodiscard]] const est::Counters& counters() const { return smoother_.counters(); }

 private:
  static constexpr std::uint32_t kNotFed = 0xFFFFFFFFu;
  est::MekfSmoother smoother_;
  NavFrame frame_;
  std::vector<double> t_s_;         // each row's t
  std::vector<std::uint32_t> fed_;  // each row's index in the smoother, kNotFed if not fed
  AttitudeRow out_;
  RunStats stats_;
};

/// Names `ahrs estimate` and `ahrs eval` accept: every AnyFilter name, then "mekf-smooth".
std::span<const std::string_view> filter_names();
/// True for the offline smoother's name.
bool is_offline(std::string_view filter_name);

/// The output CSV of `ahrs estimate`. Columns (header line first):
///   t, qw, qx, qy, qz               q sensor -> nav frame (scalar first, Hamilton, w >= 0)
///   roll, pitch, yaw                ZYX Euler angles of q, degrees, roll and yaw in (-180, 180]
///                                   (a value that rounds to -180 is written 180)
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

  /// "-" writes to stdout. Writes the header. The file is written beside the target and
  /// renamed into place by close() (host::OutputFile, kReplace): without a successful close()
  /// (a bad input, a write error) an existing file of that name is left as it was.
  /// Errors name the path ("stdout" for "-"): "PATH: cannot create: REASON" (kUnavailable),
  /// "PATH: write failed: REASON" (kDataLoss), "PATH: not open" (kFailedPrecondition).
  host::Expected<void> open(const std::string& path);
  host::Expected<void> write(const AttitudeRow& row);
  /// Commits the file (renames it into place).
  host::Expected<void> close();
  /// Drops what was written; an existing file of that name stays as it was.
  void abandon() { file_.abandon(); }

  /// The header line, without newline.
  static const char* header();
  /// Formats one row (without newline) onto `out`.
  static void format(const AttitudeRow& row, std::string& out);

 private:
  host::OutputFile file_;
  std::string line_;
};

}  // namespace ahrs::eval
