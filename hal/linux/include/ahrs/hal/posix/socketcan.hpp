// SocketCAN (Linux CAN_RAW sockets) behind hal::CanBus, done the way can-utils candump.c does it:
//
//  - a CAN_RAW socket bound to the interface's index (if_nametoindex; "any" binds to all);
//  - CAN_RAW_FILTER with our IDs (an empty filter list receives everything) and, optionally,
//    CAN_RAW_ERR_FILTER = CAN_ERR_MASK so that controller error frames arrive and are counted;
//  - every read through recvmsg(2) with control messages: SO_TIMESTAMPNS (kernel receive time,
//    nanoseconds, CLOCK_REALTIME; SO_TIMESTAMP in microseconds where NS is refused) and
//    SO_RXQ_OVFL (the socket's cumulative count of frames the kernel dropped because our receive
//    queue was full);
//  - the byte count of each read checked against CAN_MTU (16 bytes, struct can_frame); anything
//    else (e.g. a CAN FD frame of CANFD_MTU) is counted and skipped.
//
//   ahrs::hal::posix::SocketCan can;
//   ahrs::hal::posix::SocketCanOptions opt;
//   opt.filters = {{.id = 0x100, .mask = 0x7F0}};      // 0x100..0x10F, standard IDs
//   if (!can.open("vcan0", opt).ok()) fprintf(stderr, "%s\n", can.error_text().c_str());
//   auto rx = can.receive_detailed(100);                 // kDeadlineExceeded after 100 ms
//   if (rx) use(rx->frame, rx->kernel_time_ns, rx->error_frame);
//
// Interface down and up (`ip link set vcan0 down; ... up`): the kernel reports ENETDOWN once on
// the bound socket; receive_detailed() returns kUnavailable with link_down() true, the socket
// stays bound and frames flow again when the interface comes back up. The interface being deleted
// (ENODEV) unbinds the socket: receive_detailed() returns kUnavailable with needs_reopen() true
// and the caller opens again (the host's frame source does that with back-off).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ahrs/hal/can.hpp"
#include "ahrs/status.hpp"

namespace ahrs::hal::posix {

/// One receive filter: a frame passes when (frame_id & mask) == (id & mask), and its ID kind
/// (standard/extended) is `extended` (the kind is always part of the match).
struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0x7FF;
  bool extended = false;
};

/// Options of SocketCan::open().
struct SocketCanOptions {
  std::vector<CanIdFilter> filters;  ///< empty: receive every data frame
  bool error_frames = true;          ///< also receive controller error frames (counted)
  bool loopback = true;              ///< CAN_RAW_LOOPBACK: other sockets here see our frames
  bool receive_own = false;          ///< CAN_RAW_RECV_OWN_MSGS: this socket sees its own frames
  /// Receive buffer request (0: kernel default). SO_RCVBUFFORCE first (allowed with
  /// CAP_NET_ADMIN, past net.core.rmem_max), else SO_RCVBUF (capped at rmem_max). The kernel
  /// doubles the figure for its bookkeeping; rcvbuf_bytes() tells what was granted.
  int rcvbuf_bytes = 0;
};

/// A received frame with what recvmsg told about it.
struct CanRx {
  hal::CanFrame frame;               ///< data frame (frame.timestamp_us: kernel time, monotonic)
  bool error_frame = false;          ///< a controller error frame (frame.id = error class bits)
  std::uint64_t kernel_time_ns = 0;  ///< kernel receive time, CLOCK_REALTIME, ns since epoch
  std::uint32_t kernel_drops = 0;    ///< SO_RXQ_OVFL: cumulative drops on this socket
};

/// Counters since open().
struct SocketCanCounters {
  std::uint64_t frames = 0;        ///< data frames received
  std::uint64_t error_frames = 0;  ///< error frames received
  std::uint64_t bad_size = 0;      ///< reads whose byte count was not CAN_MTU (skipped)
  std::uint64_t kernel_drops = 0;  ///< latest SO_RXQ_OVFL value (frames lost in the kernel)
  std::uint64_t link_down = 0;     ///< ENETDOWN reports
  std::uint64_t tx_frames = 0;     ///< frames handed to the kernel
  std::uint64_t tx_full = 0;       ///< sends refused because the queue was full (ENOBUFS)
};

/// A SocketCAN CAN_RAW socket. Move-only; closes on destruction.
class SocketCan : public hal::CanBus {
 public:
  SocketCan() = default;
  ~SocketCan() override;
  SocketCan(SocketCan&& other) noexcept;
  SocketCan& operator=(SocketCan&& other) noexcept;
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  /// Opens a CAN_RAW socket on `interface` ("vcan0", "can0"). kNotFound when no such interface
  /// exists (error_text(): "no such CAN interface vcan0"), kUnavailable when this kernel has no
  /// CAN support (socket(PF_CAN) fails), kInvalidArgument for too many filters.
  Status open(const std::string& interface, const SocketCanOptions& options = {});
  void close();
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] const std::string& interface() const { return interface_; }

  /// The next data or error frame, waiting at most `timeout_ms`. kDeadlineExceeded when nothing
  /// arrived, kUnavailable when the link went down (link_down()) or the interface vanished
  /// (needs_reopen()).
  Result<CanRx> receive_detailed(std::uint32_t timeout_ms);

  /// True after ENETDOWN until a frame arrives again.
  [[nodiscard]] bool link_down() const { return link_down_; }
  /// True after ENODEV (interface deleted): close() and open() again.
  [[nodiscard]] bool needs_reopen() const { return needs_reopen_; }
  /// Asks the kernel whether the interface is up (SIOCGIFFLAGS IFF_UP and IFF_RUNNING).
  [[nodiscard]] bool interface_up() const;

  [[nodiscard]] const SocketCanCounters& counters() const { return counters_; }
  [[nodiscard]] const std::string& error_text() const { return error_; }

  /// Kernel's per-socket receive timestamp capability in use: "ns" (SO_TIMESTAMPNS), "us".
  [[nodiscard]] const char* timestamp_kind() const { return timestamp_ns_ ? "ns" : "us"; }
  /// The receive buffer the kernel granted (getsockopt SO_RCVBUF), bytes; 0 when not open.
  [[nodiscard]] int rcvbuf_bytes() const { return rcvbuf_bytes_; }

 private:
  Status DoSend(const hal::CanFrame& frame) override;
  /// Data frames only; error frames are counted and skipped.
  Result<hal::CanFrame> DoReceive(std::uint32_t timeout_ms) override;
  [[nodiscard]] hal::CanBusState DoState() const override { return state_; }

  Status fail(StatusCode code, const std::string& what, int err);

  int fd_ = -1;
  std::string interface_;
  bool timestamp_ns_ = true;
  int rcvbuf_bytes_ = 0;
  bool link_down_ = false;
  bool needs_reopen_ = false;
  hal::CanBusState state_ = hal::CanBusState::kErrorActive;
  SocketCanCounters counters_;
  std::string error_;
};

}  // namespace ahrs::hal::posix
