// The emulated UART line: bytes leave at baud / 10 per second in simulated time, a sink that has
// gone is reported, bytes a full sink does not take are lost on the wire and counted.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "ahrs/hal/fake/memory_uart.hpp"
#include "ahrs/sim/sim_time.hpp"
#include "ahrs/sim/uart_line.hpp"

namespace ahrs {
namespace {

TEST(UartLine, DrainsAtBaudOverTen) {
  hal::fake::MemoryUart sink(1 << 20);
  sim::SimClock clock;
  sim::UartLine line(sink, clock, 115200, 512);
  std::array<std::byte, 83> frame{};
  std::size_t frames = 0, dropped = 0;
  for (std::uint64_t t = 1000; t <= 10'000'000; t += 1000) {  // 1 kHz for 10 s
    clock.set_us(t);
    ASSERT_TRUE(line.service().ok());
    if (line.write_space() >= frame.size()) {
      ASSERT_EQ(*line.write(frame), frame.size());
      ++frames;
    } else {
      ++dropped;
    }
  }
  // 11520 bytes/s for 10 s, plus the FIFO that was still full at the end.
  EXPECT_NEAR(static_cast<double>(line.bytes_sent()), 115200.0, 83.0);
  EXPECT_NEAR(static_cast<double>(frames), 115200.0 / 83 + 512 / 83, 2.0);
  EXPECT_EQ(frames + dropped, 10000u);
  EXPECT_EQ(line.bytes_lost(), 0u);
}

TEST(UartLine, SinkGoneIsReported) {
  hal::fake::MemoryUart sink(1 << 10);
  sim::SimClock clock;
  sim::UartLine line(sink, clock, 0, 512);
  sink.set_unavailable(true);
  const std::array<std::byte, 10> b{};
  EXPECT_EQ(line.write(b).status(), Status(StatusCode::kUnavailable));
  EXPECT_TRUE(line.sink_gone());
  EXPECT_EQ(line.write_space(), 0u);
}

TEST(UartLine, FullSinkLosesBytesOnTheWireAndCountsThem) {
  hal::fake::MemoryUart sink(100);
  sim::SimClock clock;
  sim::UartLine line(sink, clock, 115200, 512);
  const std::array<std::byte, 300> b{};
  ASSERT_EQ(*line.write(b), 300u);
  clock.set_us(1'000'000);
  ASSERT_TRUE(line.service().ok());
  EXPECT_EQ(line.bytes_sent(), 100u);
  EXPECT_EQ(line.bytes_lost(), 200u);
}

}  // namespace
}  // namespace ahrs
