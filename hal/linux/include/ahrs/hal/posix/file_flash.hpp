// A flash page kept in a file (the simulated board's calibration sector): NOR semantics like the
// real part (erase -> 0xFF, programming only clears bits), persisted with write + fsync.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "ahrs/hal/flash.hpp"

namespace ahrs::hal::posix {

class FileFlash final : public FlashPage {
 public:
  explicit FileFlash(std::size_t size_bytes = 16384) : mem_(size_bytes, kFlashErased) {}

  /// Binds to `path`: reads it when it exists (its size must match), else creates it erased.
  Status open(const std::string& path);
  [[nodiscard]] const std::string& error_text() const { return error_; }

 private:
  [[nodiscard]] std::size_t DoSizeBytes() const override { return mem_.size(); }
  Status DoRead(std::size_t offset, std::span<std::byte> out) const override;
  Status DoErase() override;
  Status DoProgram(std::size_t offset, std::span<const std::byte> data) override;
  Status persist();

  std::vector<std::byte> mem_;
  std::string path_;
  std::string error_;
};

}  // namespace ahrs::hal::posix
