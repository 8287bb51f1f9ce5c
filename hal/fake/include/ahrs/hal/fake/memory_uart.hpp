// A UART whose TX queue is a byte buffer of fixed capacity; the test drains it like the line
// would. RX is a byte queue the test fills.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <vector>

#include "ahrs/hal/byte_stream.hpp"

namespace ahrs::hal::fake {

class MemoryUart final : public ByteStream {
 public:
  explicit MemoryUart(std::size_t tx_capacity = 4096) : capacity_(tx_capacity) {}

  /// Removes up to `n` bytes from the TX queue, as the wire would send them; returns them.
  std::vector<std::byte> drain(std::size_t n = SIZE_MAX);
  /// Everything ever written (drained or not), as text.
  [[nodiscard]] std::string written_text() const;
  [[nodiscard]] std::size_t queued() const { return queue_.size(); }
  void set_capacity(std::size_t c) { capacity_ = c; }
  /// Makes every later write fail with kUnavailable (cable pulled, peer gone).
  void set_unavailable(bool u) { unavailable_ = u; }
  /// Bytes for read().
  void push_rx(std::span<const std::byte> data);
  /// Bytes the receiver reports lost (bytes_lost()).
  void set_rx_lost(std::uint32_t n) { rx_lost_ = n; }
  [[nodiscard]] std::size_t rx_pending() const { return rx_.size(); }
  [[nodiscard]] std::size_t write_calls() const { return write_calls_; }

 private:
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override;
  [[nodiscard]] std::size_t DoWriteSpace() const override;
  Result<std::size_t> DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) override;
  [[nodiscard]] std::uint32_t DoBytesLost() const override { return rx_lost_; }

  std::size_t capacity_;
  std::deque<std::byte> queue_;
  std::vector<std::byte> all_;
  std::deque<std::byte> rx_;
  bool unavailable_ = false;
  std::uint32_t rx_lost_ = 0;
  std::size_t write_calls_ = 0;
};

}  // namespace ahrs::hal::fake
