// One conformance test per HAL interface (hal/include), run against every backend of it that
// runs on the host: the fakes (hal/fake), the real Linux backends (hal/linux) and the
// simulator's (firmware/board/linux/sim). A new backend of an interface joins its test here.
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <string>

#include "ahrs/hal/fake/memory_flash.hpp"
#include "ahrs/hal/fake/memory_uart.hpp"
#include "ahrs/hal/posix/fd_writer.hpp"
#include "ahrs/hal/posix/file_flash.hpp"
#include "ahrs/hal/posix/monotonic_clock.hpp"
#include "ahrs/sim/sim_time.hpp"
#include "ahrs/sim/uart_line.hpp"

namespace ahrs {
namespace {

std::string temp_path(const char* name) {
  return ::testing::TempDir() + "/fw_hal_" + std::to_string(::getpid()) + "_" + name;
}

// ---- FlashPage ---------------------------------------------------------------------------

void flash_conformance(hal::FlashPage& f) {
  ASSERT_GE(f.size_bytes(), 64u);
  ASSERT_TRUE(f.erase().ok());
  std::array<std::byte, 8> out{};
  ASSERT_TRUE(f.read(0, out).ok());
  for (std::byte b : out) EXPECT_EQ(b, hal::kFlashErased);
  const std::array<std::byte, 3> a{std::byte{0x12}, std::byte{0xF0}, std::byte{0x0F}};
  ASSERT_TRUE(f.program(10, a).ok());
  const std::array<std::byte, 1> clear{std::byte{0x0E}};
  ASSERT_TRUE(f.program(10, clear).ok());  // bits only go 1 -> 0
  std::array<std::byte, 3> back{};
  ASSERT_TRUE(f.read(10, back).ok());
  EXPECT_EQ(back[0], std::byte{0x02});
  EXPECT_EQ(back[1], std::byte{0xF0});
  EXPECT_EQ(f.read(f.size_bytes() - 2, back), Status(StatusCode::kOutOfRange));
  EXPECT_EQ(f.program(f.size_bytes(), a), Status(StatusCode::kOutOfRange));
  ASSERT_TRUE(f.erase().ok());
  ASSERT_TRUE(f.read(10, back).ok());
  EXPECT_EQ(back[0], hal::kFlashErased);
}

TEST(FlashConformance, MemoryFlash) {
  hal::fake::MemoryFlash f(256);
  flash_conformance(f);
}

TEST(FlashConformance, FileFlashInRam) {
  hal::posix::FileFlash f(1024);
  flash_conformance(f);
}

TEST(FlashConformance, FileFlashPersists) {
  const std::string path = temp_path("flash.bin");
  std::remove(path.c_str());
  {
    hal::posix::FileFlash f(512);
    ASSERT_TRUE(f.open(path).ok()) << f.error_text();
    flash_conformance(f);
    const std::array<std::byte, 2> x{std::byte{0xAB}, std::byte{0xCD}};
    ASSERT_TRUE(f.program(100, x).ok());
  }
  hal::posix::FileFlash again(512);
  ASSERT_TRUE(again.open(path).ok());
  std::array<std::byte, 2> y{};
  ASSERT_TRUE(again.read(100, y).ok());
  EXPECT_EQ(y[0], std::byte{0xAB});
  EXPECT_EQ(y[1], std::byte{0xCD});
  hal::posix::FileFlash wrong(256);
  EXPECT_EQ(wrong.open(path), Status(StatusCode::kInvalidArgument));
  EXPECT_NE(wrong.error_text().find("page size"), std::string::npos);
  std::remove(path.c_str());
}

// ---- ByteWriter --------------------------------------------------------------------------

// write_space() is honest: a write of that many bytes is taken whole.
void writer_conformance(hal::ByteWriter& w) {
  std::array<std::byte, 83> frame{};
  frame.fill(std::byte{'x'});
  EXPECT_EQ(*w.write(std::span<const std::byte>{}), 0u);
  for (int i = 0; i < 20; ++i) {
    const std::size_t space = w.write_space();
    if (space < frame.size()) break;
    const Result<std::size_t> n = w.write(frame);
    ASSERT_TRUE(n.ok());
    EXPECT_EQ(*n, frame.size());
  }
}

TEST(WriterConformance, MemoryUart) {
  hal::fake::MemoryUart u(500);
  writer_conformance(u);
  EXPECT_EQ(u.queued(), 6u * 83);
}

TEST(WriterConformance, FdWriterFile) {
  const std::string path = temp_path("out.txt");
  hal::posix::FdWriter w;
  ASSERT_TRUE(w.open_file(path).ok());
  writer_conformance(w);
  std::remove(path.c_str());
  hal::posix::FdWriter bad;
  EXPECT_EQ(bad.open_file("/nonexistent-dir/x"), Status(StatusCode::kNotFound));
}

TEST(WriterConformance, UartLineOverMemoryUart) {
  hal::fake::MemoryUart sink(1 << 20);
  sim::SimClock clock;
  sim::UartLine line(sink, clock, 115200, 512);
  writer_conformance(line);
  EXPECT_EQ(line.fifo_level(), 6u * 83);  // 512-byte FIFO: six frames, nothing torn
}

// ---- Clock -------------------------------------------------------------------------------

TEST(ClockConformance, MonotonicClockAdvancesAndSleepsUntilDeadline) {
  hal::posix::MonotonicClock c;
  const std::uint64_t t0 = c.now_us();
  EXPECT_TRUE(c.sleep_until_us(t0 + 20'000));
  const std::uint64_t t1 = c.now_us();
  EXPECT_GE(t1 - t0, 20'000u);
  EXPECT_EQ(c.source(), hal::ClockSource::kHost);
  EXPECT_TRUE(c.sleep_until_us(t0));  // in the past: returns at once
}

TEST(WatchdogConformance, SoftWatchdogCountsExpiries) {
  sim::SimClock clock;
  sim::SoftWatchdog w(clock);
  ASSERT_TRUE(w.start(100).ok());
  clock.set_us(90'000);
  w.kick();
  clock.set_us(180'000);
  EXPECT_FALSE(w.check());
  clock.set_us(300'000);
  EXPECT_TRUE(w.check());
  EXPECT_EQ(w.expiries(), 1u);
  EXPECT_EQ(w.start(0), Status(StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace ahrs
