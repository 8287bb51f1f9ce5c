// An emulated UART transmitter: the board's TX FIFO (fixed capacity) drained onto a sink at the
// line rate of `baud` 8N1 (10 bits per byte), in the time of a given Clock. The firmware sees
// the same back-pressure as on the real part: write_space() shrinks while frames wait, so at
// 1 kHz on 115200 baud most frames are dropped (and counted by the app), at 921600 none are.
//
//   UartLine line(sink, clock, 115200, 512);
//   app writes into `line`; the loop calls line.service() each tick to move due bytes to sink.
//
// Bytes the sink does not take when they are due (a pty nobody reads, a full pipe) are lost on
// the wire, as they would be on a real line, and counted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/hal/clock.hpp"

namespace ahrs::sim {

class UartLine final : public hal::ByteWriter {
 public:
  /// `baud` 0: no line limit (bytes go to the sink as soon as they are written).
  UartLine(hal::ByteWriter& sink, const hal::Clock& clock, std::uint32_t baud,
           std::size_t fifo_bytes);

  /// Moves the bytes that the line has sent since the last call to the sink. Returns
  /// kUnavailable when the sink has gone for good.
  Status service();
  /// Sends everything still in the FIFO now (end of run).
  Status flush();

  [[nodiscard]] std::uint64_t bytes_accepted() const { return accepted_; }
  [[nodiscard]] std::uint64_t bytes_sent() const { return sent_; }
  [[nodiscard]] std::uint64_t bytes_lost() const { return lost_; }
  [[nodiscard]] std::size_t fifo_level() const { return size_; }
  [[nodiscard]] bool sink_gone() const { return gone_; }

 private:
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override;
  [[nodiscard]] std::size_t DoWriteSpace() const override;
  Status push_to_sink(std::size_t n);

  hal::ByteWriter& sink_;
  const hal::Clock& clock_;
  std::uint32_t baud_;
  std::vector<std::byte> fifo_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t last_us_ = 0;
  std::uint64_t carry_bits_us_ = 0;  // remainder of bit-time accounting (bits * 1e6)
  std::uint64_t accepted_ = 0, sent_ = 0, lost_ = 0;
  bool gone_ = false;
};

}  // namespace ahrs::sim
