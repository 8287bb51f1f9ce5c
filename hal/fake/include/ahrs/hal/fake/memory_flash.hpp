// A flash page in RAM with NOR semantics (erase sets 0xFF, program can only clear bits), and
// fault injection: failing erase/program, a flipped bit after programming.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ahrs/hal/fake/fake_time.hpp"
#include "ahrs/hal/flash.hpp"

namespace ahrs::hal::fake {

class MemoryFlash final : public FlashPage {
 public:
  explicit MemoryFlash(std::size_t size = 256) : mem_(size, kFlashErased) {}

  [[nodiscard]] std::vector<std::byte>& memory() { return mem_; }
  void fail_erase(Status s) { erase_status_ = s; }
  void fail_program(Status s) { program_status_ = s; }
  /// Flips bit `bit` of byte `offset` after each later program() (a weak cell).
  void flip_after_program(std::size_t offset, unsigned bit) {
    flip_offset_ = offset;
    flip_bit_ = bit;
    flip_ = true;
  }
  [[nodiscard]] std::size_t erases() const { return erases_; }
  /// Each later erase stalls `clock` for `us` (the STM32 stalls the core for a sector erase).
  void stall_on_erase(FakeClock& clock, std::uint64_t us) {
    stall_clock_ = &clock;
    stall_us_ = us;
  }

 private:
  [[nodiscard]] std::size_t DoSizeBytes() const override { return mem_.size(); }
  Status DoRead(std::size_t offset, std::span<std::byte> out) const override;
  Status DoErase() override;
  Status DoProgram(std::size_t offset, std::span<const std::byte> data) override;

  std::vector<std::byte> mem_;
  Status erase_status_ = Status::Ok();
  Status program_status_ = Status::Ok();
  bool flip_ = false;
  std::size_t flip_offset_ = 0;
  unsigned flip_bit_ = 0;
  std::size_t erases_ = 0;
  FakeClock* stall_clock_ = nullptr;
  std::uint64_t stall_us_ = 0;
};

}  // namespace ahrs::hal::fake
