// Throughput of the $GPADC decoder (and, for scale, the encoder and the CAN reassembler).
//
// The stream is what a board sends at 1 kHz: checked frames with an incrementing counter, codes
// that random-walk around the nulls like a moving sensor, and a status sentence once per
// second. Reads are 4096 bytes, like a serial read() on a busy port. An hour at 1 kHz is
// 3.6 M frames; hour_s in the output is the decode time of that hour at the measured rate.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "ahrs/board_status.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/gpadc.hpp"

namespace {

using namespace ahrs;

constexpr int kFrames = 20000;

std::vector<ahrs::RawSample> make_samples(int n) {
  std::mt19937 rng(42);
  std::normal_distribution<double> step(0.0, 40.0);
  std::vector<ahrs::RawSample> out;
  ahrs::RawSample s;
  s.codes.fill(0x8000);
  for (int i = 0; i < n; ++i) {
    for (auto& c : s.codes) {
      const double v = c + step(rng);
      c = static_cast<std::uint16_t>(v < 0 ? 0 : v > 65535 ? 65535 : v);
    }
    out.push_back(s);
  }
  return out;
}

std::string make_stream(FrameForm form, int n, int& frames) {
  std::string out;
  char buf[kMaxFrameLength > kMaxStatusLength ? kMaxFrameLength : kMaxStatusLength];
  frames = 0;
  BoardStatus st;
  st.sample_rate_hz = 1000;
  const auto samples = make_samples(n);
  for (int i = 0; i < n; ++i) {
    out.append(buf, encode_frame(samples[static_cast<std::size_t>(i)], form,
                                 static_cast<std::uint16_t>(i), buf));
    ++frames;
    if (i % 1000 == 999) {
      st.uptime_s = static_cast<std::uint32_t>(i / 1000);
      st.samples = static_cast<std::uint32_t>(i);
      out.append(buf, encode_status(st, buf));
    }
  }
  return out;
}

void report(benchmark::State& state, const std::string& stream, int frames) {
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(stream.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * frames);
  state.counters["hour_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * frames / 3.6e6,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void bm_decode_feed(benchmark::State& state, FrameForm form) {
  int frames = 0;
  const std::string stream = make_stream(form, kFrames, frames);
  const std::size_t chunk = static_cast<std::size_t>(state.range(0));
  GpadcDecoder dec;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    for (std::size_t at = 0; at < stream.size(); at += chunk) {
      const std::size_t n = std::min(chunk, stream.size() - at);
      dec.feed(std::span<const char>(stream.data() + at, n),
               [&](const Message& m) { sum += m.frame.sample.codes[0] + m.frame.counter; });
    }
  }
  benchmark::DoNotOptimize(sum);
  if (dec.counters().rejected_total() != 0) {
    state.SkipWithError("rejections in a clean stream");
  }
  report(state, stream, frames);
}

void bm_decode_push(benchmark::State& state) {
  int frames = 0;
  const std::string stream = make_stream(FrameForm::kChecked, kFrames, frames);
  GpadcDecoder dec;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    for (char c : stream) {
      if (auto m = dec.push(c)) {
        sum += m->frame.counter;
      }
    }
  }
  benchmark::DoNotOptimize(sum);
  report(state, stream, frames);
}

void bm_encode_checked(benchmark::State& state) {
  const auto samples = make_samples(1024);
  char buf[kMaxFrameLength];
  std::size_t i = 0, bytes = 0;
  for (auto _ : state) {
    bytes +=
        encode_frame(samples[i & 1023], FrameForm::kChecked, static_cast<std::uint16_t>(i), buf);
    ++i;
    benchmark::DoNotOptimize(buf);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void bm_can_reassemble(benchmark::State& state) {
  const auto samples = make_samples(kFrames);
  std::vector<CanFrame> frames;
  for (int i = 0; i < kFrames; ++i) {
    const auto f =
        pack_sample({}, samples[static_cast<std::size_t>(i)], static_cast<std::uint16_t>(i));
    frames.insert(frames.end(), f.begin(), f.end());
  }
  CanReassembler r;
  std::uint64_t sum = 0;
  for (auto _ : state) {
    for (const CanFrame& f : frames) {
      if (auto s = r.push(f)) {
        sum += s->counter;
      }
    }
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kFrames);  // sets
  state.counters["hour_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kFrames / 3.6e6,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

BENCHMARK_CAPTURE(bm_decode_feed, checked, FrameForm::kChecked)->Arg(4096)->Arg(64);
BENCHMARK_CAPTURE(bm_decode_feed, paper, FrameForm::kPaper)->Arg(4096);
BENCHMARK(bm_decode_push);
BENCHMARK(bm_encode_checked);
BENCHMARK(bm_can_reassemble);

}  // namespace

BENCHMARK_MAIN();
