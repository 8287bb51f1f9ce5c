// SocketCAN backend and the CAN session on a real vcan0 (label can). On a kernel without vcan
// these skip with the reason, and fail when the UML runner (AHRS_VCAN_REQUIRED=1) demands vcan0.
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <string>
#include <vector>

#include "../../integration/vcan_env.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/hal/posix/socketcan.hpp"
#include "ahrs/io/session.hpp"
#include "io_test_util.hpp"
#include "live_session.hpp"

namespace ahrs::io {
namespace {

using hal::posix::SocketCan;

hal::CanFrame to_hal(const ahrs::CanFrame& f) {
  hal::CanFrame h;
  h.id = f.id;
  h.dlc = f.dlc;
  for (int i = 0; i < 8; ++i) h.data[i] = static_cast<std::byte>(f.data[i]);
  return h;
}

void send_set(SocketCan& tx, const ahrs::CanLayout& layout, std::uint16_t counter) {
  for (const auto& f : ahrs::pack_sample(layout, test::level_sample(counter), counter)) {
    Status s = tx.send(to_hal(f));
    for (int retry = 0; s.code() == StatusCode::kResourceExhausted && retry < 100; ++retry) {
      struct timespec ts {
        0, 1000000
      };
      nanosleep(&ts, nullptr);
      s = tx.send(to_hal(f));
    }
    ASSERT_TRUE(s.ok()) << tx.error_text();
  }
}

TEST(SocketCan, MissingInterfaceIsAClearError) {
  SocketCan can;
  const Status s = can.open("nosuchcan7");
  if (s.code() == StatusCode::kUnavailable && !::ahrs::test::vcan_required()) {
    // A kernel without CAN: that too must be a clear error (no skip; the CAN runner demands
    // SocketCAN and then only the answer below is right).
    EXPECT_NE(can.error_text().find("no SocketCAN"), std::string::npos) << can.error_text();
    return;
  }
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_NE(can.error_text().find("no such CAN interface nosuchcan7"), std::string::npos);
}

TEST(SocketCan, FilterTimestampsAndCounters) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = test::can_test_iface();
  SocketCan rx, tx;
  hal::posix::SocketCanOptions opt;
  opt.filters = {{.id = 0x100, .mask = 0x7FF}, {.id = 0x101, .mask = 0x7FF}};
  ASSERT_TRUE(rx.open(iface, opt).ok()) << rx.error_text();
  ASSERT_TRUE(tx.open(iface).ok()) << tx.error_text();
  hal::CanFrame f;
  f.dlc = 2;
  f.data[0] = std::byte{0xAB};
  for (std::uint32_t id : {0x100u, 0x7FFu, 0x101u, 0x102u}) {
    f.id = id;
    ASSERT_TRUE(tx.send(f).ok());
  }
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  std::vector<std::uint32_t> ids;
  for (;;) {
    auto r = rx.receive_detailed(200);
    if (!r.ok()) break;
    ids.push_back(r->frame.id);
    EXPECT_EQ(r->frame.dlc, 2);
    EXPECT_EQ(r->frame.data[0], std::byte{0xAB});
    const double age =
        static_cast<double>(now.tv_sec) - static_cast<double>(r->kernel_time_ns) * 1e-9;
    EXPECT_LT(std::abs(age), 5.0);  // a kernel receive time of now
  }
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x100u, 0x101u}));
  EXPECT_EQ(rx.counters().frames, 2u);
  EXPECT_EQ(rx.counters().kernel_drops, 0u);
}

// A burst that the process does not read in time (a stalled reader): the kernel keeps it in the
// socket's receive buffer. With the host's buffer (CanSource asks for 2 MiB) a burst of 3000
// frames (7.5 s of the board at 100 Hz) arrives whole; with the kernel default it does not, and
// the loss is counted (SO_RXQ_OVFL), not silent.
std::size_t drain(SocketCan& rx) {
  std::size_t n = 0;
  while (rx.receive_detailed(0).ok()) ++n;
  return n;
}

TEST(SocketCan, ReceiveBufferRidesOutAStalledReader) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = test::can_test_iface();
  hal::posix::SocketCanOptions big;
  big.rcvbuf_bytes = 2 * 1024 * 1024;
  SocketCan rx_big, rx_default, tx;
  ASSERT_TRUE(rx_big.open(iface, big).ok()) << rx_big.error_text();
  ASSERT_TRUE(rx_default.open(iface).ok()) << rx_default.error_text();
  ASSERT_TRUE(tx.open(iface).ok()) << tx.error_text();
  if (::geteuid() == 0) {
    EXPECT_GE(rx_big.rcvbuf_bytes(), big.rcvbuf_bytes);  // SO_RCVBUFFORCE granted
  }
  EXPECT_GT(rx_big.rcvbuf_bytes(), rx_default.rcvbuf_bytes());
  constexpr std::size_t kBurst = 3000;
  hal::CanFrame f;
  f.id = 0x100;
  f.dlc = 8;
  for (std::size_t i = 0; i < kBurst; ++i) {
    f.data[0] = static_cast<std::byte>(i);
    ASSERT_TRUE(tx.send(f).ok()) << tx.error_text();
  }
  const std::size_t got_big = drain(rx_big);
  const std::size_t got_default = drain(rx_default);
  // The drop count rides on the next frame queued after the losses (SO_RXQ_OVFL).
  f.id = 0x101;
  ASSERT_TRUE(tx.send(f).ok()) << tx.error_text();
  ASSERT_TRUE(rx_big.receive_detailed(1000).ok());
  ASSERT_TRUE(rx_default.receive_detailed(1000).ok());
  std::cout << "burst " << kBurst << ": buffer " << rx_big.rcvbuf_bytes() << " B kept " << got_big
            << ", default " << rx_default.rcvbuf_bytes() << " B kept " << got_default
            << " (kernel drops " << rx_default.counters().kernel_drops << ")\n";
  EXPECT_EQ(got_big, kBurst);
  EXPECT_EQ(rx_big.counters().kernel_drops, 0u);
  EXPECT_LT(got_default, kBurst);
  EXPECT_EQ(got_default + rx_default.counters().kernel_drops, kBurst);  // every loss counted
}

