// STM32F405 registers used by the backends, written for this project from RM0090 (Rev 19:
// memory map section 2.3, RCC 7.3, GPIO 8.4, FLASH 3.9, USART 30.6, SPI 28.5, bxCAN 32.9,
// TIM2-5 18.4, IWDG 21.4, PWR 5.4) and the Cortex-M4 devices generic user guide (SysTick, NVIC,
// SCB, FPU). Only the registers and bits this project touches are named.
#pragma once

#include <cstdint>

#include "ahrs/hal/stm32f4/mmio.hpp"

namespace ahrs::hal::stm32f4 {

// ---------------------------------------------------------------------------------------------
// Memory map (RM0090 table 1)
inline constexpr std::uintptr_t kTim2Base = 0x4000'0000;
inline constexpr std::uintptr_t kIwdgBase = 0x4000'3000;
inline constexpr std::uintptr_t kUsart2Base = 0x4000'4400;
inline constexpr std::uintptr_t kCan1Base = 0x4000'6400;
inline constexpr std::uintptr_t kPwrBase = 0x4000'7000;
inline constexpr std::uintptr_t kSpi1Base = 0x4001'3000;
inline constexpr std::uintptr_t kGpioABase = 0x4002'0000;
inline constexpr std::uintptr_t kGpioStride = 0x400;  ///< GPIOB = GPIOA + 0x400, ...
inline constexpr std::uintptr_t kRccBase = 0x4002'3800;
inline constexpr std::uintptr_t kDma1Base = 0x4002'6000;
inline constexpr std::uintptr_t kDma2Base = 0x4002'6400;
inline constexpr std::uintptr_t kFlashIfBase = 0x4002'3C00;
inline constexpr std::uintptr_t kDbgmcuBase = 0xE004'2000;

inline constexpr std::uint32_t kHsiHz = 16'000'000;  ///< internal RC oscillator
inline constexpr std::uint32_t kLsiHz = 32'000;      ///< watchdog RC oscillator (17..47 kHz)

// ---------------------------------------------------------------------------------------------
// RCC (RM0090 section 7.3)
namespace rcc {
enum class Cr : std::uint32_t {
  kHsiOn = 1u << 0,
  kHsiRdy = 1u << 1,
  kHseOn = 1u << 16,
  kHseRdy = 1u << 17,
  kHseByp = 1u << 18,
  kCssOn = 1u << 19,
  kPllOn = 1u << 24,
  kPllRdy = 1u << 25,
};
inline constexpr Reg<Cr> kCr{kRccBase + 0x00};

/// PLLCFGR: f_vco = f_in * N / M (f_in / M in 1..2 MHz, f_vco in 100..432 MHz),
/// SYSCLK = f_vco / P, USB/SDIO clock = f_vco / Q (must be 48 MHz for USB).
enum class Pllcfgr : std::uint32_t { kSrcHse = 1u << 22 };
using PllM = Field<0, 6>;   ///< 2..63
using PllN = Field<6, 9>;   ///< 50..432
using PllP = Field<16, 2>;  ///< 0: /2, 1: /4, 2: /6, 3: /8
using PllQ = Field<24, 4>;  ///< 2..15
inline constexpr Reg<Pllcfgr> kPllcfgr{kRccBase + 0x04};

enum class Cfgr : std::uint32_t {};
using CfgrSw = Field<0, 2>;      ///< system clock switch: 0 HSI, 1 HSE, 2 PLL
using CfgrSws = Field<2, 2>;     ///< system clock switch status (read only)
using CfgrHpre = Field<4, 4>;    ///< AHB prescaler: 0 = /1
using CfgrPpre1 = Field<10, 3>;  ///< APB1 prescaler: 0 = /1, 4 = /2, 5 = /4, 6 = /8, 7 = /16
using CfgrPpre2 = Field<13, 3>;  ///< APB2 prescaler, same coding
inline constexpr std::uint32_t kSwHsi = 0, kSwHse = 1, kSwPll = 2;
inline constexpr std::uint32_t kPpreDiv1 = 0, kPpreDiv2 = 4, kPpreDiv4 = 5;
inline constexpr Reg<Cfgr> kCfgr{kRccBase + 0x08};

enum class Cir : std::uint32_t { kCssc = 1u << 23 };
inline constexpr Reg<Cir> kCir{kRccBase + 0x0C};

enum class Ahb1enr : std::uint32_t {
  kGpioA = 1u << 0,
  kGpioB = 1u << 1,
  kGpioC = 1u << 2,
  kCcmDataRam = 1u << 20,
  kDma1 = 1u << 21,
  kDma2 = 1u << 22,
};
inline constexpr Reg<Ahb1enr> kAhb1enr{kRccBase + 0x30};

enum class Apb1enr : std::uint32_t {
  kTim2 = 1u << 0,
  kUsart2 = 1u << 17,
  kCan1 = 1u << 25,
  kPwr = 1u << 28,
};
inline constexpr Reg<Apb1enr> kApb1enr{kRccBase + 0x40};
inline constexpr Reg<Apb1enr> kApb1rstr{kRccBase + 0x20};

enum class Apb2enr : std::uint32_t { kSpi1 = 1u << 12 };
inline constexpr Reg<Apb2enr> kApb2enr{kRccBase + 0x44};
inline constexpr Reg<Apb2enr> kApb2rstr{kRccBase + 0x24};

/// CSR: LSI control and the reset-cause flags (sticky until RMVF).
enum class Csr : std::uint32_t {
  kLsiOn = 1u << 0,
  kLsiRdy = 1u << 1,
  kRmvf = 1u << 24,
  kBorRst = 1u << 25,
  kPinRst = 1u << 26,
  kPorRst = 1u << 27,
  kSftRst = 1u << 28,
  kIwdgRst = 1u << 29,
  kWwdgRst = 1u << 30,
  kLpwrRst = 1u << 31,
};
inline constexpr Reg<Csr> kCsr{kRccBase + 0x74};
}  // namespace rcc

// ---------------------------------------------------------------------------------------------
// PWR (RM0090 section 5.4): regulator voltage scale 1 is needed above 144 MHz.
namespace pwr {
enum class Cr : std::uint32_t { kVos = 1u << 14 };
inline constexpr Reg<Cr> kCr{kPwrBase + 0x00};
}  // namespace pwr

// ---------------------------------------------------------------------------------------------
// Flash interface (RM0090 section 3.9)
namespace flash {
enum class Acr : std::uint32_t {
  kPrften = 1u << 8,
  kIcen = 1u << 9,
  kDcen = 1u << 10,
};
using AcrLatency = Field<0, 3>;  ///< wait states; 5 for 150..168 MHz at 2.7..3.6 V (table 10)
inline constexpr Reg<Acr> kAcr{kFlashIfBase + 0x00};
inline constexpr Reg<> kKeyr{kFlashIfBase + 0x04};
inline constexpr std::uint32_t kKey1 = 0x4567'0123, kKey2 = 0xCDEF'89AB;

enum class Sr : std::uint32_t {
  kEop = 1u << 0,
  kOperr = 1u << 1,
  kWrperr = 1u << 4,
  kPgaerr = 1u << 5,
  kPgperr = 1u << 6,
  kPgserr = 1u << 7,
  kBsy = 1u << 16,
};
inline constexpr std::uint32_t kSrErrors = 0xF2;  ///< OPERR | WRPERR | PGAERR | PGPERR | PGSERR
inline constexpr Reg<Sr> kSr{kFlashIfBase + 0x0C};

enum class Cr : std::uint32_t {
  kPg = 1u << 0,
  kSer = 1u << 1,
  kMer = 1u << 2,
  kStrt = 1u << 16,
  kLock = 1u << 31,
};
using CrSnb = Field<3, 4>;    ///< sector number for SER
using CrPsize = Field<8, 2>;  ///< program size: 0 x8, 1 x16, 2 x32, 3 x64
inline constexpr Reg<Cr> kCr{kFlashIfBase + 0x10};
}  // namespace flash

// ---------------------------------------------------------------------------------------------
// GPIO (RM0090 section 8.4)
namespace gpio {
struct Port {
  std::uintptr_t base;
  [[nodiscard]] constexpr Reg<> moder() const { return Reg<>{base + 0x00}; }
  [[nodiscard]] constexpr Reg<> otyper() const { return Reg<>{base + 0x04}; }
  [[nodiscard]] constexpr Reg<> ospeedr() const { return Reg<>{base + 0x08}; }
  [[nodiscard]] constexpr Reg<> pupdr() const { return Reg<>{base + 0x0C}; }
  [[nodiscard]] constexpr Reg<> idr() const { return Reg<>{base + 0x10}; }
  [[nodiscard]] constexpr Reg<> odr() const { return Reg<>{base + 0x14}; }
  [[nodiscard]] constexpr Reg<> bsrr() const { return Reg<>{base + 0x18}; }
  [[nodiscard]] constexpr Reg<> afrl() const { return Reg<>{base + 0x20}; }
  [[nodiscard]] constexpr Reg<> afrh() const { return Reg<>{base + 0x24}; }
};
}  // namespace gpio

// ---------------------------------------------------------------------------------------------
// USART (RM0090 section 30.6)
namespace usart {
enum class Sr : std::uint32_t {
  kPe = 1u << 0,
  kFe = 1u << 1,
  kNf = 1u << 2,
  kOre = 1u << 3,
  kRxne = 1u << 5,
  kTc = 1u << 6,
  kTxe = 1u << 7,
};
enum class Cr1 : std::uint32_t {
  kRe = 1u << 2,
  kTe = 1u << 3,
  kRxneie = 1u << 5,
  kTcie = 1u << 6,
  kTxeie = 1u << 7,
  kUe = 1u << 13,
};
enum class Cr3 : std::uint32_t { kDmar = 1u << 6, kDmat = 1u << 7 };
struct Regs {
  std::uintptr_t base;
  [[nodiscard]] constexpr Reg<Sr> sr() const { return Reg<Sr>{base + 0x00}; }
  [[nodiscard]] constexpr Reg<> dr() const { return Reg<>{base + 0x04}; }
  [[nodiscard]] constexpr Reg<> brr() const { return Reg<>{base + 0x08}; }
  [[nodiscard]] constexpr Reg<Cr1> cr1() const { return Reg<Cr1>{base + 0x0C}; }
  [[nodiscard]] constexpr Reg<> cr2() const { return Reg<>{base + 0x10}; }
  [[nodiscard]] constexpr Reg<Cr3> cr3() const { return Reg<Cr3>{base + 0x14}; }
};
}  // namespace usart

// ---------------------------------------------------------------------------------------------
// DMA controllers (RM0090 section 10.5): 8 streams each; request mapping in tables 42 and 43.
namespace dma {
enum class Cr : std::uint32_t {
  kEn = 1u << 0,
  kTeie = 1u << 2,   ///< transfer error interrupt
  kTcie = 1u << 4,   ///< transfer complete interrupt
  kMinc = 1u << 10,  ///< memory address increments
};
using CrDir = Field<6, 2>;     ///< 0 peripheral-to-memory, 1 memory-to-peripheral
using CrPl = Field<16, 2>;     ///< priority: 0 low .. 3 very high
using CrChsel = Field<25, 3>;  ///< request channel 0..7
inline constexpr std::uint32_t kDirPeripheralToMemory = 0, kDirMemoryToPeripheral = 1;
/// Interrupt flags of stream s in LISR/HISR (and LIFCR/HIFCR): 6 bits per stream at these
/// offsets within the register (streams 0-3 in the low, 4-7 in the high register).
constexpr unsigned flag_shift(unsigned stream) {
  constexpr unsigned kShift[4] = {0, 6, 16, 22};
  return kShift[stream % 4];
}
inline constexpr std::uint32_t kFlagTc = 1u << 5, kFlagTe = 1u << 3, kFlagAll = 0x3Du;
struct Stream {
  std::uintptr_t controller;
  unsigned number;
  [[nodiscard]] constexpr std::uintptr_t at(std::uintptr_t off) const {
    return controller + 0x10 + 0x18 * number + off;
  }
  [[nodiscard]] constexpr Reg<Cr> cr() const { return Reg<Cr>{at(0x00)}; }
  [[nodiscard]] constexpr Reg<> ndtr() const { return Reg<>{at(0x04)}; }
  [[nodiscard]] constexpr Reg<> par() const { return Reg<>{at(0x08)}; }
  [[nodiscard]] constexpr Reg<> m0ar() const { return Reg<>{at(0x0C)}; }
  [[nodiscard]] constexpr Reg<> fcr() const { return Reg<>{at(0x14)}; }
  /// LISR or HISR, and LIFCR or HIFCR.
  [[nodiscard]] constexpr Reg<> isr() const { return Reg<>{controller + (number < 4 ? 0 : 4)}; }
  [[nodiscard]] constexpr Reg<> ifcr() const {
    return Reg<>{controller + (number < 4 ? 0x08 : 0x0C)};
  }
  /// This stream's flags (kFlagTc, kFlagTe...) as they sit in isr()/ifcr().
  [[nodiscard]] constexpr std::uint32_t flags(std::uint32_t f) const {
    return f << flag_shift(number);
  }
};
}  // namespace dma

// ---------------------------------------------------------------------------------------------
// SPI (RM0090 section 28.5)
namespace spi {
enum class Cr1 : std::uint32_t {
  kCpha = 1u << 0,
  kCpol = 1u << 1,
  kMstr = 1u << 2,
  kSpe = 1u << 6,
  kLsbFirst = 1u << 7,
  kSsi = 1u << 8,
  kSsm = 1u << 9,
  kDff = 1u << 11,
};
using Cr1Br = Field<3, 3>;  ///< baud rate: f_pclk / 2^(BR+1)
enum class Cr2 : std::uint32_t { kRxdmaen = 1u << 0, kTxdmaen = 1u << 1 };
enum class Sr : std::uint32_t {
  kRxne = 1u << 0,
  kTxe = 1u << 1,
  kModf = 1u << 5,
  kOvr = 1u << 6,
  kBsy = 1u << 7,
};
struct Regs {
  std::uintptr_t base;
  [[nodiscard]] constexpr Reg<Cr1> cr1() const { return Reg<Cr1>{base + 0x00}; }
  [[nodiscard]] constexpr Reg<Cr2> cr2() const { return Reg<Cr2>{base + 0x04}; }
  [[nodiscard]] constexpr Reg<Sr> sr() const { return Reg<Sr>{base + 0x08}; }
  [[nodiscard]] constexpr Reg<> dr() const { return Reg<>{base + 0x0C}; }
};
}  // namespace spi

// ---------------------------------------------------------------------------------------------
// General-purpose timer TIM2 (RM0090 section 18.4), 32-bit counter
namespace tim {
enum class Cr1 : std::uint32_t { kCen = 1u << 0, kUrs = 1u << 2, kArpe = 1u << 7 };
enum class Dier : std::uint32_t { kUie = 1u << 0 };
enum class Sr : std::uint32_t { kUif = 1u << 0 };
enum class Egr : std::uint32_t { kUg = 1u << 0 };
struct Regs {
  std::uintptr_t base;
  [[nodiscard]] constexpr Reg<Cr1> cr1() const { return Reg<Cr1>{base + 0x00}; }
  [[nodiscard]] constexpr Reg<Dier> dier() const { return Reg<Dier>{base + 0x0C}; }
  [[nodiscard]] constexpr Reg<Sr> sr() const { return Reg<Sr>{base + 0x10}; }
  [[nodiscard]] constexpr Reg<Egr> egr() const { return Reg<Egr>{base + 0x14}; }
  [[nodiscard]] constexpr Reg<> cnt() const { return Reg<>{base + 0x24}; }
  [[nodiscard]] constexpr Reg<> psc() const { return Reg<>{base + 0x28}; }
  [[nodiscard]] constexpr Reg<> arr() const { return Reg<>{base + 0x2C}; }
};
}  // namespace tim

// ---------------------------------------------------------------------------------------------
// Independent watchdog (RM0090 section 21.4), clocked by the LSI (~32 kHz)
namespace iwdg {
inline constexpr Reg<> kKr{kIwdgBase + 0x00};
inline constexpr Reg<> kPr{kIwdgBase + 0x04};   ///< prescaler: /4 << PR, PR 0..6
inline constexpr Reg<> kRlr{kIwdgBase + 0x08};  ///< reload, 12 bits
enum class Sr : std::uint32_t { kPvu = 1u << 0, kRvu = 1u << 1 };
inline constexpr Reg<Sr> kSr{kIwdgBase + 0x0C};
inline constexpr std::uint32_t kKeyReload = 0xAAAA, kKeyUnlock = 0x5555, kKeyStart = 0xCCCC;
}  // namespace iwdg

// ---------------------------------------------------------------------------------------------
// bxCAN (RM0090 section 32.9)
namespace can {
enum class Mcr : std::uint32_t {
  kInrq = 1u << 0,
  kSleep = 1u << 1,
  kTxfp = 1u << 2,
  kRflm = 1u << 3,
  kNart = 1u << 4,
  kAwum = 1u << 5,
  kAbom = 1u << 6,  ///< automatic bus-off management: leave bus-off after 128 x 11 recessive bits
  kTtcm = 1u << 7,
  kReset = 1u << 15,
  kDbf = 1u << 16,
};
enum class Msr : std::uint32_t { kInak = 1u << 0, kSlak = 1u << 1 };
enum class Tsr : std::uint32_t {
  kRqcp0 = 1u << 0,
  kTxok0 = 1u << 1,
  kAbrq0 = 1u << 7,
  kRqcp1 = 1u << 8,
  kAbrq1 = 1u << 15,
  kRqcp2 = 1u << 16,
  kAbrq2 = 1u << 23,
  kTme0 = 1u << 26,
  kTme1 = 1u << 27,
  kTme2 = 1u << 28,
};
/// TSR bits of mailbox mb: RQCP (request completed), TXOK, ABRQ (abort), TME (empty).
constexpr std::uint32_t tsr_rqcp(unsigned mb) { return 1u << (8 * mb); }
constexpr std::uint32_t tsr_txok(unsigned mb) { return 1u << (8 * mb + 1); }
constexpr std::uint32_t tsr_abrq(unsigned mb) { return 1u << (8 * mb + 7); }
constexpr std::uint32_t tsr_tme(unsigned mb) { return 1u << (26 + mb); }
/// CAN_IER bits.
inline constexpr std::uint32_t kIerTmeie = 1u << 0;   ///< transmit mailbox empty
inline constexpr std::uint32_t kIerEpvie = 1u << 9;   ///< error passive
inline constexpr std::uint32_t kIerBofie = 1u << 10;  ///< bus-off
inline constexpr std::uint32_t kIerErrie = 1u << 15;  ///< error interrupt (gates the two above)
inline constexpr std::uint32_t kMsrErri = 1u << 2;    ///< CAN_MSR error interrupt flag, rc_w1
using TsrCode = Field<24, 2>;                         ///< number of the next free TX mailbox
enum class Rf0r : std::uint32_t { kFull = 1u << 3, kFovr = 1u << 4, kRfom = 1u << 5 };
using Rf0rFmp = Field<0, 2>;  ///< messages pending in FIFO 0
enum class Esr : std::uint32_t { kEwgf = 1u << 0, kEpvf = 1u << 1, kBoff = 1u << 2 };
using EsrLec = Field<4, 3>;  ///< last error code: 3 = acknowledgement error (nobody ACKed)
inline constexpr std::uint32_t kLecAckError = 3;
using EsrTec = Field<16, 8>;
using EsrRec = Field<24, 8>;
enum class Btr : std::uint32_t { kLbkm = 1u << 30, kSilm = 1u << 31 };
using BtrBrp = Field<0, 10>;  ///< baud rate prescaler - 1: t_q = (BRP + 1) / f_pclk1
using BtrTs1 = Field<16, 4>;  ///< time segment 1 - 1 (in t_q)
using BtrTs2 = Field<20, 3>;  ///< time segment 2 - 1
using BtrSjw = Field<24, 2>;  ///< resynchronisation jump width - 1
enum class Tir : std::uint32_t { kTxrq = 1u << 0, kRtr = 1u << 1, kIde = 1u << 2 };
using TirStid = Field<21, 11>;
using TirExid = Field<3, 29>;
using TdtrDlc = Field<0, 4>;
enum class Fmr : std::uint32_t { kFinit = 1u << 0 };

inline constexpr Reg<Mcr> kMcr{kCan1Base + 0x000};
inline constexpr Reg<Msr> kMsr{kCan1Base + 0x004};
inline constexpr Reg<Tsr> kTsr{kCan1Base + 0x008};
inline constexpr Reg<Rf0r> kRf0r{kCan1Base + 0x00C};
inline constexpr Reg<> kIer{kCan1Base + 0x014};
inline constexpr Reg<Esr> kEsr{kCan1Base + 0x018};
inline constexpr Reg<Btr> kBtr{kCan1Base + 0x01C};
inline constexpr Reg<Tir> tir(unsigned mb) { return Reg<Tir>{kCan1Base + 0x180 + 0x10 * mb}; }
inline constexpr Reg<> tdtr(unsigned mb) { return Reg<>{kCan1Base + 0x184 + 0x10 * mb}; }
inline constexpr Reg<> tdlr(unsigned mb) { return Reg<>{kCan1Base + 0x188 + 0x10 * mb}; }
inline constexpr Reg<> tdhr(unsigned mb) { return Reg<>{kCan1Base + 0x18C + 0x10 * mb}; }
inline constexpr Reg<> kRi0r{kCan1Base + 0x1B0};
inline constexpr Reg<> kRdt0r{kCan1Base + 0x1B4};
inline constexpr Reg<> kRdl0r{kCan1Base + 0x1B8};
inline constexpr Reg<> kRdh0r{kCan1Base + 0x1BC};
inline constexpr Reg<Fmr> kFmr{kCan1Base + 0x200};
inline constexpr Reg<> kFm1r{kCan1Base + 0x204};   ///< 0: mask mode
inline constexpr Reg<> kFs1r{kCan1Base + 0x20C};   ///< 1: single 32-bit scale
inline constexpr Reg<> kFfa1r{kCan1Base + 0x214};  ///< 0: FIFO 0
inline constexpr Reg<> kFa1r{kCan1Base + 0x21C};   ///< filter active
inline constexpr Reg<> filter_r1(unsigned bank) { return Reg<>{kCan1Base + 0x240 + 8 * bank}; }
inline constexpr Reg<> filter_r2(unsigned bank) { return Reg<>{kCan1Base + 0x244 + 8 * bank}; }
}  // namespace can

// ---------------------------------------------------------------------------------------------
// Cortex-M4 core peripherals (ARM DUI 0553, section 4)
namespace systick {
enum class Ctrl : std::uint32_t {
  kEnable = 1u << 0,
  kTickInt = 1u << 1,
  kClkSource = 1u << 2,  ///< 1: processor clock, 0: processor clock / 8
  kCountFlag = 1u << 16,
};
inline constexpr Reg<Ctrl> kCtrl{0xE000'E010};
inline constexpr Reg<> kLoad{0xE000'E014};  ///< 24-bit reload
inline constexpr Reg<> kVal{0xE000'E018};
inline constexpr std::uint32_t kMaxReload = 0x00FF'FFFF;
}  // namespace systick

namespace nvic {
inline constexpr Reg<> iser(unsigned irq) { return Reg<>{0xE000'E100 + 4 * (irq / 32)}; }
inline constexpr Reg<> icer(unsigned irq) { return Reg<>{0xE000'E180 + 4 * (irq / 32)}; }
inline constexpr Reg<> icpr(unsigned irq) { return Reg<>{0xE000'E280 + 4 * (irq / 32)}; }
/// Interrupt priority registers are byte-addressed; the F4 implements the upper 4 bits.
inline volatile std::uint8_t& ipr(unsigned irq) {
  return *reinterpret_cast<volatile std::uint8_t*>(0xE000'E400 + irq);  // NOLINT
}
}  // namespace nvic

namespace scb {
inline constexpr Reg<> kVtor{0xE000'ED08};
inline constexpr Reg<> kAircr{0xE000'ED0C};
inline constexpr std::uint32_t kAircrVectKey = 0x05FAu << 16, kAircrSysResetReq = 1u << 2;
inline constexpr Reg<> kShpr3{0xE000'ED20};  ///< PendSV [23:16], SysTick [31:24] priority
inline constexpr Reg<> kShcsr{0xE000'ED24};  ///< system handler control and state
inline constexpr std::uint32_t kShcsrBusFaultEna = 1u << 17;
inline constexpr Reg<> kCfsr{0xE000'ED28};
inline constexpr std::uint32_t kCfsrMmarValid = 1u << 7, kCfsrBfarValid = 1u << 15;
inline constexpr std::uint32_t kCfsrPreciseErr = 1u << 9;  ///< BFSR.PRECISERR
inline constexpr Reg<> kHfsr{0xE000'ED2C};
inline constexpr Reg<> kMmfar{0xE000'ED34};  ///< MemManage fault address (CFSR.MMARVALID)
inline constexpr Reg<> kBfar{0xE000'ED38};   ///< BusFault address (CFSR.BFARVALID)
inline constexpr Reg<> kCpacr{0xE000'ED88};  ///< CP10/CP11 full access: bits 20..23
}  // namespace scb

/// Memory protection unit, PMSAv7 (ARM DUI 0553 4.5): 8 regions on the Cortex-M4.
namespace mpu {
inline constexpr Reg<> kType{0xE000'ED90};  ///< DREGION [15:8]: number of regions (0: no MPU)
enum class Ctrl : std::uint32_t {
  kEnable = 1u << 0,
  kHfNmiEna = 1u << 1,    ///< keep the MPU on in HardFault and NMI handlers (we leave it 0)
  kPrivDefEna = 1u << 2,  ///< privileged code sees the default map where no region matches
};
inline constexpr Reg<Ctrl> kCtrl{0xE000'ED94};
inline constexpr Reg<> kRnr{0xE000'ED98};   ///< region number
inline constexpr Reg<> kRbar{0xE000'ED9C};  ///< region base address (aligned to the size)
inline constexpr Reg<> kRasr{0xE000'EDA0};  ///< region attributes and size
inline constexpr std::uint32_t kRasrEnable = 1u << 0;
using RasrSize = Field<1, 5>;  ///< region size 2^(SIZE+1) bytes, SIZE >= 4 (32 bytes)
using RasrAp = Field<24, 3>;   ///< access permission: 0 no access for anyone
inline constexpr std::uint32_t kRasrXn = 1u << 28;  ///< no instruction fetch
}  // namespace mpu

/// STM32F405 interrupt numbers (RM0090 table 61) of the peripherals this project uses.
enum class Irq : unsigned {
  kDma1Stream6 = 17,
  kCan1Tx = 19,
  kCan1Rx0 = 20,
  kCan1Sce = 22,
  kTim2 = 28,
  kSpi1 = 35,
  kUsart2 = 38,
  kDma2Stream0 = 56,
  kDma2Stream3 = 59,
};
inline constexpr unsigned kIrqCount = 82;  ///< F405 vector table: 16 + 82 entries

/// Enables an interrupt at a priority (0 highest .. 15 lowest).
inline void irq_enable(Irq irq, unsigned priority) {
  const auto n = static_cast<unsigned>(irq);
  nvic::ipr(n) = static_cast<std::uint8_t>((priority & 0xF) << 4);
  nvic::iser(n).write(1u << (n % 32));
}
inline void irq_disable(Irq irq) {
  const auto n = static_cast<unsigned>(irq);
  nvic::icer(n).write(1u << (n % 32));
  dsb();
  isb();
}

}  // namespace ahrs::hal::stm32f4
