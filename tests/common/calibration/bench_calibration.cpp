// Speed of the fixed-point calibration (measured, not asserted): one sample set of nine codes
// through calibrate(), and the host path with the double corrections is in host/cal.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "ahrs/calibration.hpp"

namespace {

ahrs::Calibration make_calibration() {
  ahrs::CalibrationInput in;
  in.accel_max = {40000, 40500, 39800};
  in.accel_min = {24000, 24300, 25000};
  in.mag_max = {36000, 36500, 37000};
  in.mag_min = {30000, 29800, 28000};
  in.gyro_sensitivity_nv_per_dps = {670'000, 700'000, 650'000};
  in.gyro_null_q15 = std::array<std::int32_t, 3>{32768 << 15, 32760 << 15, 32770 << 15};
  in.mounting.matrix = {{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}};
  return *ahrs::compute_calibration(in);
}

void BM_Calibrate(benchmark::State& state) {
  const ahrs::Calibration cal = make_calibration();
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> code(1, 65534);
  std::vector<ahrs::RawSample> samples(1024);
  for (auto& s : samples) {
    for (auto& c : s.codes) c = static_cast<std::uint16_t>(code(rng));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    ahrs::CalibratedSample out = ahrs::calibrate(cal, samples[i++ & 1023]);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Calibrate);

void BM_ComputeCalibration(benchmark::State& state) {
  ahrs::CalibrationInput in;
  in.accel_max = {40000, 40500, 39800};
  in.accel_min = {24000, 24300, 25000};
  in.mag_max = {36000, 36500, 37000};
  in.mag_min = {30000, 29800, 28000};
  in.gyro_sensitivity_nv_per_dps = {670'000, 700'000, 650'000};
  for (auto _ : state) {
    auto c = ahrs::compute_calibration(in);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_ComputeCalibration);

}  // namespace

BENCHMARK_MAIN();
