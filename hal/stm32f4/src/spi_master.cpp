#include "ahrs/hal/stm32f4/spi_master.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr spi::Regs kSpi1{kSpi1Base};
constexpr Pin kSck{Port::kA, 5};
constexpr Pin kMiso{Port::kA, 6};
constexpr Pin kMosi{Port::kA, 7};

}  // namespace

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
  ready_ = true;
  return Status::Ok();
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
