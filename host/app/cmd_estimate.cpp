// `ahrs estimate`: the one fixed interface (outside tools call it: its flags and file
// formats do not change).
//   ahrs estimate --imu-csv IN.csv [--filter NAME] [--frame ned|enu] --out OUT.csv
// Input format: ahrs/eval/imu_csv.hpp. Output columns: ahrs/eval/runner.hpp (AttitudeCsvWriter).
// Exit codes: 0 ok; 1 bad or unreadable input file (message names FILE:LINE); 2 bad argument
// value, or an output that is the same file as the input; 3 output cannot be written (an existing
// output file is then left as it was); CLI11's own codes (>100) for malformed command lines.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "ahrs/est/any_filter.hpp"
#include "ahrs/est/filter_params.hpp"
#include "ahrs/eval/imu_csv.hpp"
#include "ahrs/eval/runner.hpp"
#include "ahrs/host/output_file.hpp"
#include "commands.hpp"

namespace ahrs::app {
namespace {

struct EstimateOptions {
  std::string imu_csv;
  std::string filter{est::AnyFilter::kDefaultName};
  std::string frame = "ned";
  std::string out;
  double declination_deg = 0.0;
  bool quiet = false;
};

constexpr Failure fail{"estimate"};

/// The time column in seconds, or a unit mistake: an IMU samples faster than 1 Hz, so a median
/// step of kMaxPlausibleStep_s or more over the first kSteps steps is milliseconds (or
/// microseconds) taken for seconds, which would give a gap and a re-initialisation per row.
class TimeUnitCheck {
 public:
  static constexpr std::size_t kSteps = 16;
  static constexpr double kMaxPlausibleStep_s = 1.0;

  /// Empty while plausible; else the message (checked once kSteps steps are in, or at the end).
  std::string add(double t_s, bool at_end) {
    if (!at_end && std::isfinite(t_s)) {
      if (have_last_ && steps_.size() < kSteps) steps_.push_back(t_s - last_t_s_);
      last_t_s_ = t_s;
      have_last_ = true;
    }
    if (checked_ || (steps_.size() < kSteps && !at_end) || steps_.size() < 2) return {};
    checked_ = true;
    std::vector<double> sorted = steps_;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median_s = sorted[sorted.size() / 2];
    if (median_s < kMaxPlausibleStep_s) return {};
    char what[200];
    std::snprintf(what, sizeof what,
                  "the median time step of the first %zu rows is %g s: the time column looks "
                  "like milliseconds or microseconds; t must be in seconds",
                  steps_.size() + 1, median_s);
    return what;
  }

