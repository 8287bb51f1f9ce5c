#include "ahrs/hal/stm32f4/flash_sector.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"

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

struct EraseWait {
  bool done;
  std::uint32_t wraps;  ///< SysTick wraps (milliseconds) seen while waiting
};

/// Starts the erase and waits for BSY to drop, executing from SRAM (every flash read, code too,
/// stalls meanwhile). Interrupts are masked, so SysTick cannot count: the loop counts its wraps
/// (CTRL.COUNTFLAG, cleared by the read) for the clock to catch up afterwards. Gives up after
/// `bound_ms` wraps, or `max_polls` polls should SysTick not run. `min_ms`: fault injection,
/// wait at least that long (test images; 0 otherwise).
[[gnu::section(".ramfunc"), gnu::noinline, gnu::long_call]] EraseWait ram_erase_wait(
    std::uint32_t cr_value, std::uint32_t bound_ms, std::uint32_t max_polls, std::uint32_t min_ms) {
  volatile std::uint32_t* const cr =
      reinterpret_cast<volatile std::uint32_t*>(flash::kCr.address());
  volatile std::uint32_t* const sr =
      reinterpret_cast<volatile std::uint32_t*>(flash::kSr.address());
  volatile std::uint32_t* const iwdg_kr =
      reinterpret_cast<volatile std::uint32_t*>(iwdg::kKr.address());
  volatile std::uint32_t* const systick_ctrl =
      reinterpret_cast<volatile std::uint32_t*>(systick::kCtrl.address());
  *cr = cr_value;               // (begin_masked_time() has cleared COUNTFLAG)
  *cr = cr_value | (1u << 16);  // STRT
  EraseWait w{false, 0};
  for (std::uint32_t i = 0; i < max_polls && w.wraps <= bound_ms; ++i) {
    w.wraps += (*systick_ctrl >> 16) & 1u;  // COUNTFLAG
    if ((*sr & (1u << 16)) == 0 && w.wraps >= min_ms) {
      w.done = true;  // BSY clear
      return w;
    }
    if ((i & 0xFFFu) == 0) *iwdg_kr = 0xAAAA;  // reload; ignored while the IWDG is not running
  }
  w.done = (*sr & (1u << 16)) == 0;
  return w;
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
  // At least ~4 cycles per poll in SRAM: the poll bound only matters without SysTick.
  const std::uint32_t polls = (current_clocks().hclk_hz / 4'000) * kEraseBoundMs;
  bool done = false;
  {
    CriticalSection cs;
    const MaskedTime masked = begin_masked_time();
    const EraseWait w = ram_erase_wait(cr, kEraseBoundMs, polls, test_min_erase_ms_);
    end_masked_time(masked, w.wraps);  // the clock gets the milliseconds it missed
    done = w.done;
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
