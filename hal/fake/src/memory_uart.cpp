#include "ahrs/hal/fake/memory_uart.hpp"

#include <algorithm>

namespace ahrs::hal::fake {

std::vector<std::byte> MemoryUart::drain(std::size_t n) {
  const std::size_t k = std::min(n, queue_.size());
  std::vector<std::byte> out(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(k));
  queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(k));
  return out;
}

std::string MemoryUart::written_text() const {
  std::string s;
  s.reserve(all_.size());
  for (std::byte b : all_) s.push_back(static_cast<char>(b));
  return s;
}

void MemoryUart::push_rx(std::span<const std::byte> data) {
  rx_.insert(rx_.end(), data.begin(), data.end());
}

Result<std::size_t> MemoryUart::DoWrite(std::span<const std::byte> data) {
  ++write_calls_;
  if (unavailable_) return StatusCode::kUnavailable;
  const std::size_t k = std::min(data.size(), DoWriteSpace());
  queue_.insert(queue_.end(), data.begin(), data.begin() + static_cast<std::ptrdiff_t>(k));
  all_.insert(all_.end(), data.begin(), data.begin() + static_cast<std::ptrdiff_t>(k));
  return k;
}

std::size_t MemoryUart::DoWriteSpace() const {
  return queue_.size() >= capacity_ ? 0 : capacity_ - queue_.size();
}

Result<std::size_t> MemoryUart::DoRead(std::span<std::byte> out, std::uint32_t /*timeout_ms*/) {
  if (unavailable_) return StatusCode::kUnavailable;
  if (rx_.empty()) return StatusCode::kDeadlineExceeded;
  const std::size_t k = std::min(out.size(), rx_.size());
  std::copy_n(rx_.begin(), k, out.begin());
  rx_.erase(rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(k));
  return k;
}

}  // namespace ahrs::hal::fake
