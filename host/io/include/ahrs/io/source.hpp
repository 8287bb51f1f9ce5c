// Frame sources: where the host's bytes and CAN frames come from.
//
//   serial   a tty in raw mode (hal/linux SerialPort). When the device disappears (USB adapter
//            unplugged, pty master closed, the path gone or replaced), the source reports it,
//            keeps running, re-opens the path with back-off (100 ms doubling to 2 s) and resumes
//            when it is back, counting the outage (LinkStats).
//   can      a SocketCAN CAN_RAW socket (hal/linux SocketCan) filtered to our ten IDs plus error
//            frames, kernel receive timestamps, kernel drop counter. Interface down: reported,
//            the socket stays bound and frames resume when it is up again; interface deleted:
//            re-opened with back-off.
//   log      a recorded file, auto-detected from its first line: an ahrs raw log (raw_log.hpp),
//            a candump -l log (candump_log.hpp), or otherwise plain bytes (e.g. `cat /dev/ttyUSB0
//            > file`, or `ahrs-board-sim --out FILE`), read with zlib so ".gz" files work too.
//            As fast as possible, or paced by the recorded times (`realtime`, `speed`).
//
// Every chunk carries the host receive time in microseconds since the epoch (CLOCK_REALTIME,
// rounded to the microsecond so that a recorded log replays with exactly the times the live run
// used).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "ahrs/hal/can.hpp"
#include "ahrs/host/expected.hpp"

namespace ahrs::io {

/// Receives what a source delivers.
class ChunkHandler {
 public:
  virtual void on_bytes(std::int64_t t_us, std::span<const char> bytes) = 0;
  virtual void on_can(std::int64_t t_us, const hal::CanFrame& frame, bool error_frame,
                      std::string_view interface) = 0;
  /// The link went down (`up` false) or came back (`up` true); `message` says what happened.
  virtual void on_link(bool up, std::int64_t t_us, std::string_view message) = 0;

 protected:
  ~ChunkHandler() = default;
};

/// Link health of a live source.
struct LinkStats {
  bool up = true;
  /// Losses of a link that was up (a device or interface absent at start-up is not one).
  std::uint64_t disconnects = 0;
  /// Recoveries after a counted disconnect, serial and CAN alike (so reconnects <= disconnects).
  std::uint64_t reconnects = 0;
  double outage_s = 0.0;                 ///< total time without link, s (closed outages)
  std::int64_t down_since_us = 0;        ///< start of the current outage (valid while !up)
  std::uint64_t can_kernel_drops = 0;    ///< SO_RXQ_OVFL (CAN)
  std::uint64_t can_bad_size = 0;        ///< reads not of CAN_MTU bytes (CAN)
  std::uint64_t log_malformed = 0;       ///< malformed log lines (logs)
  std::uint64_t log_fd_frames = 0;       ///< CAN FD lines skipped (candump logs)
  std::uint64_t log_first_bad_line = 0;  ///< line number of the first malformed line
  std::string last_error;
};

enum class SourceKind : std::uint8_t { kSerial, kCan, kRawLog, kCandumpLog, kPlainBytes };
std::string_view to_string(SourceKind k);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Waits at most `timeout_ms` and delivers what arrived. Ok; an error with kOutOfRange at the
  /// end of a log; any other error is fatal (its message says why).
  virtual host::Expected<void> poll(ChunkHandler& handler, std::uint32_t timeout_ms) = 0;
  [[nodiscard]] virtual SourceKind kind() const = 0;
  /// e.g. "serial /dev/ttyUSB0 @ 115200", "can vcan0", "raw log flight.log".
  [[nodiscard]] virtual std::string describe() const = 0;
  /// Logs: fraction read (0..1); live sources: -1.
  [[nodiscard]] virtual double progress() const { return -1.0; }
  [[nodiscard]] const LinkStats& link() const { return link_; }

 protected:
  LinkStats link_;
};

/// The error a log source returns at its end (code kOutOfRange).
host::Error end_of_input();

/// Opens a serial port. A missing device at start is an error unless `wait` (then the source
/// starts down and retries); the message names the device. `flush_input`: discard what the
/// port received before (false: a caller that just talked to the board on it keeps its bytes).
host::Expected<std::unique_ptr<FrameSource>> open_serial_source(const std::string& path,
                                                                std::uint32_t baud, bool wait,
                                                                bool flush_input = true);

/// Opens a SocketCAN interface with filters for IDs base .. base + 9. A missing interface is an
/// error unless `wait`.
host::Expected<std::unique_ptr<FrameSource>> open_can_source(const std::string& interface,
                                                             std::uint16_t base_id, bool wait);

/// Options of a log source.
struct LogOptions {
  bool realtime = false;          ///< pace by the recorded receive times
  double speed = 1.0;             ///< with realtime: time scale (2 = twice as fast)
  std::string candump_interface;  ///< candump logs: only this interface ("" = all)
  /// "" (detect), "raw", "candump" or "plain": the log's format, forced.
  std::string format;
};

/// The names LogOptions::format accepts ("" aside).
inline constexpr std::string_view kLogFormatNames[] = {"raw", "candump", "plain"};

/// The format of a log from its first lines (`head`: the start of the file): a raw log by its
/// header line, or without it by lines "SECONDS.MICROS DATA"; a candump log by its lines; blank
/// lines, '#' comments and malformed lines in between do not decide. Else plain bytes.
SourceKind detect_log_format(std::string_view head);

/// Opens a recorded log (format detected, or LogOptions::format). Errors (missing file,
/// unreadable) name the path.
host::Expected<std::unique_ptr<FrameSource>> open_log_source(const std::string& path,
                                                             const LogOptions& options);

/// CLOCK_REALTIME now, microseconds since the epoch.
std::int64_t realtime_now_us();

}  // namespace ahrs::io
