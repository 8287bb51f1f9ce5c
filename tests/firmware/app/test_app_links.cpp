// The app's links: UART and CAN each with their own counters, a status that waits for room and
// goes out whole, CAN silent on the clock fall-back, the receive side counted, and the sample
// gap a flash erase leaves (counter jump + sample_gap).
#include <gtest/gtest.h>

#include "ahrs/calibration.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/hal/fake/deferred_spi.hpp"
#include "app_fixture.hpp"

namespace ahrs {
namespace {

using test::decode;
using test::FakeBoard;

fw::AppConfig can_only() {
  fw::AppConfig cfg;
  cfg.uart_form = fw::UartForm::kOff;
  cfg.uart_status = false;
  cfg.can_enabled = true;
  return cfg;
}

/// UART both ways and CAN.
fw::AppHal all_links(FakeBoard& b) {
  fw::AppHal hal = b.hal(true, true);
  hal.uart_rx = &b.uart;
  return hal;
}
fw::AppConfig can_and_uart() {
  fw::AppConfig cfg;
  cfg.can_enabled = true;
  return cfg;
}

/// The status frames among `frames`, unpacked; the number of complete statuses (frame 4 ends one).
std::size_t unpack_statuses(const std::vector<hal::CanFrame>& frames, ahrs::BoardStatus& last) {
  const ahrs::CanLayout layout{};
  std::size_t complete = 0;
  for (const hal::CanFrame& f : frames) {
    const ahrs::CanFrame p = hal::to_proto(f);
    if (!ahrs::is_status_id(layout, p.id)) continue;
    EXPECT_TRUE(ahrs::unpack_status(layout, p, last).ok());
    if (p.id == layout.status_id(ahrs::kStatusFrameCount - 1)) ++complete;
  }
  return complete;
}

TEST(AppLinks, UartAndCanDropsAreCountedApart) {
  FakeBoard b;
  b.uart.set_capacity(2 * ahrs::kCheckedFrameLength);
  b.can.set_capacity(3 + ahrs::kStatusFrameCount);  // one set and one status
  fw::AppConfig cfg;
  cfg.uart_status = false;
  cfg.can_enabled = true;
  fw::App app(b.hal(true, true), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(100'000, [&] { app.poll(); });  // 10 ticks, nothing drains
  const ahrs::BoardStatus s = app.board_status();
  EXPECT_EQ(s.uart_frames_dropped, 8u);
  EXPECT_EQ(s.can_sets_dropped, 8u);  // 8 frames of room: two sets of 3
  EXPECT_EQ(s.can_state, ahrs::CanState::kErrorActive);
}

// Defect 7: a status needing more room than there is waits for it, and goes out whole.
TEST(AppLinks, CanStatusWaitsForRoomAndGoesOutWhole) {
  FakeBoard b;
  b.can.set_capacity(4);  // less than a status (5 frames): only the drain makes room
  fw::App app(b.hal(false, true), can_only());
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(1'000'000, [&] {
    app.poll();
    (void)b.can.drain();  // the bus sends what was queued
  });
  ahrs::BoardStatus st;
  EXPECT_EQ(unpack_statuses(b.can.sent(), st), 0u);  // never room for five frames
  EXPECT_EQ(app.counters().status_sent, 0u);
  b.can.set_capacity(8);
  (void)app.poll();  // before the next tick: the pending status is retried
  EXPECT_EQ(unpack_statuses(b.can.sent(), st), 1u);
  EXPECT_EQ(st.uptime_s, 1u);  // the status taken at 1 s, not a new one
  EXPECT_EQ(app.counters().status_sent, 1u);
  EXPECT_EQ(app.counters().status_dropped, 0u);
}

TEST(AppLinks, AStatusNotSentBeforeTheNextIsCountedDropped) {
  FakeBoard b;
  b.can.set_capacity(3);
  fw::App app(b.hal(false, true), can_only());
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(3'000'000, [&] {
    app.poll();
    (void)b.can.drain();
  });
  EXPECT_EQ(app.counters().status_sent, 0u);
  EXPECT_EQ(app.counters().status_dropped, 2u);  // the statuses of 1 s and 2 s; 3 s pending
}

// Defect 2: on the clock fall-back the board stays off the bus (listen-only), by design.
TEST(AppLinks, ListenOnlySendsNothingAndCountsNoDrops) {
  FakeBoard b;
  b.can.set_state(hal::CanBusState::kListenOnly);
  b.clock.set_source(hal::ClockSource::kInternalFallback);
  fw::AppConfig cfg;
  cfg.can_enabled = true;
  fw::App app(b.hal(true, true), cfg);
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(1'005'000, [&] { app.poll(); });
  EXPECT_TRUE(b.can.sent().empty());
  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.status.size(), 1u);
  EXPECT_EQ(d.status[0].can_state, ahrs::CanState::kListenOnly);
  EXPECT_TRUE(d.status[0].clock_fallback);
  EXPECT_EQ(d.status[0].can_sets_dropped, 0u);
  EXPECT_EQ(d.frames.size(), 100u);  // the UART carries on
}

TEST(AppLinks, BackendCountersReachTheStatus) {
  FakeBoard b;
  b.can.set_counters({.bus_off_events = 258, .tx_aborted = 65537, .rx_overruns = 3});
  b.uart.set_rx_lost(12);
  fw::App app(all_links(b), can_and_uart());
  ASSERT_TRUE(app.start().ok());
  const ahrs::BoardStatus s = app.board_status();
  EXPECT_EQ(s.can_bus_off, 2u);     // wraps at 8 bits
  EXPECT_EQ(s.can_tx_aborted, 1u);  // wraps at 16 bits
  EXPECT_EQ(s.can_rx_overruns, 3u);
  EXPECT_EQ(s.uart_rx_overruns, 12u);
}

TEST(AppLinks, ReceivedBytesAndFramesAreTakenAndCounted) {
  FakeBoard b;
  fw::App app(all_links(b), can_and_uart());
  ASSERT_TRUE(app.start().ok());
  const std::string command = "$PAHRS,STATUS*00\r\n";  // bytes only: nothing parses them yet
  b.uart.push_rx(std::as_bytes(std::span(command.data(), command.size())));
  hal::CanFrame request{.id = ahrs::CanLayout{}.command_request_id(), .dlc = 8};
  hal::CanFrame other{.id = 0x555, .dlc = 1};
  for (int i = 0; i < 3; ++i) b.can.push_rx(request);
  b.can.push_rx(other);
  b.clock.advance_us(1'005'000, [&] { app.poll(); });
  EXPECT_EQ(b.uart.rx_pending(), 0u);
  EXPECT_EQ(b.can.rx_pending(), 0u);  // FIFO drained
  const fw::AppCounters c = app.counters();
  EXPECT_EQ(c.uart_rx_bytes, command.size());
  EXPECT_EQ(c.can_rx_commands, 3u);
  EXPECT_EQ(c.can_rx_foreign, 1u);
  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.status.size(), 1u);
  EXPECT_EQ(d.status[0].uart_rx_bytes, command.size());
}

ahrs::Calibration a_calibration() {
  ahrs::Calibration c;
  c.gyro_null_valid = true;
  return c;
}

// Defect 5: a calibration store (the only erase) stalls the chip for 0.4 s. The ticks of that
// time are skipped in the counter, at their time, and the next status says so, once.
TEST(AppLinks, FlashEraseSkipsTicksAndFlagsTheGap) {
  FakeBoard b;
  b.flash.stall_on_erase(b.clock, 400'000);
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(1'005'000, [&] { app.poll(); });  // ticks 0..99, status at 1 s
  ASSERT_TRUE(app.store_calibration(a_calibration()).ok());
  EXPECT_EQ(b.flash.erases(), 1u);
  b.clock.advance_us(2'000'000, [&] { app.poll(); });
  const test::Decoded d = decode(b.uart.written_text());
  EXPECT_EQ(d.counters.rejected_total(), 0u);
  ASSERT_GT(d.frames.size(), 100u);
  EXPECT_EQ(d.frames[99].counter, 99u);
  // The store ran at 1.005 s for 0.4 s; the timer restarted at 1.405 s, first tick 1.415 s:
  // counter 141 (1.41 s on the old grid, within one period).
  EXPECT_EQ(d.frames[100].counter, 141u);
  EXPECT_EQ(d.frames[101].counter, 142u);
  EXPECT_EQ(app.counters().samples_skipped, 41u);
  EXPECT_EQ(b.timer.lost(), 0u);  // nothing vanished unseen
  ASSERT_EQ(d.status.size(), 3u);
  EXPECT_FALSE(d.status[0].sample_gap);
  EXPECT_TRUE(d.status[1].sample_gap);  // the first status after the erase
  EXPECT_FALSE(d.status[2].sample_gap);
}

TEST(AppLinks, AnInstantStoreLeavesNoGap) {
  FakeBoard b;
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(1'002'000, [&] { app.poll(); });
  ASSERT_TRUE(app.store_calibration(a_calibration()).ok());
  b.clock.advance_us(1'000'000, [&] { app.poll(); });
  EXPECT_EQ(app.counters().samples_skipped, 0u);
  const test::Decoded d = decode(b.uart.written_text());
  for (std::size_t i = 1; i < d.frames.size(); ++i) {
    EXPECT_EQ(d.frames[i].counter, static_cast<std::uint16_t>(d.frames[i - 1].counter + 1));
  }
  for (const auto& s : d.status) EXPECT_FALSE(s.sample_gap);
}

/// The board's HAL with `bus` in place of its SPI bus.
fw::AppHal on_bus(FakeBoard& b, hal::SpiBus& bus) {
  const fw::AppHal h = b.hal();
  return fw::AppHal{bus, h.clock, h.timer, h.watchdog, h.flash, h.uart, nullptr};
}
fw::AppConfig frames_only() {
  fw::AppConfig cfg;
  cfg.uart_status = false;
  return cfg;
}

// With a DMA bus the tick only starts the read: the set is queued when the second burst ends,
// under the counter of the tick that started it.
TEST(AppAsyncAdc, TheSetIsQueuedWhenItsReadEnds) {
  FakeBoard b;
  hal::fake::DeferredSpi dma(b.spi);
  fw::App app(on_bus(b, dma), frames_only());
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(10'000);  // tick 0: burst 1 (chip 0) starts
  EXPECT_EQ(dma.started(), 1u);
  EXPECT_EQ(app.counters().samples, 0u);
  ASSERT_TRUE(dma.complete());  // chip 0 done: chip 1 starts
  EXPECT_EQ(dma.started(), 2u);
  EXPECT_EQ(app.counters().samples, 0u);
  ASSERT_TRUE(dma.complete());  // chip 1 done: the set is queued
  EXPECT_FALSE(dma.pending());
  EXPECT_EQ(app.counters().samples, 1u);
  (void)app.poll();
  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.frames.size(), 1u);
  EXPECT_EQ(d.frames[0].counter, 0u);
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    EXPECT_EQ(d.frames[0].sample.codes[ch], b.expected_code(ch)) << ch;
  }
}

TEST(AppAsyncAdc, AReadStillRunningAtTheNextTickIsGivenUpAndCounted) {
  FakeBoard b;
  hal::fake::DeferredSpi dma(b.spi);
  fw::App app(on_bus(b, dma), frames_only());
  ASSERT_TRUE(app.start().ok());
  b.clock.advance_us(10'000);  // tick 0 starts; the bus never finishes it
  b.clock.advance_us(10'000);  // tick 1: tick 0's read is aborted, tick 1's starts
  EXPECT_EQ(dma.aborted(), 1u);
  EXPECT_EQ(app.counters().spi_faults, 1u);
  ASSERT_TRUE(dma.complete());
  ASSERT_TRUE(dma.complete());
  (void)app.poll();
  const test::Decoded d = decode(b.uart.written_text());
  ASSERT_EQ(d.frames.size(), 1u);
  EXPECT_EQ(d.frames[0].counter, 1u);  // the host sees tick 0 missing
  EXPECT_EQ(app.counters().samples, 1u);
}
}  // namespace
}  // namespace ahrs
