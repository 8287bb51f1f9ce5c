// Per-sample time of each filter on BROAD trial 01 (9-axis, 285.7 Hz), samples preloaded.
//   build/<dir>/tests/bench/estimator/bench_estimator --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true
// Each iteration is one update(); the filter runs through the trial and restarts at its end.
#include <benchmark/benchmark.h>

#include "broad_data.hpp"

using namespace ahrs::est;

namespace {
const sim::BroadTrial& trial() {
  static const sim::BroadTrial t = [] {
    sim::BroadTrial tr;
    const auto files = sim::broad_files();
    if (!files.empty()) sim::read_broad(files.front(), tr);
    return tr;
  }();
  return t;
}

template <typename Filter>
void run_filter(benchmark::State& state) {
  const auto& samples = trial().samples;
  if (samples.empty()) {
    state.SkipWithError("BROAD data not found");
    return;
  }
  Filter f{FilterConfig{}};
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(samples[i]).q_nb);
    if (++i == samples.size()) {
      i = 0;
      f.reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void any_filter(benchmark::State& state, std::string_view name) {
  const auto& samples = trial().samples;
  if (samples.empty()) {
    state.SkipWithError("BROAD data not found");
    return;
  }
  AnyFilter f = *AnyFilter::make(name);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(samples[i]).q_nb);
    if (++i == samples.size()) {
      i = 0;
      f.reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
}  // namespace

BENCHMARK(run_filter<MekfFilter>)->Name("mekf");
BENCHMARK(run_filter<PaperFilter>)->Name("paper");
BENCHMARK(run_filter<GyroFilter>)->Name("gyro");
BENCHMARK_CAPTURE(any_filter, mekf, "mekf")->Name("AnyFilter/mekf");
BENCHMARK_CAPTURE(any_filter, paper, "paper")->Name("AnyFilter/paper");
BENCHMARK_MAIN();
