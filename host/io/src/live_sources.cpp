// Live sources: serial (with reconnect) and SocketCAN (see source.hpp).
#include <time.h>

#include <algorithm>
#include <array>
#include <cstdio>

#include "ahrs/can_layout.hpp"
#include "ahrs/hal/posix/monotonic_clock.hpp"
#include "ahrs/hal/posix/serial_port.hpp"
#include "ahrs/hal/posix/socketcan.hpp"
#include "ahrs/io/source.hpp"

namespace ahrs::io {
namespace {

void sleep_ms(std::int64_t ms) {
  if (ms <= 0) return;
  timespec ts{static_cast<time_t>(ms / 1000), static_cast<long>((ms % 1000) * 1000000)};
  while (nanosleep(&ts, &ts) != 0) {
  }
}

constexpr std::int64_t kBackoffFirstMs = 100;
constexpr std::int64_t kBackoffMaxMs = 2000;

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

// ---------------------------------------------------------------------------------------------

/// A live source whose device can vanish: the link state and the retry back-off (100 ms doubling
/// to 2 s) that the serial and the CAN source share.
class ReconnectingSource : public FrameSource {
 protected:
  /// The link went down at t_us (count: a real drop-out, not "not there yet at start").
  void mark_down(std::int64_t t_us, const std::string& why, bool count) {
    link_.up = false;
    if (count) ++link_.disconnects;
    link_.last_error = why;
    down_since_us_ = t_us;
    link_.down_since_us = t_us;
    backoff_ms_ = kBackoffFirstMs;
    next_retry_ms_ = hal::posix::monotonic_now_ms() + backoff_ms_;
  }

  /// True when the next reopen attempt is not due yet (after sleeping at most timeout_ms).
  bool retry_not_due(std::uint32_t timeout_ms) const {
    const std::int64_t now = hal::posix::monotonic_now_ms();
    if (now >= next_retry_ms_) return false;
    sleep_ms(std::min<std::int64_t>(next_retry_ms_ - now, timeout_ms));
    return true;
  }

  /// A reopen attempt failed: remember why and back off further.
  void retry_failed(const std::string& why) {
    link_.last_error = why;
    backoff_ms_ = std::min(backoff_ms_ * 2, kBackoffMaxMs);
    next_retry_ms_ = hal::posix::monotonic_now_ms() + backoff_ms_;
  }

  /// The link is back at t_us. Both live sources count reconnects this one way: only after a
  /// counted disconnect (reconnects <= disconnects), so a device or interface that was absent at
  /// start-up and appears later is neither a disconnect nor a reconnect. Returns the outage, s.
  double mark_up(std::int64_t t_us) {
    const double gap_s = down_for_s(t_us);
    link_.outage_s += std::max(0.0, gap_s);
    link_.up = true;
    if (link_.reconnects < link_.disconnects) ++link_.reconnects;
    return gap_s;
  }

  /// Seconds since mark_down() at t_us.
  [[nodiscard]] double down_for_s(std::int64_t t_us) const {
    return static_cast<double>(t_us - down_since_us_) * 1e-6;
  }

 private:
  std::int64_t down_since_us_ = 0;
  std::int64_t backoff_ms_ = kBackoffFirstMs;
  std::int64_t next_retry_ms_ = 0;
};

// ---------------------------------------------------------------------------------------------

class SerialSource final : public ReconnectingSource {
 public:
  SerialSource(std::string path, std::uint32_t baud, bool flush_input)
      : path_(std::move(path)), baud_(baud), flush_input_(flush_input) {}

  host::Expected<void> start(bool wait) {
    const Status s = port_.open(path_, {.baud = baud_, .flush_input = flush_input_});
    if (s.ok()) return {};
    if (!wait || s.code() == StatusCode::kInvalidArgument) {
      return host::Error{s.code(), port_.error_text()};
    }
    mark_down(realtime_now_us(), port_.error_text(), /*count=*/false);
    return {};
  }

  host::Expected<void> poll(ChunkHandler& handler, std::uint32_t timeout_ms) override {
    if (!port_.is_open()) {
      if (retry_not_due(timeout_ms)) return {};
      if (!port_.reopen().ok()) {
        retry_failed(port_.error_text());
        return {};
      }
      const std::int64_t t = realtime_now_us();
      const double gap_s = mark_up(t);
      handler.on_link(true, t, path_ + ": device is back after " + seconds_text(gap_s));
    }
    auto r = port_.read(buf_, timeout_ms);
    if (r.ok()) {
      handler.on_bytes(realtime_now_us(),
                       std::span<const char>(reinterpret_cast<const char*>(buf_.data()), *r));
      return {};
    }
    if (r.status().code() == StatusCode::kDeadlineExceeded) return {};
    // Any other error: the device is gone (or unusable): close, report, retry with back-off.
    const std::string why = port_.error_text();
    port_.close();
    const std::int64_t t = realtime_now_us();
    mark_down(t, why, /*count=*/true);
    handler.on_link(false, t, why + "; retrying");
    return {};
  }

  [[nodiscard]] SourceKind kind() const override { return SourceKind::kSerial; }
  [[nodiscard]] std::string describe() const override {
    return "serial " + path_ + " @ " + std::to_string(baud_);
  }

