#include "ahrs/hal/stm32f4/spi_master.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr spi::Regs kSpi1{kSpi1Base};
constexpr Pin kSck{Port::kA, 5};
constexpr Pin kMiso{Port::kA, 6};
constexpr Pin kMosi{Port::kA, 7};
constexpr dma::Stream kRxStream{kDma2Base, 0};  // RM0090 table 43: channel 3 = SPI1_RX
constexpr dma::Stream kTxStream{kDma2Base, 3};  // channel 3 = SPI1_TX
constexpr std::uint32_t kSpi1Channel = 3;
Spi1Master* g_spi1 = nullptr;

std::uint32_t address_of(const void* p) {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(p));
}

/// Points a stream at SPI1_DR and `memory`, `n` bytes, and enables it.
void arm(const dma::Stream& s, std::uint32_t dir, const void* memory, std::size_t n,
         std::uint32_t interrupts) {
  s.cr().write(0);
  s.ifcr().write(s.flags(dma::kFlagAll));
  s.par().write(static_cast<std::uint32_t>(kSpi1.dr().address()));
  s.m0ar().write(address_of(memory));
  s.ndtr().write(static_cast<std::uint32_t>(n));
  s.fcr().write(0);  // direct mode
  s.cr().write(dma::CrChsel::value(kSpi1Channel) | dma::CrDir::value(dir) | dma::CrPl::value(2) |
               mask(dma::Cr::kMinc) | interrupts | mask(dma::Cr::kEn));
}

}  // namespace

bool Spi1Master::probe_dma() {
  // A stream's address register is plain read/write while the stream is off; a DMA controller
  // that is not there (an emulator) reads back 0.
  rcc::kAhb1enr.set(rcc::Ahb1enr::kDma2);
  (void)rcc::kAhb1enr.read();
  kRxStream.cr().write(0);
  const std::uint32_t probe = address_of(this);
  kRxStream.m0ar().write(probe);
  return kRxStream.m0ar().read() == probe;
}

Status Spi1Master::init(const ClockTree& tree) {
  if (config_.chip_count == 0 || config_.chip_count > Spi1Config::kMaxChips) {
    return StatusCode::kInvalidArgument;
  }
  const std::uint32_t br = divider_code(tree.pclk2_hz, config_.max_clock_hz);
  if (br > 7) return StatusCode::kInvalidArgument;
  clock_hz_ = tree.pclk2_hz >> (br + 1);
  // One byte is 8 SCLK = 8 * 2^(br+1) PCLK2 cycles; a poll costs at least two core cycles and the
  // core runs at >= PCLK2, so this bound is >= 2x the byte time (plus slack for slow buses).
  polls_per_byte_ = 8u * (2u << br) * (tree.hclk_hz / tree.pclk2_hz) + 64u;

  for (std::uint8_t i = 0; i < config_.chip_count; ++i) {
    configure_output(config_.chip_selects[i], PinSpeed::kMedium, /*initial_high=*/true);
  }
  rcc::kApb2enr.set(rcc::Apb2enr::kSpi1);
  (void)rcc::kApb2enr.read();
  configure_alternate(kSck, AltFn::kSpi1, PinSpeed::kHigh);
  configure_alternate(kMiso, AltFn::kSpi1, PinSpeed::kHigh, PinPull::kDown);  // dead bus reads 0
  configure_alternate(kMosi, AltFn::kSpi1, PinSpeed::kHigh);

  // Software slave management with SSI high keeps the master from mode faults (no NSS pin).
  cr1_ = mask(spi::Cr1::kMstr, spi::Cr1::kSsm, spi::Cr1::kSsi) | spi::Cr1Br::value(br) |
         (config_.cpol ? mask(spi::Cr1::kCpol) : 0u) | (config_.cpha ? mask(spi::Cr1::kCpha) : 0u);
  kSpi1.cr1().write(cr1_);
  kSpi1.cr2().write(0);
  kSpi1.cr1().write(cr1_ | mask(spi::Cr1::kSpe));
  g_spi1 = this;
  dma_ = probe_dma();
  if (dma_) irq_enable(Irq::kDma2Stream0, kTim2Priority);  // the sample path's own priority
  ready_ = true;
  return Status::Ok();
}

