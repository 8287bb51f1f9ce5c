// SpiBus conformance (DESIGN 10): every backend that runs here gives the same bytes through
// transfer() and start_transfer(), calls the completion exactly once per started transfer, and
// starts nothing (no completion) for bad arguments. A slave that echoes what it was sent one
// byte late stands behind the buses that clock slaves.
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "ahrs/hal/fake/deferred_spi.hpp"
#include "ahrs/hal/fake/scripted_spi.hpp"
#include "ahrs/sim/spi_slave.hpp"

namespace ahrs {
namespace {

/// MISO returns the previous MOSI byte (0 first): any byte mix-up shows.
struct EchoSlave final : sim::SpiSlave {
  std::uint8_t last = 0;
  int selects = 0;
  void select() override {
    last = 0;
    ++selects;
  }
  void deselect() override {}
  std::uint8_t exchange(std::uint8_t mosi) override {
    const std::uint8_t out = last;
    last = mosi;
    return out;
  }
};

struct Recorder final : hal::SpiCompletion {
  std::vector<Status> calls;
  void on_spi_done(Status s) override { calls.push_back(s); }
};

const std::array<std::byte, 4> kTx{std::byte{0x87}, std::byte{0x11}, std::byte{0x22},
                                   std::byte{0x33}};
const std::array<std::byte, 4> kEchoed{std::byte{0}, std::byte{0x87}, std::byte{0x11},
                                       std::byte{0x22}};

/// `finish` ends an asynchronous transfer (nothing for a synchronous backend).
template <typename Finish>
void spi_conformance(hal::SpiBus& bus, Finish finish) {
  std::array<std::byte, 4> rx{};
  ASSERT_TRUE(bus.transfer(0, kTx, rx).ok());
  EXPECT_EQ(rx, kEchoed);

  Recorder r;
  std::array<std::byte, 4> rx2{};
  ASSERT_TRUE(bus.start_transfer(0, kTx, rx2, r).ok());
  finish();
  ASSERT_EQ(r.calls.size(), 1u);
  EXPECT_TRUE(r.calls[0].ok());
  EXPECT_EQ(rx2, kEchoed);

  std::array<std::byte, 3> short_rx{};
  EXPECT_EQ(bus.start_transfer(0, kTx, short_rx, r), Status(StatusCode::kInvalidArgument));
  EXPECT_EQ(bus.start_transfer(bus.chip_count(), kTx, rx2, r),
            Status(StatusCode::kInvalidArgument));
  finish();
  EXPECT_EQ(r.calls.size(), 1u);  // nothing started, nothing called
  bus.abort();                    // nothing running: no call either
  EXPECT_EQ(r.calls.size(), 1u);
}

TEST(SpiConformance, SimulatedBus) {
  sim::SimulatedSpiBus bus;
  EchoSlave slave;
  bus.attach(0, slave);
  spi_conformance(bus, [] {});
  EXPECT_EQ(slave.selects, 2);
}

TEST(SpiConformance, ScriptedBus) {
  hal::fake::ScriptedSpi bus(1);
  bus.expect(0, {kTx.begin(), kTx.end()}, {kEchoed.begin(), kEchoed.end()});
  bus.expect(0, {kTx.begin(), kTx.end()}, {kEchoed.begin(), kEchoed.end()});
  spi_conformance(bus, [] {});
  EXPECT_TRUE(bus.finalize().ok()) << bus.failure();
}

TEST(SpiConformance, DeferredBus) {
  sim::SimulatedSpiBus inner;
  EchoSlave slave;
  inner.attach(0, slave);
  hal::fake::DeferredSpi bus(inner);
  spi_conformance(bus, [&] { (void)bus.complete(); });
}

TEST(SpiConformance, DeferredBusRefusesASecondStartAndAbortsWithDeadline) {
  sim::SimulatedSpiBus inner;
  EchoSlave slave;
  inner.attach(0, slave);
  hal::fake::DeferredSpi bus(inner);
  Recorder r;
  std::array<std::byte, 4> rx{};
  ASSERT_TRUE(bus.start_transfer(0, kTx, rx, r).ok());
  EXPECT_EQ(bus.start_transfer(0, kTx, rx, r), Status(StatusCode::kResourceExhausted));
  bus.abort();
  ASSERT_EQ(r.calls.size(), 1u);
  EXPECT_EQ(r.calls[0], Status(StatusCode::kDeadlineExceeded));
  EXPECT_EQ(slave.selects, 0);  // the aborted transfer never reached the slave
  EXPECT_FALSE(bus.complete());
}

}  // namespace
}  // namespace ahrs