 private:
  std::vector<double> steps_;
  double last_t_s_ = 0.0;
  bool have_last_ = false;
  bool checked_ = false;
};

/// Reads every row into `on_row`; a bad input (or a time column not in seconds) drops the
/// output (an existing file of that name stays as it was) and fails (1).
template <typename OnRow>
void read_rows(const std::string& path, eval::ImuCsvReader& reader, eval::AttitudeCsvWriter& writer,
               OnRow&& on_row) {
  eval::ImuCsvRow row;
  TimeUnitCheck unit;
  std::size_t rows = 0;
  while (true) {
    host::Expected<bool> got = reader.next(row);
    if (!got) {
      writer.abandon();
      fail(1, got.error());
    }
    const std::string bad_unit = unit.add(row.t_s, !*got);
    if (!bad_unit.empty()) {
      writer.abandon();
      fail(1, host::Error::at(StatusCode::kInvalidArgument, path, rows + 1, "", bad_unit));
    }
    if (!*got) return;
    ++rows;
    on_row(row);
  }
}

void print_summary(const EstimateOptions& o, const eval::ImuCsvReader& reader,
                   const eval::RunStats& s, const est::Counters& c) {
  if (o.quiet) return;
  std::fprintf(stderr,
               "ahrs estimate: %s: %zu rows (%s) -> %s, filter %s, frame %s; %zu non-finite "
               "rows skipped, %zu rejected by the filter (%llu out of physical range), %zu "
               "without magnetometer; %llu re-initialisations, %llu gaps\n",
               o.imu_csv.c_str(), s.rows, reader.file_has_mag() ? "9-axis" : "6-axis",
               o.out == "-" ? "stdout" : o.out.c_str(), o.filter.c_str(), o.frame.c_str(),
               s.skipped_rows, s.rejected_rows, static_cast<unsigned long long>(c.rejected_range),
               s.mag_missing_rows, static_cast<unsigned long long>(c.reinitialisations),
               static_cast<unsigned long long>(c.gaps));
}

void run_estimate(const EstimateOptions& o) {
  eval::NavFrame frame{};
  if (!eval::parse_nav_frame(o.frame, frame)) {
    fail(2, "--frame: '" + o.frame + "' is not ned or enu");
  }
  est::FilterConfig cfg;
  cfg.declination_rad = o.declination_deg * std::numbers::pi / 180.0;
  require_filter_name(fail, "--filter", o.filter, FilterSet::kWithOffline);

  const host::FileUse files[] = {{"--imu-csv", o.imu_csv, false}, {"--out", o.out, true}};
  if (auto s = host::check_distinct_files(files); !s) fail(2, s.error());
  eval::ImuCsvReader reader;
  if (auto s = reader.open(o.imu_csv); !s) fail(1, s.error());
  // The output is written beside its target and renamed into place only when complete.
  eval::AttitudeCsvWriter writer;
  if (auto s = writer.open(o.out); !s) fail(3, s.error());
  const auto write = [&](const eval::AttitudeRow& r) {
    if (auto s = writer.write(r); !s) fail(3, s.error());
  };

  if (eval::is_offline(o.filter)) {
    // The smoother needs the whole file before its first output row.
    eval::SmootherRunner runner(cfg, frame);
    read_rows(o.imu_csv, reader, writer, [&](const eval::ImuCsvRow& row) { runner.add(row); });
    runner.finish();
    for (std::size_t i = 0; i < runner.rows(); ++i) write(runner.row(i));
    if (auto s = writer.close(); !s) fail(3, s.error());
    print_summary(o, reader, runner.stats(), runner.counters());
    return;
  }
  eval::FilterRunner runner(*est::AnyFilter::make(o.filter, cfg), frame);
  read_rows(o.imu_csv, reader, writer,
            [&](const eval::ImuCsvRow& row) { write(runner.step(row)); });
  if (auto s = writer.close(); !s) fail(3, s.error());
  print_summary(o, reader, runner.stats(), runner.filter().counters());
}

}  // namespace

void add_estimate_command(CLI::App& app) {
  auto opts = std::make_shared<EstimateOptions>();
  auto* cmd = app.add_subcommand(
      "estimate",
      "Run a filter over an IMU CSV file (t, ax ay az [m/s^2], gx gy gz [rad/s], optional mx my "
      "mz; .csv.gz accepted) and write one attitude row per input row");
  cmd->add_option("--imu-csv", opts->imu_csv, "Input IMU CSV file (.csv or .csv.gz)")->required();
  std::string filter_help = "Filter: ";
  for (std::string_view n : eval::filter_names()) {
    filter_help += std::string(n) + (n == est::AnyFilter::kDefaultName ? " (default) " : " ");
  }
  filter_help += "(mekf-smooth: offline forward-backward smoother, reads the whole file first)";
  cmd->add_option("--filter", opts->filter, filter_help);
  cmd->add_option("--frame", opts->frame,
                  "Navigation frame of the output quaternion and angles: ned (default) or enu");
  cmd->add_option("--out", opts->out, "Output CSV file ('-' for stdout)")->required();
  // The range of the config key filter.declination_deg, from the estimator's one descriptor.
  const auto decl =
      std::find_if(std::begin(est::kFilterParams), std::end(est::kFilterParams),
                   [](const est::FilterParam& p) { return p.key == "declination_deg"; });
  cmd->add_option("--declination-deg", opts->declination_deg,
                  "Magnetic declination, degrees east positive (default 0)")
      ->check(finite_range(decl->lo, decl->hi));
  cmd->add_flag("--quiet,-q", opts->quiet, "No summary on stderr");
  cmd->callback([opts] { run_estimate(*opts); });
}

}  // namespace ahrs::app
