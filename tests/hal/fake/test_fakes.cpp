// The fakes themselves behave like the parts they stand for (a wrong fake makes app tests lie).
#include <gtest/gtest.h>

#include "ahrs/hal/fake/fake_time.hpp"
#include "ahrs/hal/fake/memory_flash.hpp"
#include "ahrs/hal/fake/memory_uart.hpp"
#include "ahrs/hal/fake/queue_can.hpp"

namespace ahrs {
namespace {

struct Counter final : hal::TickHandler {
  std::vector<std::uint64_t> at;
  const hal::Clock* clock = nullptr;
  void on_tick() override { at.push_back(clock->now_us()); }
};

TEST(FakeTime, TimerFiresAtExactPeriodsWithoutDrift) {
  hal::fake::FakeClock clock;
  hal::fake::FakeTimer timer(clock);
  Counter c;
  c.clock = &clock;
  clock.set_us(1000);
  ASSERT_TRUE(timer.start(300, c).ok());  // period 3333.33 us: rounding must not accumulate
  clock.advance_us(10'000'000);
  ASSERT_EQ(c.at.size(), 3000u);
  EXPECT_EQ(c.at.front(), 1000u + 3334u);
  EXPECT_EQ(c.at.back(), 1000u + 10'000'000u);
  EXPECT_EQ(clock.now_us(), 1000u + 10'000'000u);
}

TEST(FakeTime, WatchdogNoticesLateKick) {
  hal::fake::FakeClock clock;
  hal::fake::FakeWatchdog wdg(clock);
  ASSERT_TRUE(wdg.start(100).ok());
  clock.advance_us(100'000);
  wdg.kick();
  EXPECT_FALSE(wdg.would_have_reset());
  clock.advance_us(100'001);
  wdg.kick();
  EXPECT_TRUE(wdg.would_have_reset());
}

TEST(MemoryUart, AcceptsOnlyWhatFits) {
  hal::fake::MemoryUart u(10);
  const std::array<std::byte, 8> a{};
  EXPECT_EQ(*u.write(a), 8u);
  EXPECT_EQ(u.write_space(), 2u);
  EXPECT_EQ(*u.write(a), 2u);
  EXPECT_EQ(u.write_space(), 0u);
  EXPECT_EQ(u.drain(5).size(), 5u);
  EXPECT_EQ(u.write_space(), 5u);
  u.set_unavailable(true);
  EXPECT_EQ(u.write(a).status(), Status(StatusCode::kUnavailable));
}

TEST(MemoryFlash, NorSemantics) {
  hal::fake::MemoryFlash f(16);
  const std::array<std::byte, 1> x{std::byte{0x0F}}, y{std::byte{0xF1}};
  ASSERT_TRUE(f.program(3, x).ok());
  ASSERT_TRUE(f.program(3, y).ok());  // can only clear bits
  std::array<std::byte, 1> out{};
  ASSERT_TRUE(f.read(3, out).ok());
  EXPECT_EQ(out[0], std::byte{0x01});
  ASSERT_TRUE(f.erase().ok());
  ASSERT_TRUE(f.read(3, out).ok());
  EXPECT_EQ(out[0], std::byte{0xFF});
  EXPECT_EQ(f.read(16, out), Status(StatusCode::kOutOfRange));
}

TEST(FakeTime, AStallDeliversOneTickAndLosesTheRest) {
  hal::fake::FakeClock clock;
  hal::fake::FakeTimer timer(clock);
  Counter c;
  c.clock = &clock;
  ASSERT_TRUE(timer.start(100, c).ok());
  clock.advance_us(50'000);
  ASSERT_EQ(c.at.size(), 5u);
  clock.stall_us(400'000);  // 40 ticks due: one is delivered at the end, 39 are lost
  ASSERT_EQ(c.at.size(), 6u);
  EXPECT_EQ(c.at.back(), 450'000u);
  EXPECT_EQ(timer.lost(), 39u);
  clock.advance_us(10'000);  // the grid goes on
  EXPECT_EQ(c.at.back(), 460'000u);
  timer.stop();
  clock.stall_us(100'000);
  EXPECT_EQ(c.at.size(), 7u);
}

TEST(QueueCan, CapacityAndBusOff) {
  hal::fake::QueueCan can(2);
  hal::CanFrame f{.id = 0x123, .dlc = 2};
  EXPECT_TRUE(can.send(f).ok());
  EXPECT_TRUE(can.send(f).ok());
  EXPECT_EQ(can.tx_space(), 0u);
  EXPECT_EQ(can.send(f), Status(StatusCode::kResourceExhausted));
  (void)can.drain(1);
  EXPECT_EQ(can.tx_space(), 1u);
  can.set_state(hal::CanBusState::kBusOff);
  EXPECT_EQ(can.send(f), Status(StatusCode::kUnavailable));
  can.set_state(hal::CanBusState::kListenOnly);  // silent: never transmits
  EXPECT_EQ(can.tx_space(), 0u);
  EXPECT_EQ(can.send(f), Status(StatusCode::kUnavailable));
  can.set_state(hal::CanBusState::kErrorActive);
  f.id = 0x800;
  EXPECT_EQ(can.send(f), Status(StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace ahrs
