#include "ahrs/hal/stm32f4/clock_tree.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

// The one clock tree of the chip (hardware state mirrored; written at start-up and by the NMI).
ClockTree g_tree{};
ClockConfig g_config{};

/// Waits for a confirmation of the PLL path (PLLRDY, the flash wait states, SWS), or takes it as
/// given under fault injection (see ClockConfig::force_fault).
template <typename Pred>
bool pll_path_ready(Pred done, std::uint32_t max_polls) {
  return g_config.force_fault != ClockFault::kNone || wait_until(done, max_polls);
}

constexpr std::uint32_t kSysclkHz = 168'000'000;
constexpr std::uint32_t kVcoHz = 336'000'000;
constexpr std::uint32_t kFlashWaitStates168 = 5;  // RM0090 table 10, 2.7..3.6 V

/// Plain HSI, all prescalers /1, 0 wait states: the state after reset.
void use_plain_hsi(ClockFault fault) {
  rcc::kCr.set(rcc::Cr::kHsiOn);
  rcc::kCfgr.modify(rcc::CfgrSw::kMask, rcc::CfgrSw::value(rcc::kSwHsi));
  (void)wait_until([] { return rcc::CfgrSws::get(rcc::kCfgr.read()) == rcc::kSwHsi; },
                   g_config.switch_polls);
  rcc::kCfgr.modify(rcc::CfgrHpre::kMask | rcc::CfgrPpre1::kMask | rcc::CfgrPpre2::kMask, 0);
  rcc::kCr.clear(rcc::Cr::kPllOn);
  flash::kAcr.write(flash::AcrLatency::value(0) |
                    mask(flash::Acr::kPrften, flash::Acr::kIcen, flash::Acr::kDcen));
  g_tree = ClockTree{.source = SysclkSource::kHsi,
                     .fault = fault,
                     .sysclk_hz = kHsiHz,
                     .hclk_hz = kHsiHz,
                     .pclk1_hz = kHsiHz,
                     .pclk2_hz = kHsiHz};
}

/// Starts the PLL from `input_hz` (HSE or HSI) and switches SYSCLK to it. On failure leaves the
/// system on plain HSI and returns the failing step.
ClockFault run_from_pll(bool from_hse, std::uint32_t input_hz) {
  // SYSCLK must not be the PLL while it is reconfigured.
  if (rcc::CfgrSws::get(rcc::kCfgr.read()) == rcc::kSwPll) {
    rcc::kCfgr.modify(rcc::CfgrSw::kMask, rcc::CfgrSw::value(rcc::kSwHsi));
    (void)wait_until([] { return rcc::CfgrSws::get(rcc::kCfgr.read()) != rcc::kSwPll; },
                     g_config.switch_polls);
  }
  rcc::kCr.clear(rcc::Cr::kPllOn);
  (void)wait_until([] { return !rcc::kCr.test(rcc::Cr::kPllRdy); }, g_config.pll_ready_polls);

  const std::uint32_t m = input_hz / 1'000'000;  // 1 MHz PLL input (jitter is lowest at 2 MHz,
                                                 // but 1 MHz keeps N integral for any crystal)
  const std::uint32_t n = kVcoHz / 1'000'000;    // 336
  const std::uint32_t p_code = 0;                // /2 -> 168 MHz
  const std::uint32_t q = 7;                     // 336 / 7 = 48 MHz
  // Only the fields: the reserved bits keep their reset values (RM0090 7.3.2).
  rcc::kPllcfgr.modify(rcc::PllM::kMask | rcc::PllN::kMask | rcc::PllP::kMask | rcc::PllQ::kMask |
                           mask(rcc::Pllcfgr::kSrcHse),
                       rcc::PllM::value(m) | rcc::PllN::value(n) | rcc::PllP::value(p_code) |
                           rcc::PllQ::value(q) | (from_hse ? mask(rcc::Pllcfgr::kSrcHse) : 0u));
  rcc::kCr.set(rcc::Cr::kPllOn);
  if (!pll_path_ready([] { return rcc::kCr.test(rcc::Cr::kPllRdy); }, g_config.pll_ready_polls)) {
    rcc::kCr.clear(rcc::Cr::kPllOn);
    return ClockFault::kPllNotReady;
  }

  // Wait states before the frequency goes up; the manual asks to read the register back.
  flash::kAcr.write(flash::AcrLatency::value(kFlashWaitStates168) |
                    mask(flash::Acr::kPrften, flash::Acr::kIcen, flash::Acr::kDcen));
  if (!pll_path_ready(
          [] { return flash::AcrLatency::get(flash::kAcr.read()) == kFlashWaitStates168; }, 16)) {
    rcc::kCr.clear(rcc::Cr::kPllOn);
    return ClockFault::kFlashLatency;
  }

  rcc::kCfgr.modify(rcc::CfgrHpre::kMask | rcc::CfgrPpre1::kMask | rcc::CfgrPpre2::kMask,
                    rcc::CfgrHpre::value(0) | rcc::CfgrPpre1::value(rcc::kPpreDiv4) |
                        rcc::CfgrPpre2::value(rcc::kPpreDiv2));
  rcc::kCfgr.modify(rcc::CfgrSw::kMask, rcc::CfgrSw::value(rcc::kSwPll));
  if (!pll_path_ready([] { return rcc::CfgrSws::get(rcc::kCfgr.read()) == rcc::kSwPll; },
                      g_config.switch_polls)) {
    return ClockFault::kSwitchTimeout;  // caller restores plain HSI
  }
  g_tree.sysclk_hz = kSysclkHz;
  g_tree.hclk_hz = kSysclkHz;
  g_tree.pclk1_hz = kSysclkHz / 4;
  g_tree.pclk2_hz = kSysclkHz / 2;
  return ClockFault::kNone;
}

}  // namespace

