// Per-sample cost of each filter on BROAD trial 01 (9-axis, 285.7 Hz), samples preloaded, and of
// the per-row output path of `ahrs estimate` (FilterRunner::step: the row's conversion, the
// filter, the ENU quaternion and Euler angles of the row; the CSV text is not included).
//   build/<dir>/tests/bench/estimator/bench_estimator --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true
//  - update/<f>:  one bare update() per iteration; the filter restarts at the end of the trial.
//  - runner/<f>:  one FilterRunner::step() per iteration, frame ENU. runner - update = the per-row
//                 output overhead.
//  - fill_row:    the row's quaternion conversion and Euler angles alone.
//  - euler_trig:  the two atan2 and the asin of those Euler angles alone (the floor of a row).
//  - mekf-smooth: the whole trial through the offline smoother (forward, backward, fusion) and
//                 SmootherRunner's rows per iteration; items = samples, so the reported time per
//                 item is the per-sample cost.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "ahrs/eval/broad.hpp"
#include "ahrs/eval/runner.hpp"

using namespace ahrs;

namespace {

const eval::BroadTrial& trial() {
  static const eval::BroadTrial t = [] {
    const std::string dir = std::string(AHRS_SOURCE_DIR) + "/../shared/data/broad";
    const auto paths = eval::list_broad_trials(dir);
    if (!paths) return eval::BroadTrial{};
    auto tr = eval::load_broad_trial(paths->front());
    return tr ? std::move(*tr) : eval::BroadTrial{};
  }();
  return t;
}

const std::vector<est::ImuSample>& samples() {
  static const std::vector<est::ImuSample> s = [] {
    std::vector<est::ImuSample> out;
    for (const eval::ImuCsvRow& r : trial().data.rows) out.push_back(eval::to_sample(r));
    return out;
  }();
  return s;
}

template <typename Filter>
void update(benchmark::State& state) {
  const auto& s = samples();
  if (s.empty()) {
    state.SkipWithError("BROAD data not found");
    return;
  }
  Filter f{est::FilterConfig{}};
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(s[i]).q_nb);
    if (++i == s.size()) {
      i = 0;
      f.reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void runner(benchmark::State& state, std::string_view name) {
  const auto& rows = trial().data.rows;
  if (rows.empty()) {
    state.SkipWithError("BROAD data not found");
    return;
  }
  auto make = [&] { return eval::FilterRunner(*est::AnyFilter::make(name), eval::NavFrame::kEnu); };
  eval::FilterRunner r = make();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.step(rows[i]).euler_deg);
    if (++i == rows.size()) {
      i = 0;
      r = make();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void fill_row(benchmark::State& state) {
  est::Estimate e;
  e.q_nb = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized();
  e.flags.initialised = true;
  eval::AttitudeRow row;
  double k = 0.0;
  for (auto _ : state) {
    e.q_nb.x() = 0.1 + 1e-9 * k;  // a new input each time
    k += 1.0;
    eval::fill_row(e, eval::NavFrame::kEnu, row);
    benchmark::DoNotOptimize(row.euler_deg);
  }
  state.SetItemsProcessed(state.iterations());
}

/// The floor of any row with Euler angles: the two atan2 and the asin of ZYX alone, on the same
/// varying input as fill_row.
void euler_trig(benchmark::State& state) {
  double k = 0.0;
  for (auto _ : state) {
    const double x = 0.1 + 1e-9 * k, y = -0.3, z = 0.2, w = 0.9;
    k += 1.0;
    double a = std::atan2(2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y));
    double b = std::asin(std::clamp(2.0 * (x * z - w * y), -1.0, 1.0));
    double c = std::atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z));
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}

void smoother(benchmark::State& state) {
  const auto& rows = trial().data.rows;
  if (rows.empty()) {
    state.SkipWithError("BROAD data not found");
    return;
  }
  for (auto _ : state) {
    eval::SmootherRunner r(est::FilterConfig{}, eval::NavFrame::kEnu);
    for (const eval::ImuCsvRow& row : rows) r.add(row);
    r.finish();
    for (std::size_t i = 0; i < r.rows(); ++i) benchmark::DoNotOptimize(r.row(i).euler_deg);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(rows.size()));
}

}  // namespace

BENCHMARK(update<est::MekfFilter>)->Name("update/mekf");
BENCHMARK(update<est::PaperFilter>)->Name("update/paper");
BENCHMARK(update<est::GyroFilter>)->Name("update/gyro");
BENCHMARK_CAPTURE(runner, mekf, "mekf")->Name("runner/mekf");
BENCHMARK_CAPTURE(runner, paper, "paper")->Name("runner/paper");
BENCHMARK_CAPTURE(runner, gyro, "gyro")->Name("runner/gyro");
BENCHMARK(fill_row)->Name("fill_row");
BENCHMARK(euler_trig)->Name("euler_trig");
BENCHMARK(smoother)->Name("mekf-smooth")->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
