// SocketCAN CAN_RAW backend (see socketcan.hpp).
#include "ahrs/hal/posix/socketcan.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

#include "ahrs/hal/posix/monotonic_clock.hpp"

namespace ahrs::hal::posix {
namespace {

std::uint64_t to_ns(const timespec& ts) {
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

// Maps a CLOCK_REALTIME instant to CLOCK_MONOTONIC microseconds using the current offset.
std::uint64_t realtime_ns_to_monotonic_us(std::uint64_t realtime_ns) {
  timespec rt{};
  timespec mono{};
  clock_gettime(CLOCK_REALTIME, &rt);
  clock_gettime(CLOCK_MONOTONIC, &mono);
  const std::int64_t offset_ns =
      static_cast<std::int64_t>(to_ns(rt)) - static_cast<std::int64_t>(to_ns(mono));
  const std::int64_t mono_ns = static_cast<std::int64_t>(realtime_ns) - offset_ns;
  return mono_ns > 0 ? static_cast<std::uint64_t>(mono_ns) / 1000u : 0u;
}

}  // namespace

SocketCan::~SocketCan() { close(); }

SocketCan::SocketCan(SocketCan&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      interface_(std::move(other.interface_)),
      timestamp_ns_(other.timestamp_ns_),
      link_down_(other.link_down_),
      needs_reopen_(other.needs_reopen_),
      state_(other.state_),
      counters_(other.counters_),
      error_(std::move(other.error_)) {}

SocketCan& SocketCan::operator=(SocketCan&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    interface_ = std::move(other.interface_);
    timestamp_ns_ = other.timestamp_ns_;
    link_down_ = other.link_down_;
    needs_reopen_ = other.needs_reopen_;
    state_ = other.state_;
    counters_ = other.counters_;
    error_ = std::move(other.error_);
  }
  return *this;
}

Status SocketCan::fail(StatusCode code, const std::string& what, int err) {
  error_ = interface_ + ": " + what;
  if (err != 0) {
    error_ += ": ";
    error_ += std::strerror(err);
  }
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  return code;
}

Status SocketCan::open(const std::string& interface, const SocketCanOptions& options) {
  close();
  interface_ = interface;
  error_.clear();
  counters_ = {};
  link_down_ = false;
  needs_reopen_ = false;
  state_ = hal::CanBusState::kErrorActive;

  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    return fail(StatusCode::kInvalidArgument, "bad interface name", 0);
  }
  if (options.filters.size() > 512) {
    return fail(StatusCode::kInvalidArgument, "too many CAN filters", 0);
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    return fail(StatusCode::kUnavailable, "cannot create a CAN_RAW socket (no SocketCAN?)", errno);
  }

  int ifindex = 0;  // 0: all CAN interfaces ("any", as candump)
  if (interface != "any") {
    ifindex = static_cast<int>(::if_nametoindex(interface.c_str()));
    if (ifindex == 0) return fail(StatusCode::kNotFound, "no such CAN interface " + interface, 0);
  }

  // Filters first, then bind (candump order), so that nothing unwanted is queued in between.
  std::vector<can_filter> filters;
  filters.reserve(options.filters.size());
  for (const auto& f : options.filters) {
    can_filter k{};
    if (f.extended) {
      k.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
      k.can_mask = (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else {
      k.can_id = f.id & CAN_SFF_MASK;
      k.can_mask = (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    filters.push_back(k);
  }
  if (!filters.empty()) {
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
      return fail(StatusCode::kInvalidArgument, "CAN_RAW_FILTER refused", errno);
    }
  }
  if (options.error_frames) {
    can_err_mask_t mask = CAN_ERR_MASK;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) != 0) {
      return fail(StatusCode::kInvalidArgument, "CAN_RAW_ERR_FILTER refused", errno);
    }
  }
  const int loopback = options.loopback ? 1 : 0;
  const int own = options.receive_own ? 1 : 0;
  ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof loopback);
  ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own);
  if (options.rcvbuf_bytes > 0 &&
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &options.rcvbuf_bytes,
                   sizeof options.rcvbuf_bytes) != 0) {
    // Without CAP_NET_ADMIN: as much as net.core.rmem_max allows.
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options.rcvbuf_bytes, sizeof options.rcvbuf_bytes);
  }
  socklen_t len = sizeof rcvbuf_bytes_;
  if (::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_bytes_, &len) != 0) rcvbuf_bytes_ = 0;

  const int on = 1;
  timestamp_ns_ = ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
  if (!timestamp_ns_ && ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0) {
    return fail(StatusCode::kUnavailable, "SO_TIMESTAMP refused", errno);
  }
  if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) {
    return fail(StatusCode::kUnavailable, "SO_RXQ_OVFL refused", errno);
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    return fail(e == ENODEV ? StatusCode::kNotFound : StatusCode::kUnavailable,
                "cannot bind to " + interface, e);
  }
  return Status::Ok();
}

void SocketCan::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  rcvbuf_bytes_ = 0;
}

bool SocketCan::interface_up() const {
  if (fd_ < 0 || interface_ == "any") return fd_ >= 0;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) != 0) return false;
  return (ifr.ifr_flags & IFF_UP) != 0 && (ifr.ifr_flags & IFF_RUNNING) != 0;
}

