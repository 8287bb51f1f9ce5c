#include "ahrs/sim/uart_line.hpp"

#include <algorithm>

namespace ahrs::sim {

UartLine::UartLine(hal::ByteWriter& sink, const hal::Clock& clock, std::uint32_t baud,
                   std::size_t fifo_bytes)
    : sink_(sink), clock_(clock), baud_(baud), fifo_(std::max<std::size_t>(fifo_bytes, 1)) {
  last_us_ = clock_.now_us();
}

std::size_t UartLine::DoWriteSpace() const {
  if (gone_) return 0;
  return fifo_.size() - size_;
}

Result<std::size_t> UartLine::DoWrite(std::span<const std::byte> data) {
  if (gone_) return StatusCode::kUnavailable;
  const std::size_t n = std::min(data.size(), fifo_.size() - size_);
  for (std::size_t i = 0; i < n; ++i) fifo_[(head_ + size_ + i) % fifo_.size()] = data[i];
  size_ += n;
  accepted_ += n;
  if (baud_ == 0) {
    if (Status s = push_to_sink(size_); !s.ok()) return s;
  }
  return n;
}

Status UartLine::push_to_sink(std::size_t n) {
  while (n > 0 && size_ > 0) {
    const std::size_t chunk = std::min({n, size_, fifo_.size() - head_});
    const Result<std::size_t> w = sink_.write(std::span<const std::byte>(&fifo_[head_], chunk));
    std::size_t taken = 0;
    if (!w.ok()) {
      if (w.status().code() == StatusCode::kUnavailable) {
        gone_ = true;
        return w.status();
      }
    } else {
      taken = *w;
    }
    sent_ += taken;
    lost_ += chunk - taken;  // the line sent them; nobody took them
    head_ = (head_ + chunk) % fifo_.size();
    size_ -= chunk;
    n -= chunk;
  }
  return Status::Ok();
}

Status UartLine::service() {
  if (gone_) return StatusCode::kUnavailable;
  const std::uint64_t now = clock_.now_us();
  if (baud_ == 0) {
    last_us_ = now;
    return push_to_sink(size_);
  }
  // Bytes on the wire since last time: (elapsed us * baud) / (10 bits * 1e6), remainder kept.
  const std::uint64_t elapsed = now - last_us_;
  last_us_ = now;
  const std::uint64_t bits_x1e6 = carry_bits_us_ + elapsed * baud_;
  std::uint64_t bytes = bits_x1e6 / 10'000'000ULL;
  carry_bits_us_ = bits_x1e6 % 10'000'000ULL;
  if (bytes > size_) {
    bytes = size_;
    carry_bits_us_ = 0;  // an idle line does not bank time
  }
  return push_to_sink(static_cast<std::size_t>(bytes));
}

Status UartLine::flush() {
  if (gone_) return StatusCode::kUnavailable;
  return push_to_sink(size_);
}

}  // namespace ahrs::sim
