// Replay throughput: the whole host pipeline (log parsing, $GPADC decoding, counter timing,
// fixed-point calibration, the default filter, CSV formatting) on a long raw log at 1 kHz.
//
//   AHRS_BENCH_FRAMES=3600000 build/host-release/tests/bench/replay/bench_replay
// (default 360000 frames = 6 minutes at 1 kHz; 3600000 = one hour). The log is generated once in
// the temp folder. Samples per second are reported as items_per_second.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/io/raw_log.hpp"
#include "ahrs/io/session.hpp"

namespace {

std::size_t frame_count() {
  const char* e = std::getenv("AHRS_BENCH_FRAMES");
  return e != nullptr ? std::strtoull(e, nullptr, 10) : 360000;
}

ahrs::cal::HostCalibration calibration() {
  auto f = ahrs::cal::parse_calibration_toml(
      "version = 1\n[accel]\nmax = [45862, 45888, 45862]\nmin = [19569, 19726, 19542]\n"
      "[mag]\nmax = [45665, 46111, 45678]\nmin = [19346, 19844, 19542]\n"
      "[gyro]\nsensitivity_mv_per_dps = [12.5, 12.5, 12.5]\nnull = [32768, 32768, 32768]\n");
  return *ahrs::cal::HostCalibration::from_file(*f);
}

const std::string& log_path() {
  static const std::string path = [] {
    const std::string p = "/tmp/ahrs_bench_replay_" + std::to_string(frame_count()) + ".log";
    if (std::FILE* f = std::fopen(p.c_str(), "rb")) {
      std::fclose(f);
      return p;
    }
    ahrs::io::RawLogWriter w;
    if (!w.open(p, "source=bench").ok()) std::abort();
    const std::int64_t t0 = 1700000000000000;
    char buf[ahrs::kMaxFrameLength];
    for (std::size_t k = 0; k < frame_count(); ++k) {
      ahrs::RawSample s;
      const auto wobble = static_cast<std::uint16_t>(k * 7919u % 61u);
      s.codes = {32715, 32807,
                 45862, static_cast<std::uint16_t>(32740 + wobble),
                 32768, static_cast<std::uint16_t>(32790 - wobble),
                 25000, 32977,
                 26000};
      const std::size_t n =
          ahrs::encode_frame(s, ahrs::FrameForm::kChecked, static_cast<std::uint16_t>(k), buf);
      // One read per frame, 1 ms apart: the worst case (most lines per sample).
      if (!w.write(t0 + static_cast<std::int64_t>(k) * 1000, std::span<const char>(buf, n)).ok()) {
        std::abort();
      }
    }
    return p;
  }();
  return path;
}

void replay(benchmark::State& state, const char* filter, bool csv) {
  const std::string& path = log_path();
  std::uint64_t samples = 0;
  for (auto _ : state) {
    ahrs::io::SessionConfig cfg;
    cfg.input = ahrs::io::InputKind::kLog;
    cfg.device = path;
    cfg.pipeline.calibration = calibration();
    cfg.pipeline.filter = filter;
    cfg.pipeline.rate_hz = 1000;
    cfg.status_interval_s = 0;
    cfg.out_path = csv ? "/dev/null" : "";
    cfg.line_buffered = false;
    auto opened = ahrs::io::Session::open(cfg);
    if (!opened) {
      state.SkipWithError(opened.message().c_str());
      return;
    }
    auto& s = *opened;
    while (s->step(100).ok()) {
    }
    if (auto f = s->finish(); !f) state.SkipWithError(f.message().c_str());
    samples += s->pipeline().stats().samples;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}

void BM_ReplayRawLogMekfCsv(benchmark::State& s) { replay(s, "mekf", true); }
void BM_ReplayRawLogMekfNoOutput(benchmark::State& s) { replay(s, "mekf", false); }
void BM_ReplayRawLogGyroNoOutput(benchmark::State& s) { replay(s, "gyro", false); }

BENCHMARK(BM_ReplayRawLogMekfCsv)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ReplayRawLogMekfNoOutput)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ReplayRawLogGyroNoOutput)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
