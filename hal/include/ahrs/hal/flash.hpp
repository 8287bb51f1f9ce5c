// One erasable flash page (an STM32F4 sector, or a file on Linux) that holds a small record.
//
//   ahrs::Status s = page.erase();            // all bytes 0xFF
//   s = page.program(0, bytes);                // bits can only go 1 -> 0 until the next erase
//   s = page.read(0, out);
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/status.hpp"

namespace ahrs::hal {

/// Value of an erased flash byte.
inline constexpr std::byte kFlashErased{0xFF};

/// A flash page of `size_bytes()` bytes, NOR semantics (erase to 0xFF, program clears bits).
class FlashPage {
 public:
  virtual ~FlashPage() = default;

  [[nodiscard]] std::size_t size_bytes() const { return DoSizeBytes(); }

  /// Copies `out.size()` bytes from `offset`. kOutOfRange past the end.
  Status read(std::size_t offset, std::span<std::byte> out) const {
    if (offset > size_bytes() || out.size() > size_bytes() - offset) return StatusCode::kOutOfRange;
    return DoRead(offset, out);
  }

  /// Erases the whole page (bounded wait: kDeadlineExceeded when the controller stays busy).
  Status erase() { return DoErase(); }

  /// Programs `data` at `offset` (the region should be erased). kOutOfRange past the end,
  /// kDataLoss when the verify-after-write fails.
  Status program(std::size_t offset, std::span<const std::byte> data) {
    if (offset > size_bytes() || data.size() > size_bytes() - offset) {
      return StatusCode::kOutOfRange;
    }
    return DoProgram(offset, data);
  }

 private:
  [[nodiscard]] virtual std::size_t DoSizeBytes() const = 0;
  virtual Status DoRead(std::size_t offset, std::span<std::byte> out) const = 0;
  virtual Status DoErase() = 0;
  virtual Status DoProgram(std::size_t offset, std::span<const std::byte> data) = 0;
};

}  // namespace ahrs::hal
