// A timing model of the STM32F405 board at 1 kHz and 921600 baud (defect 3 of the firmware
// review): the real app (sampling, encoding, queueing, whole-frame drops) on fakes, with the
// chip's timing modelled around it. Every figure here is DERIVED, not measured on a board:
//
//  - a byte on the line takes 10 bits / 921600 baud = 10.85 us; USART2 holds one byte in its
//    shift register and one in DR (TXE: DR empty), so the line idles once both are empty;
//  - a sample tick reads 29 SPI bytes (two ADS8344 bursts, 6 + 3 conversions) at 1.3125 MHz:
//    176.8 us on the wire. Polled, the CPU spends that plus ~0.3 us per byte in the TIM2
//    interrupt: 185.5 us. With SPI DMA the CPU only starts and finishes the two bursts: three
//    short interrupts, about 10 us;
//  - TIM2 (priority 1) preempts USART2 (priority 2): while the tick runs, the TXE interrupt
//    cannot refill DR. With TX DMA (DMA1 stream 6) the DMA controller refills it regardless;
//  - the app's poll() runs when the tick's interrupt is over; it encodes and writes frames into
//    the 1 KiB TX ring if they fit, else drops them whole (counted).
//
// The old design (TXE interrupt + polled SPI) loses ~8 % of the frames; the one the image now
// has (TX DMA + SPI DMA) sustains 1000 frames per second. In QEMU the image runs the same app at
// 1 kHz without a drop (stm32_qemu_adc_*), but QEMU models neither baud rate nor DMA, so the
// line rate can only be shown here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <vector>

#include "app_fixture.hpp"

namespace ahrs {
namespace {

using test::FakeBoard;

constexpr std::uint64_t kNsPerUs = 1000;
constexpr std::uint64_t kTickNs = 1'000'000;  // 1 kHz
constexpr std::uint64_t kByteNs = 10'850;     // 10 bits at 921600 baud
constexpr std::uint64_t kPolledTickNs = 185'500;
constexpr std::uint64_t kDmaTickNs = 10'000;
constexpr std::size_t kTxRingBytes = 1024;  // Usart2::kTxCapacity

struct Design {
  bool tx_dma;
  std::uint64_t tick_cpu_ns;  // time the sample interrupt keeps the CPU
};

/// USART2 with its TX ring, DR and shift register, bytes time-stamped as they move. The ring
/// feeds DR: by DMA at once, by the TXE interrupt only outside the sample interrupt.
class UartLineModel final : public hal::ByteWriter {
 public:
  explicit UartLineModel(Design d) : design_(d) {}

  void set_now(std::uint64_t t_ns) { now_ns_ = t_ns; }
  void set_isr(std::uint64_t from_ns, std::uint64_t to_ns) {
    isr_from_ns_ = from_ns;
    isr_to_ns_ = to_ns;
  }
  /// Moves bytes up to `t_ns`: a byte enters DR when DR is free (the previous one went to the
  /// shift register), it is in the ring, and the feeder may run; it starts on the wire when the
  /// shift register is free.
  void advance(std::uint64_t t_ns) {
    while (!ring_.empty()) {
      std::uint64_t d = std::max({dr_free_ns_, ring_.front().written_ns});
      if (!design_.tx_dma && d >= isr_from_ns_ && d < isr_to_ns_) d = isr_to_ns_;  // TXE waits
      if (d > t_ns) return;
      const std::uint64_t start = std::max(d, wire_free_ns_);
      wire_free_ns_ = start + kByteNs;
      dr_free_ns_ = start;  // DR empties when its byte moves into the shift register
      if (ring_.front().last_of_frame) frame_ends_ns_.push_back(wire_free_ns_);
      ring_.pop_front();
    }
  }
  /// Frames whose last stop bit was out by `t_ns`.
  [[nodiscard]] std::size_t frames_on_wire_by(std::uint64_t t_ns) const {
    return static_cast<std::size_t>(std::count_if(frame_ends_ns_.begin(), frame_ends_ns_.end(),
                                                  [t_ns](std::uint64_t e) { return e <= t_ns; }));
  }