Status Spi1Master::DoStartTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                                   std::span<std::byte> rx, hal::SpiCompletion& done) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  if (!dma_ || rx.empty()) {  // polled: ends here
    done.on_spi_done(DoTransfer(chip, tx, rx));
    return Status::Ok();
  }
  if (done_ != nullptr) return StatusCode::kResourceExhausted;
  if (kSpi1.sr().test(spi::Sr::kRxne)) (void)kSpi1.dr().read();  // a stale byte
  done_ = &done;
  chip_ = chip;
  write(config_.chip_selects[chip], false);
  // RX first, so that no received byte can find its stream not ready (RM0090 28.3.9).
  arm(kRxStream, dma::kDirPeripheralToMemory, rx.data(), rx.size(),
      mask(dma::Cr::kTcie, dma::Cr::kTeie));
  arm(kTxStream, dma::kDirMemoryToPeripheral, tx.data(), tx.size(), 0);
  kSpi1.cr2().write_bits(spi::Cr2::kRxdmaen, spi::Cr2::kTxdmaen);  // the TX request starts it
  return Status::Ok();
}

void Spi1Master::on_rx_dma_interrupt() {
  const std::uint32_t isr = kRxStream.isr().read();
  kRxStream.ifcr().write(kRxStream.flags(dma::kFlagAll));
  if (done_ == nullptr) return;
  if ((isr & kRxStream.flags(dma::kFlagTe)) != 0) {
    finish(StatusCode::kDataLoss);
  } else if ((isr & kRxStream.flags(dma::kFlagTc)) != 0) {
    // Every byte is in, so SCLK has stopped; BSY confirms it before CS goes high.
    const bool idle = wait_until([] { return !kSpi1.sr().test(spi::Sr::kBsy); }, polls_per_byte_);
    finish(idle ? Status::Ok() : Status(StatusCode::kDeadlineExceeded));
  }
}

void Spi1Master::finish(Status status) {
  kSpi1.cr2().write(0);
  kTxStream.cr().write(0);
  kRxStream.cr().write(0);
  write(config_.chip_selects[chip_], true);
  if (!status.ok()) recover();
  hal::SpiCompletion* const done = done_;
  done_ = nullptr;  // the completion may start the next transfer
  done->on_spi_done(status);
}

void Spi1Master::DoAbort() {
  CriticalSection cs;
  if (done_ != nullptr) finish(StatusCode::kDeadlineExceeded);
}

void Spi1Master::recover() {
  // Reset the peripheral (RCC APB2RSTR) so that a stuck BSY/RXNE state cannot persist.
  ++timeouts_;
  rcc::kApb2rstr.set(rcc::Apb2enr::kSpi1);
  rcc::kApb2rstr.clear(rcc::Apb2enr::kSpi1);
  kSpi1.cr1().write(cr1_);
  kSpi1.cr1().write(cr1_ | mask(spi::Cr1::kSpe));
}

Status Spi1Master::DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                              std::span<std::byte> rx) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  const Pin cs = config_.chip_selects[chip];
  // Flush a stale byte (RXNE) so every read below belongs to its write.
  if (kSpi1.sr().test(spi::Sr::kRxne)) (void)kSpi1.dr().read();

  write(cs, false);
  Status result = Status::Ok();
  for (std::size_t i = 0; i < tx.size(); ++i) {
    if (!wait_until([] { return kSpi1.sr().test(spi::Sr::kTxe); }, polls_per_byte_)) {
      result = StatusCode::kDeadlineExceeded;
      break;
    }
    kSpi1.dr().write(static_cast<std::uint32_t>(tx[i]));
    if (!wait_until([] { return kSpi1.sr().test(spi::Sr::kRxne); }, polls_per_byte_)) {
      result = StatusCode::kDeadlineExceeded;
      break;
    }
    const auto b = static_cast<std::byte>(kSpi1.dr().read() & 0xFF);
    if (!rx.empty()) rx[i] = b;
  }
  if (result.ok()) {
    // The last byte has been received, so SCLK is idle; BSY confirms it before CS goes high.
    if (!wait_until([] { return !kSpi1.sr().test(spi::Sr::kBsy); }, polls_per_byte_)) {
      result = StatusCode::kDeadlineExceeded;
    }
  }
  write(cs, true);
  if (!result.ok()) recover();
  return result;
}

}  // namespace ahrs::hal::stm32f4

extern "C" void DMA2_Stream0_IRQHandler() {
  if (ahrs::hal::stm32f4::g_spi1 != nullptr) ahrs::hal::stm32f4::g_spi1->on_rx_dma_interrupt();
}
