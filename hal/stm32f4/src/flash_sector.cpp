#include "ahrs/hal/stm32f4/flash_sector.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"

// Symbols of the linker script (stm32f405.ld).
extern "C" const char ahrs_calib_sector_start[];
extern "C" const char ahrs_calib_sector_size[];
extern "C" const char ahrs_calib_sector_number[];

namespace ahrs::hal::stm32f4 {
namespace {

bool unlock() {
  if (!flash::kCr.test(flash::Cr::kLock)) return true;
  flash::kKeyr.write(flash::kKey1);
  flash::kKeyr.write(flash::kKey2);
  return !flash::kCr.test(flash::Cr::kLock);
}

void lock() { flash::kCr.set(flash::Cr::kLock); }

void clear_errors() { flash::kSr.write(flash::kSrErrors | mask(flash::Sr::kEop)); }

/// The data cache may hold bytes of the old contents: reset it (DCRST needs DCEN off).
void flush_data_cache() {
  constexpr std::uint32_t kDcrst = 1u << 12;
  const std::uint32_t acr = flash::kAcr.read();
  flash::kAcr.write(acr & ~mask(flash::Acr::kDcen));
  flash::kAcr.write((acr & ~mask(flash::Acr::kDcen)) | kDcrst);
  flash::kAcr.write(acr & ~kDcrst);
}

/// Starts the erase and waits for BSY to drop, executing from SRAM. Returns true when done.
[[gnu::section(".ramfunc"), gnu::noinline, gnu::long_call]] bool ram_erase_wait(
    std::uint32_t cr_value, std::uint32_t max_polls) {
  volatile std::uint32_t* const cr =
      reinterpret_cast<volatile std::uint32_t*>(flash::kCr.address());
  volatile std::uint32_t* const sr =
      reinterpret_cast<volatile std::uint32_t*>(flash::kSr.address());
  volatile std::uint32_t* const iwdg_kr =
      reinterpret_cast<volatile std::uint32_t*>(iwdg::kKr.address());
  *cr = cr_value;
  *cr = cr_value | (1u << 16);  // STRT
  for (std::uint32_t i = 0; i < max_polls; ++i) {
    if ((*sr & (1u << 16)) == 0) return true;  // BSY clear
    if ((i & 0xFFFu) == 0) *iwdg_kr = 0xAAAA;  // reload; ignored while the IWDG is not running
  }
  return (*sr & (1u << 16)) == 0;
}

}  // namespace

FlashSectorInfo FlashSector::calibration_sector() {
  return FlashSectorInfo{.address = reinterpret_cast<std::uintptr_t>(ahrs_calib_sector_start),
                         .size_bytes = reinterpret_cast<std::uintptr_t>(ahrs_calib_sector_size),
                         .number = static_cast<std::uint8_t>(
                             reinterpret_cast<std::uintptr_t>(ahrs_calib_sector_number))};
}

Status FlashSector::DoRead(std::size_t offset, std::span<std::byte> out) const {
  const auto* src = reinterpret_cast<const volatile std::byte*>(info_.address + offset);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = src[i];
  return Status::Ok();
}

Status FlashSector::DoErase() {
  if (!wait_until([] { return !flash::kSr.test(flash::Sr::kBsy); }, kProgramPolls)) {
    return StatusCode::kDeadlineExceeded;
  }
  if (!unlock()) return StatusCode::kFailedPrecondition;
  clear_errors();
  // x32 parallelism needs VDD 2.7..3.6 V (the board's 3.3 V).
  const std::uint32_t cr =
      mask(flash::Cr::kSer) | flash::CrSnb::value(info_.number) | flash::CrPsize::value(2);
  // ~5 cycles per poll in SRAM.
  const std::uint32_t polls = (current_clocks().hclk_hz / 5'000) * kEraseBoundMs;
  bool done = false;
  {
    CriticalSection cs;
    done = ram_erase_wait(cr, polls);
  }
  const std::uint32_t errors = flash::kSr.read() & flash::kSrErrors;
  flash::kCr.clear(flash::Cr::kSer);
  lock();
  flush_data_cache();
  if (!done) return StatusCode::kDeadlineExceeded;
  if (errors != 0) return StatusCode::kInternal;
  // Confirm: an erased sector reads all 0xFF.
  const auto* p = reinterpret_cast<const volatile std::uint32_t*>(info_.address);
  for (std::size_t i = 0; i < info_.size_bytes / 4; ++i) {
    if (p[i] != 0xFFFF'FFFFu) return StatusCode::kDataLoss;
  }
  return Status::Ok();
}

Status FlashSector::DoProgram(std::size_t offset, std::span<const std::byte> data) {
  if (!wait_until([] { return !flash::kSr.test(flash::Sr::kBsy); }, kProgramPolls)) {
    return StatusCode::kDeadlineExceeded;
  }
  if (!unlock()) return StatusCode::kFailedPrecondition;
  clear_errors();
  flash::kCr.write(mask(flash::Cr::kPg) | flash::CrPsize::value(0));  // byte by byte
  Status result = Status::Ok();
  auto* dst = reinterpret_cast<volatile std::byte*>(info_.address + offset);
  for (std::size_t i = 0; i < data.size(); ++i) {
    dst[i] = data[i];
    dsb();
    if (!wait_until([] { return !flash::kSr.test(flash::Sr::kBsy); }, kProgramPolls)) {
      result = StatusCode::kDeadlineExceeded;
      break;
    }
    if ((flash::kSr.read() & flash::kSrErrors) != 0) {
      result = StatusCode::kDataLoss;
      break;
    }
  }
  flash::kCr.clear(flash::Cr::kPg);
  lock();
  flush_data_cache();
  if (!result.ok()) return result;
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (dst[i] != data[i]) return StatusCode::kDataLoss;
  }
  return Status::Ok();
}

}  // namespace ahrs::hal::stm32f4