ClockTree configure_clocks(const ClockConfig& config) {
  g_config = config;
  // Regulator scale 1 (needed above 144 MHz; the reset value on the F405, set to be sure).
  rcc::kApb1enr.set(rcc::Apb1enr::kPwr);
  (void)rcc::kApb1enr.read();  // the enable takes effect after a dummy read (RM0090 7.3.x note)
  pwr::kCr.set(pwr::Cr::kVos);
  // HSI runs at reset; make sure it stays on, it is the fall-back and the flash programming clock.
  rcc::kCr.set(rcc::Cr::kHsiOn);

  ClockFault fault = ClockFault::kNone;
  const bool hse_ok_config = config.try_hse && config.force_fault == ClockFault::kNone &&
                             config.hse_hz >= 4'000'000 && config.hse_hz <= 26'000'000 &&
                             config.hse_hz % 1'000'000 == 0;
  if (hse_ok_config) {
    rcc::kCr.clear(rcc::Cr::kHseByp);
    rcc::kCr.set(rcc::Cr::kHseOn);
    if (wait_until([] { return rcc::kCr.test(rcc::Cr::kHseRdy); }, config.hse_ready_polls)) {
      fault = run_from_pll(true, config.hse_hz);
      if (fault == ClockFault::kNone) {
        g_tree.source = SysclkSource::kHsePll;
        g_tree.fault = ClockFault::kNone;
        if (config.enable_css) rcc::kCr.set(rcc::Cr::kCssOn);
        return g_tree;
      }
    } else {
      fault = ClockFault::kHseNotReady;
    }
    rcc::kCr.clear(rcc::Cr::kHseOn, rcc::Cr::kCssOn);
  } else {
    fault = config.force_fault != ClockFault::kNone ? config.force_fault : ClockFault::kHseNotReady;
  }

  // The crystal path failed: the PLL from the 16 MHz HSI still gives 168 MHz.
  const ClockFault hsi_fault = run_from_pll(false, kHsiHz);
  if (hsi_fault == ClockFault::kNone) {
    g_tree.source = SysclkSource::kHsiPll;
    g_tree.fault = fault;
    return g_tree;
  }
  use_plain_hsi(fault);
  return g_tree;
}

const ClockTree& current_clocks() { return g_tree; }

bool handle_clock_security_nmi() {
  constexpr std::uint32_t kCssf = 1u << 7;  // RCC_CIR bit 7: clock security system flag
  if ((rcc::kCir.read() & kCssf) == 0) return false;
  rcc::kCir.set(rcc::Cir::kCssc);
  // Hardware has already switched SYSCLK to HSI and stopped HSE and the PLL. Rebuild the same
  // frequencies from HSI so that every baud-rate and timer divider stays right.
  rcc::kCr.clear(rcc::Cr::kHseOn, rcc::Cr::kCssOn);
  if (run_from_pll(false, kHsiHz) == ClockFault::kNone) {
    g_tree.source = SysclkSource::kHsiPll;
    g_tree.fault = ClockFault::kCrystalFailedLive;
  } else {
    use_plain_hsi(ClockFault::kCrystalFailedLive);  // dividers now off: the status reports it
  }
  return true;
}

void delay_us(std::uint32_t us) {
  // About 4 cycles per iteration (subs + bne + volatile-free loop kept by the asm barrier).
  std::uint32_t n = (g_tree.hclk_hz / 4'000'000) * us + 1;
  while (n-- != 0) asm volatile("" ::: "memory");
}

}  // namespace ahrs::hal::stm32f4
