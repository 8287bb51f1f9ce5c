// The kernel's SocketCAN behaviour on a real vcan0 that the host's CAN input relies on: CAN_RAW
// bound to an interface index, whole frames of CAN_MTU bytes, receive filters, kernel receive
// timestamps and the drop counter via recvmsg, and an interface going down and up under an open
// socket. Label `can`: runs on a real vcan0 (inside user-mode Linux where this kernel has no CAN).
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/sockios.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vcan_env.hpp"

namespace {

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  Fd(Fd&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

/// A CAN_RAW socket bound to the interface by index, as candump.c does.
Fd open_raw(const std::string& iface) {
  Fd s(::socket(PF_CAN, SOCK_RAW, CAN_RAW));
  if (s.get() < 0) return s;
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(iface.c_str()));
  if (::bind(s.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return Fd{};
  return s;
}

can_frame make_frame(canid_t id, std::vector<std::uint8_t> data) {
  can_frame f{};
  f.can_id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::memcpy(f.data, data.data(), data.size());
  return f;
}

bool send_frame(const Fd& s, const can_frame& f) {
  return ::write(s.get(), &f, sizeof f) == static_cast<ssize_t>(CAN_MTU);
}

struct Received {
  can_frame frame{};
  ssize_t bytes = 0;
  std::optional<timeval> stamp;
  std::optional<std::uint32_t> dropped;
  int error = 0;  // errno of a failed recvmsg
};

/// Waits up to timeout_ms for one frame; nullopt on timeout.
std::optional<Received> receive(const Fd& s, int timeout_ms) {
  pollfd p{s.get(), POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
  Received r;
  iovec iov{&r.frame, sizeof r.frame};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))>
      control{};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control.data();
  msg.msg_controllen = control.size();
  r.bytes = ::recvmsg(s.get(), &msg, 0);
  if (r.bytes < 0) {
    r.error = errno;
    return r;
  }
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      r.stamp = tv;
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t n = 0;
      std::memcpy(&n, CMSG_DATA(c), sizeof n);
      r.dropped = n;
    }
  }
  return r;
}

double to_seconds(const timeval& tv) { return static_cast<double>(tv.tv_sec) + tv.tv_usec * 1e-6; }

double now_seconds() {
  timeval tv{};
  ::gettimeofday(&tv, nullptr);
  return to_seconds(tv);
}

/// Sets the interface up or down (needs CAP_NET_ADMIN). Returns errno, 0 on success.
int set_link_up(const std::string& iface, bool up) {
  Fd s(::socket(AF_INET, SOCK_DGRAM, 0));
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(s.get(), SIOCGIFFLAGS, &ifr) != 0) return errno;
  if (up) {
    ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
  } else {
    ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
  }
  return ::ioctl(s.get(), SIOCSIFFLAGS, &ifr) == 0 ? 0 : errno;
}

void drain(const Fd& s) {
  while (receive(s, 0)) {
  }
}

TEST(SocketCanVcan, FrameCrossesBetweenTwoSocketsWithKernelTimestamp) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = ahrs::test::can_test_iface();
  Fd tx = open_raw(iface);
  Fd rx = open_raw(iface);
  ASSERT_GE(tx.get(), 0) << std::strerror(errno);
  ASSERT_GE(rx.get(), 0) << std::strerror(errno);
  const int on = 1;
  ASSERT_EQ(::setsockopt(rx.get(), SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on), 0);

  const double before = now_seconds();
  const can_frame sent = make_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF, 0x01, 0x02, 0x03, 0x04});
  ASSERT_TRUE(send_frame(tx, sent)) << std::strerror(errno);
  const auto got = receive(rx, 2000);
  const double after = now_seconds();
  ASSERT_TRUE(got.has_value()) << "no frame within 2 s";
  EXPECT_EQ(got->bytes, static_cast<ssize_t>(CAN_MTU));
  EXPECT_EQ(got->frame.can_id, 0x123u);
  ASSERT_EQ(got->frame.len, 8);
  EXPECT_EQ(std::memcmp(got->frame.data, sent.data, 8), 0);
  ASSERT_TRUE(got->stamp.has_value()) << "SO_TIMESTAMP gave no control message";
  EXPECT_GE(to_seconds(*got->stamp), before - 0.001);
  EXPECT_LE(to_seconds(*got->stamp), after + 0.001);

  // The sending socket does not see its own frame (CAN_RAW_RECV_OWN_MSGS is off by default).
  EXPECT_FALSE(receive(tx, 100).has_value());
}

TEST(SocketCanVcan, ExtendedRemoteAndEmptyFramesKeepTheirFlags) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = ahrs::test::can_test_iface();
  Fd tx = open_raw(iface);
  Fd rx = open_raw(iface);
  ASSERT_GE(rx.get(), 0);
  const std::array<can_frame, 3> frames{
      make_frame(0x1ABCDEF0u | CAN_EFF_FLAG, {0x55}),
      make_frame(0x7FFu | CAN_RTR_FLAG, {}),
      make_frame(0x000u, {}),
  };
  for (const auto& f : frames) ASSERT_TRUE(send_frame(tx, f));
  for (const auto& f : frames) {
    const auto got = receive(rx, 2000);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->frame.can_id, f.can_id);
    EXPECT_EQ(got->frame.len, f.len);
  }
}