Result<CanRx> SocketCan::receive_detailed(std::uint32_t timeout_ms) {
  if (fd_ < 0) {
    error_ = interface_ + ": not open";
    return StatusCode::kFailedPrecondition;
  }
  const std::int64_t deadline = monotonic_now_ms() + static_cast<std::int64_t>(timeout_ms);
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    // Room for both control messages (timestamp and drop counter).
    alignas(cmsghdr) unsigned char ctrl[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(timeval)) +
                                        CMSG_SPACE(sizeof(std::uint32_t))];
    sockaddr_can from{};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl;
    msg.msg_controllen = sizeof ctrl;

    const ssize_t n = ::recvmsg(fd_, &msg, 0);
    if (n < 0) {
      const int e = errno;
      if (e == EINTR) continue;
      if (e == EAGAIN || e == EWOULDBLOCK) {
        const std::int64_t rem = deadline - monotonic_now_ms();
        if (rem <= 0) return StatusCode::kDeadlineExceeded;
        pollfd p{fd_, POLLIN, 0};
        const int r = ::poll(&p, 1, static_cast<int>(rem));
        if (r < 0 && errno != EINTR) {
          error_ = interface_ + ": poll failed: " + std::strerror(errno);
          return StatusCode::kInternal;
        }
        if (r == 0) return StatusCode::kDeadlineExceeded;
        continue;  // readable, or an error is pending on the socket: recvmsg reports it
      }
      if (e == ENETDOWN) {
        ++counters_.link_down;
        link_down_ = true;
        error_ = interface_ + ": interface went down (ENETDOWN)";
        return StatusCode::kUnavailable;
      }
      if (e == ENODEV || e == ENXIO) {
        needs_reopen_ = true;
        error_ = interface_ + ": interface vanished (" + std::strerror(e) + ")";
        return StatusCode::kUnavailable;
      }
      error_ = interface_ + ": recvmsg failed: " + std::strerror(e);
      return StatusCode::kUnavailable;
    }
    if (static_cast<std::size_t>(n) != CAN_MTU) {
      ++counters_.bad_size;  // CAN FD (CANFD_MTU) or a truncated read: not ours
      continue;
    }

    CanRx rx;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        rx.kernel_time_ns = to_ns(ts);
      } else if (c->cmsg_type == SO_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        rx.kernel_time_ns = static_cast<std::uint64_t>(tv.tv_sec) * 1000000000ull +
                            static_cast<std::uint64_t>(tv.tv_usec) * 1000ull;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        rx.kernel_drops = drops;
        counters_.kernel_drops = drops;
      }
    }
    if (rx.kernel_time_ns == 0) {  // no control message: take the time now
      timespec ts{};
      clock_gettime(CLOCK_REALTIME, &ts);
      rx.kernel_time_ns = to_ns(ts);
    }
    link_down_ = false;

    rx.frame.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
    rx.frame.remote = (cf.can_id & CAN_RTR_FLAG) != 0;
    rx.error_frame = (cf.can_id & CAN_ERR_FLAG) != 0;
    rx.frame.id = rx.error_frame ? (cf.can_id & CAN_ERR_MASK)
                                 : (cf.can_id & (rx.frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK));
    rx.frame.dlc = cf.len > 8 ? 8 : cf.len;
    for (std::size_t i = 0; i < 8; ++i) rx.frame.data[i] = static_cast<std::byte>(cf.data[i]);
    rx.frame.timestamp_us = realtime_ns_to_monotonic_us(rx.kernel_time_ns);

    if (rx.error_frame) {
      ++counters_.error_frames;
      if (cf.can_id & CAN_ERR_BUSOFF) {
        state_ = hal::CanBusState::kBusOff;
      } else if (cf.can_id & CAN_ERR_RESTARTED) {
        state_ = hal::CanBusState::kErrorActive;
      } else if (cf.can_id & CAN_ERR_CRTL) {
        if (cf.data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
          state_ = hal::CanBusState::kErrorPassive;
        } else if (cf.data[1] & CAN_ERR_CRTL_ACTIVE) {
          state_ = hal::CanBusState::kErrorActive;
        }
      }
    } else {
      ++counters_.frames;
    }
    return rx;
  }
}

Result<hal::CanFrame> SocketCan::DoReceive(std::uint32_t timeout_ms) {
  const std::int64_t deadline = monotonic_now_ms() + static_cast<std::int64_t>(timeout_ms);
  for (;;) {
    const std::int64_t rem = deadline - monotonic_now_ms();
    auto rx = receive_detailed(rem > 0 ? static_cast<std::uint32_t>(rem) : 0u);
    if (!rx.ok()) return rx.status();
    if (!rx->error_frame) return rx->frame;
  }
}

Status SocketCan::DoSend(const hal::CanFrame& frame) {
  if (fd_ < 0) {
    error_ = interface_ + ": not open";
    return StatusCode::kFailedPrecondition;
  }
  can_frame cf{};
  cf.can_id =
      frame.extended ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  if (frame.remote) cf.can_id |= CAN_RTR_FLAG;
  cf.len = frame.dlc;
  for (std::size_t i = 0; i < frame.dlc && i < 8; ++i) {
    cf.data[i] = static_cast<__u8>(frame.data[i]);
  }
  for (;;) {
    const ssize_t n = ::write(fd_, &cf, CAN_MTU);
    if (n == static_cast<ssize_t>(CAN_MTU)) {
      ++counters_.tx_frames;
      return Status::Ok();
    }
    if (n < 0 && errno == EINTR) continue;
    const int e = n < 0 ? errno : EIO;
    if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK) {
      ++counters_.tx_full;
      return StatusCode::kResourceExhausted;
    }
    if (e == ENODEV || e == ENXIO) needs_reopen_ = true;
    if (e == ENETDOWN) link_down_ = true;
    error_ = interface_ + ": send failed: " + std::strerror(e);
    return StatusCode::kUnavailable;
  }
}

}  // namespace ahrs::hal::posix
