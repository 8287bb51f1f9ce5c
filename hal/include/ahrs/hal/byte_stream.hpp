// Byte streams: the UART of the board, a pty, a tty, a file, stdout (Pigweed pw_stream style).
//
// Writes never block: `write()` queues what fits and says how much that was. The firmware checks
// `write_space()` first and drops a whole frame when it does not fit (frames are never torn).
//
//   ahrs::hal::ByteWriter& uart = ...;
//   if (uart.write_space() >= frame.size()) {
//     ahrs::Result<std::size_t> n = uart.write(frame);  // n == frame.size() on success
//   } else {
//     ++frames_dropped;
//   }
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/status.hpp"

namespace ahrs::hal {

/// Sending side of a byte stream (UART TX, pty master, file, socket).
class ByteWriter {
 public:
  virtual ~ByteWriter() = default;

  /// Non-blocking: queues as many bytes of `data` as fit now and returns how many (0 when the TX
  /// queue is full). kUnavailable when the link has gone for good (peer closed, device vanished,
  /// EIO); the caller should stop writing then.
  Result<std::size_t> write(std::span<const std::byte> data) {
    if (data.empty()) return std::size_t{0};
    return DoWrite(data);
  }

  /// Bytes that a `write()` issued now would accept at least (free space in the TX queue).
  [[nodiscard]] std::size_t write_space() const { return DoWriteSpace(); }

 private:
  virtual Result<std::size_t> DoWrite(std::span<const std::byte> data) = 0;
  [[nodiscard]] virtual std::size_t DoWriteSpace() const = 0;
};

/// Receiving side of a byte stream (UART RX, serial port, pty, file).
class ByteReader {
 public:
  virtual ~ByteReader() = default;

  /// Reads up to `out.size()` bytes. Waits at most `timeout_ms` for the first byte (0: do not
  /// wait). Returns the count read (>= 1), kDeadlineExceeded when nothing arrived in time,
  /// kOutOfRange at the end of a file, kUnavailable when the device or peer has gone.
  Result<std::size_t> read(std::span<std::byte> out, std::uint32_t timeout_ms) {
    if (out.empty()) return std::size_t{0};
    return DoRead(out, timeout_ms);
  }

  /// Received bytes lost before read() could take them (receive queue full, hardware overrun)
  /// since the stream was opened, wrapping at 2^32; 0 when the backend cannot tell.
  [[nodiscard]] std::uint32_t bytes_lost() const { return DoBytesLost(); }

 private:
  virtual Result<std::size_t> DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) = 0;
  [[nodiscard]] virtual std::uint32_t DoBytesLost() const { return 0; }
};

/// Both directions (a UART, a serial port, a pty).
class ByteStream : public ByteReader, public ByteWriter {};

}  // namespace ahrs::hal
