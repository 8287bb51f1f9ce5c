#include "ahrs/hal/fake/memory_flash.hpp"

#include <algorithm>

namespace ahrs::hal::fake {

Status MemoryFlash::DoRead(std::size_t offset, std::span<std::byte> out) const {
  std::copy_n(mem_.begin() + static_cast<std::ptrdiff_t>(offset), out.size(), out.begin());
  return Status::Ok();
}

Status MemoryFlash::DoErase() {
  if (!erase_status_.ok()) return erase_status_;
  if (stall_clock_ != nullptr) stall_clock_->stall_us(stall_us_);
  std::fill(mem_.begin(), mem_.end(), kFlashErased);
  ++erases_;
  return Status::Ok();
}

Status MemoryFlash::DoProgram(std::size_t offset, std::span<const std::byte> data) {
  if (!program_status_.ok()) return program_status_;
  for (std::size_t i = 0; i < data.size(); ++i) mem_[offset + i] &= data[i];  // NOR: 1 -> 0 only
  if (flip_ && flip_offset_ < mem_.size()) {
    mem_[flip_offset_] ^= static_cast<std::byte>(1U << (flip_bit_ & 7U));
  }
  return Status::Ok();
}

}  // namespace ahrs::hal::fake