 private:
  std::string path_;
  std::uint32_t baud_;
  bool flush_input_ = true;
  hal::posix::SerialPort port_;
  std::array<std::byte, 4096> buf_{};
};

// ---------------------------------------------------------------------------------------------

class CanSource final : public ReconnectingSource {
 public:
  /// Socket receive buffer asked for (the kernel grants twice that): a stall of this process of
  /// more than 10 s at the board's 100 Hz (300 frames a second) loses nothing, against about
  /// 0.9 s with the kernel's default buffer (docs/host.md, SocketCan test).
  static constexpr int kReceiveBufferBytes = 2 * 1024 * 1024;

  CanSource(std::string interface, std::uint16_t base_id)
      : interface_(std::move(interface)), base_id_(base_id) {
    for (std::uint32_t i = 0; i < ahrs::kIdCount; ++i) {
      options_.filters.push_back({.id = base_id_ + i, .mask = 0x7FF, .extended = false});
    }
    options_.error_frames = true;
    options_.rcvbuf_bytes = kReceiveBufferBytes;
  }

  host::Expected<void> start(bool wait) {
    const Status s = can_.open(interface_, options_);
    if (s.ok()) return {};
    if (!wait || s.code() == StatusCode::kUnavailable) {  // kUnavailable: no SocketCAN at all
      return host::Error{s.code(), can_.error_text()};
    }
    mark_down(realtime_now_us(), can_.error_text(), false);
    reopen_ = true;
    return {};
  }

  host::Expected<void> poll(ChunkHandler& handler, std::uint32_t timeout_ms) override {
    if (reopen_) {
      if (retry_not_due(timeout_ms)) return {};
      if (!can_.open(interface_, options_).ok()) {
        retry_failed(can_.error_text());
        return {};
      }
      reopen_ = false;
      drops_base_ += last_drops_;  // a new socket counts its drops from zero
      last_drops_ = 0;
    }
    // One blocking wait, then drain what is queued without waiting.
    std::uint32_t wait = timeout_ms;
    for (int i = 0; i < 256; ++i) {
      auto rx = can_.receive_detailed(wait);
      wait = 0;
      if (!rx.ok()) {
        if (rx.status().code() == StatusCode::kDeadlineExceeded) break;
        const std::int64_t t = realtime_now_us();
        if (link_.up) {
          mark_down(t, can_.error_text(), true);
          handler.on_link(false, t, can_.error_text() + "; waiting for it to come back");
        }
        if (can_.needs_reopen()) {
          can_.close();
          reopen_ = true;
        } else if (rx.status().code() != StatusCode::kUnavailable) {
          return host::Error{rx.status().code(), can_.error_text()};
        }
        break;
      }
      const std::int64_t t_us = static_cast<std::int64_t>((rx->kernel_time_ns + 500) / 1000);
      if (!link_.up) {
        const double gap_s = mark_up(t_us);
        handler.on_link(true, t_us, interface_ + ": frames again after " + seconds_text(gap_s));
      }
      last_drops_ = rx->kernel_drops;
      link_.can_kernel_drops = drops_base_ + last_drops_;
      link_.can_bad_size = can_.counters().bad_size;
      handler.on_can(t_us, rx->frame, rx->error_frame, interface_);
    }
    return {};
  }

  [[nodiscard]] SourceKind kind() const override { return SourceKind::kCan; }
  [[nodiscard]] std::string describe() const override { return "can " + interface_; }

 private:
  std::string interface_;
  std::uint16_t base_id_;
  hal::posix::SocketCanOptions options_;
  hal::posix::SocketCan can_;
  bool reopen_ = false;
  std::uint64_t drops_base_ = 0;
  std::uint32_t last_drops_ = 0;
};

}  // namespace

std::int64_t realtime_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + (ts.tv_nsec + 500) / 1000;
}

std::string_view to_string(SourceKind k) {
  switch (k) {
    case SourceKind::kSerial:
      return "serial";
    case SourceKind::kCan:
      return "can";
    case SourceKind::kRawLog:
      return "raw log";
    case SourceKind::kCandumpLog:
      return "candump log";
    case SourceKind::kPlainBytes:
      return "plain bytes";
  }
  return "unknown";
}

host::Error end_of_input() { return host::Error{StatusCode::kOutOfRange, "end of input"}; }

host::Expected<std::unique_ptr<FrameSource>> open_serial_source(const std::string& path,
                                                                std::uint32_t baud, bool wait,
                                                                bool flush_input) {
  if (!hal::posix::is_supported_baud(baud)) {
    return host::Error{"unsupported baud rate " + std::to_string(baud) +
                       " (use 115200, 230400, 460800 or 921600)"};
  }
  auto s = std::make_unique<SerialSource>(path, baud, flush_input);
  if (auto started = s->start(wait); !started) return started.error();
  return std::unique_ptr<FrameSource>(std::move(s));
}

host::Expected<std::unique_ptr<FrameSource>> open_can_source(const std::string& interface,
                                                             std::uint16_t base_id, bool wait) {
  if (!ahrs::CanLayout{base_id}.validate().ok()) {
    return host::Error{StatusCode::kOutOfRange,
                       "CAN base ID out of range (base + 9 must be <= 0x7FF)"};
  }
  auto s = std::make_unique<CanSource>(interface, base_id);
  if (auto started = s->start(wait); !started) return started.error();
  return std::unique_ptr<FrameSource>(std::move(s));
}

}  // namespace ahrs::io
