// Evaluation on the BROAD trials (../shared/data/broad/README.md): run filters over each trial and
// score them with BROAD's metric (broad_metric.hpp), estimate and truth both sensor-to-ENU.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/est/types.hpp"
#include "ahrs/eval/broad_metric.hpp"
#include "ahrs/eval/imu_csv.hpp"
#include "ahrs/host/expected.hpp"

namespace ahrs::eval {

/// Published mean RMSEs over the ten trials (BROAD README; the README gives only the means).
struct PublishedResult {
  std::string_view filter;
  RmseDeg mean;
};
/// VQF, BasicVQF, Madgwick, Mahony, Fusion, in that order.
std::span<const PublishedResult> published_results();

/// One trial file loaded in memory: the IMU rows with the ground truth columns qw, qx, qy, qz,
/// valid in ImuCsvRow::extra (indices kGtW..kValid).
struct BroadTrial {
  static constexpr std::size_t kGtW = 0, kGtX = 1, kGtY = 2, kGtZ = 3, kValid = 4;
  std::string name;  ///< file name without ".csv.gz" / ".csv"
  std::string path;
  ImuCsvFile data;
};

/// The trial files in `dir` (*.csv.gz and *.csv), sorted by name. kNotFound when the directory
/// cannot be read or holds none ("DIR: cannot read directory: ...", "DIR: no trial files ...").
host::Expected<std::vector<std::string>> list_broad_trials(const std::string& dir);

/// Loads one trial (IMU columns and ground truth). Errors are read_imu_csv()'s, "FILE:LINE: what".
host::Expected<BroadTrial> load_broad_trial(const std::string& path);

/// Result of one filter on one trial.
struct TrialScore {
  std::string trial;
  std::string filter;
  RmseDeg rmse;                 ///< over valid rows with finite truth and a finite estimate
  std::size_t valid_rows = 0;   ///< rows with valid = 1 and finite ground truth
  std::size_t missing_est = 0;  ///< of those, rows without an estimate (counted as refused)
  std::size_t rows = 0;         ///< all rows
};

/// Runs filter `filter_name` (any of filter_names(), runner.hpp; NED internally, converted to
/// ENU) over `trial` and scores it. kNotFound for an unknown filter name ("unknown filter 'x'
/// (valid: ...)").
host::Expected<TrialScore> score_trial(const BroadTrial& trial, std::string_view filter_name,
                                       const est::FilterConfig& cfg);

/// Plain mean of the trials' RMSEs (BROAD's group figure). NaN when `scores` is empty.
RmseDeg mean_rmse(std::span<const TrialScore> scores);

}  // namespace ahrs::eval
