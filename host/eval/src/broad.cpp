#include "ahrs/eval/broad.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <system_error>

#include "ahrs/est/any_filter.hpp"
#include "ahrs/eval/runner.hpp"

namespace ahrs::eval {
namespace {

constexpr std::array<PublishedResult, 5> kPublished = {{
    {"VQF", {3.03, 2.89, 0.76, 0}},
    {"BasicVQF", {3.59, 3.37, 0.97, 0}},
    {"Madgwick", {5.79, 5.05, 2.54, 0}},
    {"Mahony", {9.22, 8.31, 3.55, 0}},
    {"Fusion", {13.63, 12.59, 3.81, 0}},
}};

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

}  // namespace

std::span<const PublishedResult> published_results() { return kPublished; }

host::Expected<std::vector<std::string>> list_broad_trials(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    return host::Error::at(StatusCode::kNotFound, dir, 0, "",
                           "cannot read directory: " + ec.message());
  }
  std::vector<std::string> paths;
  for (const fs::directory_entry& e : it) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file(ec) && (ends_with(name, ".csv.gz") || ends_with(name, ".csv"))) {
      paths.push_back(e.path().string());
    }
  }
  std::sort(paths.begin(), paths.end());
  if (paths.empty()) {
    return host::Error::at(StatusCode::kNotFound, dir, 0, "", "no trial files (*.csv.gz, *.csv)");
  }
  return paths;
}

host::Expected<BroadTrial> load_broad_trial(const std::string& path) {
  BroadTrial out;
  out.path = path;
  std::string name = std::filesystem::path(path).filename().string();
  for (std::string_view suffix : {".csv.gz", ".csv"}) {
    if (ends_with(name, suffix)) {
      name.resize(name.size() - suffix.size());
      break;
    }
  }
  out.name = name;
  auto data = read_imu_csv(path, {"qw", "qx", "qy", "qz", "valid"});
  if (!data) return data.error();
  out.data = std::move(*data);
  return out;
}

namespace {

/// BROAD's truth of a row, when it counts (valid = 1 and a finite, non-degenerate quaternion).
bool truth_of(const ImuCsvRow& row, Eigen::Quaterniond& gt) {
  const auto& x = row.extra;
  gt = Eigen::Quaterniond(x[BroadTrial::kGtW], x[BroadTrial::kGtX], x[BroadTrial::kGtY],
                          x[BroadTrial::kGtZ]);
  return x[BroadTrial::kValid] == 1.0 && gt.coeffs().allFinite() && gt.norm() > 0.5;
}

/// Scores the output rows `row_of(i)` of a trial.
template <typename RowOf>
void score_rows(const BroadTrial& trial, RowOf&& row_of, TrialScore& out) {
  RmseAccumulator acc;
  for (std::size_t i = 0; i < trial.data.rows.size(); ++i) {
    const AttitudeRow& a = row_of(i);
    Eigen::Quaterniond gt;
    if (!truth_of(trial.data.rows[i], gt)) continue;
    ++out.valid_rows;
    if (!a.valid || !acc.add(attitude_error(a.q, gt))) ++out.missing_est;
  }
  out.rows = trial.data.rows.size();
  out.rmse = acc.result();
}

}  // namespace

host::Expected<TrialScore> score_trial(const BroadTrial& trial, std::string_view filter_name,
                                       const est::FilterConfig& cfg) {
  TrialScore out;
  out.trial = trial.name;
  out.filter = std::string(filter_name);
  if (is_offline(filter_name)) {
    SmootherRunner runner(cfg, NavFrame::kEnu);
    for (const ImuCsvRow& row : trial.data.rows) runner.add(row);
    runner.finish();
    score_rows(
        trial, [&](std::size_t i) -> const AttitudeRow& { return runner.row(i); }, out);
    return out;
  }
  std::optional<est::AnyFilter> filter = est::AnyFilter::make(filter_name, cfg);
  if (!filter) {
    return host::Error{StatusCode::kNotFound,
                       host::unknown_name_message("filter", filter_name, filter_names())};
  }
  FilterRunner runner(std::move(*filter), NavFrame::kEnu);
  score_rows(
      trial, [&](std::size_t i) -> const AttitudeRow& { return runner.step(trial.data.rows[i]); },
      out);
  return out;
}

RmseDeg mean_rmse(std::span<const TrialScore> scores) {
  RmseDeg m;
  if (scores.empty()) {
    m.total = m.heading = m.inclination = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  for (const TrialScore& s : scores) {
    m.total += s.rmse.total;
    m.heading += s.rmse.heading;
    m.inclination += s.rmse.inclination;
    m.samples += s.rmse.samples;
  }
  const double n = static_cast<double>(scores.size());
  m.total /= n;
  m.heading /= n;
  m.inclination /= n;
  return m;
}

}  // namespace ahrs::eval
