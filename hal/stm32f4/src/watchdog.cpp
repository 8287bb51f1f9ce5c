#include "ahrs/hal/stm32f4/watchdog.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"

namespace ahrs::hal::stm32f4 {

ResetCause capture_reset_cause() {
  ResetCause cause{rcc::kCsr.read()};
  rcc::kCsr.set(rcc::Csr::kRmvf);
  return cause;
}

Status Iwdg::DoStart(std::uint32_t timeout_ms) {
  const Setting s = setting_for(timeout_ms);
  if (s.reload > 0xFFF) return StatusCode::kInvalidArgument;
  // Stop the watchdog while the core is halted by a debugger (DBGMCU_APB1_FZ.DBG_IWDG_STOP).
  const Reg<> dbgmcu_apb1_fz{kDbgmcuBase + 0x08};
  dbgmcu_apb1_fz.write(dbgmcu_apb1_fz.read() | (1u << 12));

  iwdg::kKr.write(iwdg::kKeyStart);  // starts the LSI too (RM0090 21.3.2)
  iwdg::kKr.write(iwdg::kKeyUnlock);
  // PR/RLR may only be written while no update is in flight.
  if (!wait_until([] { return iwdg::kSr.read() == 0; }, kUpdatePolls)) {
    return StatusCode::kDeadlineExceeded;
  }
  iwdg::kPr.write(s.prescaler_code);
  iwdg::kRlr.write(s.reload);
  if (!wait_until([] { return iwdg::kSr.read() == 0; }, kUpdatePolls)) {
    return StatusCode::kDeadlineExceeded;
  }
  iwdg::kKr.write(iwdg::kKeyReload);
  return Status::Ok();
}

void Iwdg::DoKick() { iwdg::kKr.write(iwdg::kKeyReload); }

}  // namespace ahrs::hal::stm32f4