 private:
  struct Byte {
    std::uint64_t written_ns;
    bool last_of_frame;
  };
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override {
    const std::size_t n = std::min(data.size(), DoWriteSpace());
    for (std::size_t i = 0; i < n; ++i) {
      // Sample frames start with '$GPADC'; the status sentence is not a frame.
      ring_.push_back(
          {now_ns_, i + 1 == n && data[1] == std::byte{'G'} && data[3] == std::byte{'A'}});
    }
    return n;
  }
  [[nodiscard]] std::size_t DoWriteSpace() const override { return kTxRingBytes - ring_.size(); }

  Design design_;
  std::uint64_t now_ns_ = 0;
  std::uint64_t isr_from_ns_ = 0;
  std::uint64_t isr_to_ns_ = 0;
  std::uint64_t dr_free_ns_ = 0;
  std::uint64_t wire_free_ns_ = 0;
  std::deque<Byte> ring_;
  std::vector<std::uint64_t> frame_ends_ns_;
};

struct RunResult {
  double frames_per_s;    // frames completely on the wire, per second, after the first
  std::uint32_t dropped;  // the app's UART drops
  double cpu_in_ticks;    // share of the CPU in the sample interrupt
};

RunResult run(Design d, std::uint32_t seconds) {
  FakeBoard b;
  UartLineModel uart(d);
  fw::AppConfig cfg;
  cfg.sample_rate_hz = 1000;
  fw::AppHal hal = b.hal();
  hal.uart = &uart;
  fw::App app(hal, cfg);
  EXPECT_TRUE(app.start().ok());
  const std::uint64_t ticks = std::uint64_t{seconds} * 1000;
  for (std::uint64_t k = 1; k <= ticks; ++k) {
    const std::uint64_t t = k * kTickNs;
    uart.advance(t);
    b.clock.set_us(t / kNsPerUs);
    uart.set_isr(t, t + d.tick_cpu_ns);
    app.on_tick();  // the sample interrupt (TIM2)
    const std::uint64_t after = t + d.tick_cpu_ns;
    uart.advance(after);
    uart.set_now(after);
    b.clock.set_us(after / kNsPerUs);
    (void)app.poll();  // the main loop's turn
  }
  const std::uint64_t end = (ticks + 1) * kTickNs;
  uart.advance(end);
  const std::size_t first_s = uart.frames_on_wire_by(kTickNs * 1000);
  const std::size_t all = uart.frames_on_wire_by(end);
  return {static_cast<double>(all - first_s) / (seconds - 1), app.counters().uart_frames_dropped,
          static_cast<double>(d.tick_cpu_ns) / kTickNs};
}

TEST(UartTimingModel, TheOldDesignLosesAboutEightPercent) {
  // TXE interrupt + polled SPI: what the review estimated, reproduced by the model.
  const RunResult r = run({.tx_dma = false, .tick_cpu_ns = kPolledTickNs}, 10);
  EXPECT_LT(r.frames_per_s, 950.0);
  EXPECT_GT(r.frames_per_s, 880.0);
  EXPECT_GT(r.dropped, 500u);
  EXPECT_NEAR(r.cpu_in_ticks, 0.19, 0.01);
  std::printf(
      "old design (TXE, polled SPI): %.1f frames/s on the wire, %u dropped in 10 s, "
      "%.1f %% of the CPU in the sample interrupt\n",
      r.frames_per_s, r.dropped, 100 * r.cpu_in_ticks);
}

TEST(UartTimingModel, TxDmaSustainsOneKilohertz) {
  // The image's design: TX on DMA1 stream 6, the ADC on SPI DMA.
  const RunResult r = run({.tx_dma = true, .tick_cpu_ns = kDmaTickNs}, 10);
  EXPECT_GE(r.frames_per_s, 999.5);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_LT(r.cpu_in_ticks, 0.011);
  std::printf(
      "TX DMA + SPI DMA: %.1f frames/s on the wire, %u dropped in 10 s, %.1f %% of the "
      "CPU in the sample interrupt\n",
      r.frames_per_s, r.dropped, 100 * r.cpu_in_ticks);
  // TX DMA alone already sustains the line (where SPI DMA did not come up, it is polled).
  const RunResult polled = run({.tx_dma = true, .tick_cpu_ns = kPolledTickNs}, 10);
  EXPECT_GE(polled.frames_per_s, 999.5);
  EXPECT_EQ(polled.dropped, 0u);
}

}  // namespace
}  // namespace ahrs
