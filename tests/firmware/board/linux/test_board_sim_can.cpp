// ahrs-board-sim on SocketCAN (label `can`: needs vcan0; scripts/test runs it inside user-mode
// Linux when this kernel has no CAN). The frames reassemble into consecutive sample sets, and
// the status frames carry the counters.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "../../../integration/vcan_env.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/hal/posix/socketcan.hpp"
#include "board_sim.hpp"

namespace ahrs {
namespace {

TEST(BoardSimCan, SampleSetsAndStatusOnVcan) {
  // Skips only where this kernel has no vcan at all and no CAN runner demands one; an interface
  // that exists but cannot be opened is a failure.
  AHRS_REQUIRE_VCAN();
  const std::string iface = test::can_test_iface();
  hal::posix::SocketCan rx;
  ASSERT_TRUE(rx.open(iface).ok()) << rx.error_text();

  const pid_t pid = ::fork();
  if (pid == 0) {
    std::string bin = AHRS_BOARD_SIM;
    std::string a[] = {"--scenario", "still",      "--can", iface,    "--can-base-id",
                       "0x120",      "--duration", "2.5",   "--rate", "100"};
    char* argv[] = {bin.data(),  a[0].data(), a[1].data(), a[2].data(), a[3].data(), a[4].data(),
                    a[5].data(), a[6].data(), a[7].data(), a[8].data(), a[9].data(), nullptr};
    ::execv(bin.c_str(), argv);
    ::_exit(127);
  }
  const ahrs::CanLayout layout{0x120};
  ahrs::CanReassembler re(layout);
  ahrs::BoardStatus status;
  std::size_t sets = 0, status_frames = 0;
  int expected_counter = 0;
  bool in_order = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(8);
  while (std::chrono::steady_clock::now() < deadline) {
    const Result<hal::CanFrame> f = rx.receive(100);
    if (!f.ok()) {
      int st = 0;
      if (::waitpid(pid, &st, WNOHANG) == pid) break;
      continue;
    }
    const ahrs::CanFrame p = hal::to_proto(*f);
    if (ahrs::is_status_id(layout, p.id)) {
      EXPECT_TRUE(ahrs::unpack_status(layout, p, status).ok());
      ++status_frames;
    } else if (auto s = re.push(p)) {
      in_order = in_order && s->counter == expected_counter;
      ++expected_counter;
      ++sets;
    }
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  EXPECT_EQ(sets, 250u);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(re.counters().sets_incomplete, 0u);
  EXPECT_EQ(status_frames, 2u * ahrs::kStatusFrameCount);
  EXPECT_EQ(status.sample_rate_hz, 100);
  EXPECT_EQ(status.samples, 201u);  // the status at t = 2 s follows tick 200
}

// As the board's filter bank 0, the simulator's socket passes only the command request ID: a
// flood of other IDs never reaches the app (on the board the hardware drops them).
TEST(BoardSimCan, OnlyTheCommandRequestIdReachesTheApp) {
  hal::posix::SocketCan tx;
  if (!tx.open("vcan0").ok()) GTEST_SKIP() << "no vcan0: " << tx.error_text();
  board::SimOptions o;
  o.scenario.kind = sim::ScenarioKind::kStill;
  o.can_iface = "vcan0";
  o.can_base_id = 0x140;
  o.duration_s = 1.5;
  board::BoardSim sim(o);
  auto set_up = sim.setup();
  ASSERT_TRUE(set_up.ok()) << set_up.message();
  const volatile std::sig_atomic_t stop = 0;
  board::SimReport rep;
  std::thread run([&] { rep = sim.run(stop); });
  const ahrs::CanLayout layout{0x140};
  const hal::CanFrame command{.id = layout.command_request_id(), .dlc = 8};
  const hal::CanFrame others[] = {{.id = layout.command_response_id(), .dlc = 8},
                                  {.id = layout.command_request_id() + 0x100, .dlc = 8},
                                  {.id = 0x080, .dlc = 1},
                                  {.id = layout.command_request_id(), .extended = true, .dlc = 8}};
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int i = 0; i < 5; ++i) {
    for (const hal::CanFrame& f : others) ASSERT_TRUE(tx.send(f).ok()) << tx.error_text();
    ASSERT_TRUE(tx.send(command).ok()) << tx.error_text();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  run.join();
  EXPECT_EQ(rep.app.can_rx_commands, 5u);
  EXPECT_EQ(rep.app.can_rx_foreign, 0u);
  EXPECT_GT(rep.app.can_frames_sent, 0u);
}

}  // namespace
}  // namespace ahrs