SessionConfig can_config(const std::string& iface) {
  return test::live_config(InputKind::kCan, iface);
}

TEST(CanSession, SetsInAttitudeOutForeignTrafficIgnored) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = test::can_test_iface();
  test::LiveSession live(can_config(iface));
  ASSERT_NE(live.s, nullptr);
  auto& s = live.s;
  auto& records = live.records;
  SocketCan tx;
  ASSERT_TRUE(tx.open(iface).ok());
  const ahrs::CanLayout layout{};
  hal::CanFrame foreign;
  foreign.id = 0x300;
  foreign.dlc = 8;
  for (std::uint16_t c = 0; c < 100; ++c) {
    send_set(tx, layout, c);
    ASSERT_TRUE(tx.send(foreign).ok());
    if (c % 10 == 0) {
      ASSERT_TRUE(s->step(0).ok());
    }
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (records.size() < 100 && std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(s->step(20).ok());
  }
  ASSERT_EQ(records.size(), 100u);
  EXPECT_EQ(records[99].counter, 99u);
  EXPECT_EQ(records[99].form, InputForm::kCan);
  EXPECT_EQ(s->pipeline().stats().lost, 0u);
  EXPECT_EQ(s->pipeline().stats().can_foreign, 0u);  // the kernel filter kept them away
  EXPECT_NEAR(records[99].euler_deg[0], 0.0, 1.0);
}

TEST(CanSession, InterfaceDownAndUpIsSurvivedAndTheGapCounted) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = test::can_test_iface();
  test::LiveSession live(can_config(iface));
  ASSERT_NE(live.s, nullptr);
  auto& s = live.s;
  auto& records = live.records;
  SocketCan tx;
  ASSERT_TRUE(tx.open(iface).ok());
  const ahrs::CanLayout layout{};
  for (std::uint16_t c = 0; c < 20; ++c) send_set(tx, layout, c);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(s->step(20).ok());
  ASSERT_EQ(records.size(), 20u);

  ASSERT_EQ(std::system(("ip link set " + iface + " down").c_str()), 0);
  for (int i = 0; i < 10 && s->source().link().up; ++i) ASSERT_TRUE(s->step(20).ok());
  EXPECT_FALSE(s->source().link().up);
  EXPECT_EQ(s->source().link().disconnects, 1u);
  ASSERT_EQ(std::system(("ip link set " + iface + " up").c_str()), 0);

  SocketCan tx2;  // the sender's socket saw ENETDOWN too; a fresh one is simplest
  ASSERT_TRUE(tx2.open(iface).ok());
  for (std::uint16_t c = 30; c < 50; ++c) send_set(tx2, layout, c);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (records.size() < 40 && std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(s->step(20).ok());
  }
  ASSERT_EQ(records.size(), 40u);
  EXPECT_TRUE(s->source().link().up);
  EXPECT_EQ(s->source().link().reconnects, 1u);
  EXPECT_EQ(records[20].counter, 30u);
  EXPECT_EQ(records[20].lost, 10u);
  EXPECT_EQ(s->pipeline().stats().lost, 10u);
}

TEST(CanSession, AnInterfaceThatAppearsAfterStartIsNeitherADisconnectNorAReconnect) {
  AHRS_REQUIRE_VCAN();  // the kernel can make vcan interfaces
  // An interface of this test's own, so that it can be absent when the session starts.
  const std::string iface = "ahrstest" + std::to_string(::getpid() % 100000);
  (void)std::system(("ip link del dev " + iface + " 2>/dev/null").c_str());
  {
    SessionConfig cfg = can_config(iface);
    cfg.wait_for_device = true;
    test::LiveSession live(cfg);
    ASSERT_NE(live.s, nullptr);
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(live.s->step(20).ok());
    EXPECT_FALSE(live.s->source().link().up);
    ASSERT_EQ(
        std::system(
            ("ip link add dev " + iface + " type vcan && ip link set up dev " + iface).c_str()),
        0);
    SocketCan tx;
    ASSERT_TRUE(tx.open(iface).ok()) << tx.error_text();
    const ahrs::CanLayout layout{};
    // The session retries with back-off (100 ms doubling): keep sending until sets arrive.
    std::uint16_t counter = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (live.records.empty() && std::chrono::steady_clock::now() < end) {
      send_set(tx, layout, counter++);
      ASSERT_TRUE(live.s->step(20).ok());
    }
    EXPECT_FALSE(live.records.empty());
    EXPECT_TRUE(live.s->source().link().up);
    EXPECT_EQ(live.s->source().link().disconnects, 0u);
    EXPECT_EQ(live.s->source().link().reconnects, 0u);  // as the serial source counts it
  }
  EXPECT_EQ(std::system(("ip link del dev " + iface).c_str()), 0);
}

}  // namespace
}  // namespace ahrs::io