TEST(SocketCanVcan, ReceiveFilterPassesOnlyTheBlockOfIds) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = ahrs::test::can_test_iface();
  Fd tx = open_raw(iface);
  Fd rx = open_raw(iface);
  ASSERT_GE(rx.get(), 0);
  // 0x100..0x10F, standard frames only (the EFF bit is part of the mask).
  const can_filter filter{0x100, (CAN_SFF_MASK & ~0x00Fu) | CAN_EFF_FLAG | CAN_RTR_FLAG};
  ASSERT_EQ(::setsockopt(rx.get(), SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter), 0);
  const std::array<canid_t, 6> ids{0x0FF, 0x100, 0x200, 0x10F, 0x100u | CAN_EFF_FLAG, 0x110};
  for (canid_t id : ids) ASSERT_TRUE(send_frame(tx, make_frame(id, {1, 2})));
  std::vector<canid_t> got_ids;
  while (auto got = receive(rx, 200)) got_ids.push_back(got->frame.can_id);
  EXPECT_EQ(got_ids, (std::vector<canid_t>{0x100, 0x10F}));
}

TEST(SocketCanVcan, OverflowOfTheReceiveQueueIsCountedBySoRxqOvfl) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = ahrs::test::can_test_iface();
  Fd tx = open_raw(iface);
  Fd rx = open_raw(iface);
  ASSERT_GE(rx.get(), 0);
  const int on = 1;
  ASSERT_EQ(::setsockopt(rx.get(), SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on), 0);
  const int small = 4096;  // the kernel doubles it and enforces a minimum; a few dozen frames
  ASSERT_EQ(::setsockopt(rx.get(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small), 0);

  constexpr int kSent = 2000;
  int sent = 0;
  for (int i = 0; i < kSent; ++i) {
    const can_frame f =
        make_frame(0x321, {static_cast<std::uint8_t>(i & 0xFF), static_cast<std::uint8_t>(i >> 8)});
    // vcan has no TX queue limit that matters here; a full socket send buffer would give ENOBUFS.
    if (send_frame(tx, f)) {
      ++sent;
    } else {
      ASSERT_EQ(errno, ENOBUFS) << std::strerror(errno);
      ::usleep(1000);
      --i;
    }
  }
  int received = 0;
  while (auto got = receive(rx, 200)) {
    ASSERT_EQ(got->bytes, static_cast<ssize_t>(CAN_MTU));
    ++received;
  }
  // Each frame carries the socket's drop count at the time it was queued, so the frames that
  // filled the queue say 0; a frame queued after the overflow carries the total.
  ASSERT_TRUE(send_frame(tx, make_frame(0x321, {0xFF})));
  const auto marker = receive(rx, 2000);
  ASSERT_TRUE(marker.has_value());
  ASSERT_TRUE(marker->dropped.has_value()) << "SO_RXQ_OVFL gave no control message";
  const std::uint32_t dropped = *marker->dropped;
  EXPECT_EQ(sent, kSent);
  EXPECT_GT(dropped, 0u) << "the small receive buffer should have overflowed";
  EXPECT_LT(received, kSent);
  EXPECT_EQ(received + static_cast<int>(dropped), kSent)
      << "received " << received << " dropped " << dropped;
}

TEST(SocketCanVcan, InterfaceDownIsReportedAsEnetdownAndTheSocketWorksAfterUp) {
  AHRS_REQUIRE_VCAN();
  const std::string iface = ahrs::test::can_test_iface();
  Fd tx = open_raw(iface);
  Fd rx = open_raw(iface);
  ASSERT_GE(rx.get(), 0);
  const int down = set_link_up(iface, false);
  if (down == EPERM || down == EACCES) {
    if (ahrs::test::vcan_required()) FAIL() << "no permission to set " << iface << " down";
    GTEST_SKIP() << "needs CAP_NET_ADMIN to take " << iface << " down";
  }
  ASSERT_EQ(down, 0) << std::strerror(down);
  // A bound socket learns of the interface going down as one ENETDOWN error.
  const auto err = receive(rx, 2000);
  const int up = set_link_up(iface, true);
  ASSERT_EQ(up, 0) << std::strerror(up);
  ASSERT_TRUE(err.has_value()) << "no error reported on the bound socket";
  EXPECT_LT(err->bytes, 0);
  EXPECT_EQ(err->error, ENETDOWN);
  drain(rx);

  // The same sockets carry frames again once the interface is up. The sending socket was told
  // too: its pending ENETDOWN comes out of the first call on it.
  const auto tx_err = receive(tx, 100);
  ASSERT_TRUE(tx_err.has_value()) << "no error reported on the sending socket";
  EXPECT_EQ(tx_err->error, ENETDOWN);
  ASSERT_TRUE(send_frame(tx, make_frame(0x42, {7}))) << std::strerror(errno);
  const auto got = receive(rx, 2000);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->bytes, static_cast<ssize_t>(CAN_MTU));
  EXPECT_EQ(got->frame.can_id, 0x42u);
}

}  // namespace
