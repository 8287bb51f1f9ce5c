#include "ahrs/hal/stm32f4/usart.hpp"

#include <array>

#include "ahrs/hal/stm32f4/gpio.hpp"
#include "ahrs/hal/stm32f4/regs.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr usart::Regs kUsart2{kUsart2Base};
constexpr Pin kTxPin{Port::kA, 2};
constexpr Pin kRxPin{Port::kA, 3};
Usart2* g_usart2 = nullptr;
std::array<std::byte, Usart2::kTxCapacity> g_ring;  // .bss

constexpr std::uint32_t kMask = Usart2::kTxCapacity - 1;
static_assert((Usart2::kTxCapacity & kMask) == 0, "capacity must be a power of two");

}  // namespace

Status Usart2::init(const ClockTree& tree, std::uint32_t baud) {
  if (baud == 0) return StatusCode::kInvalidArgument;
  const std::uint32_t brr = brr_for(tree.pclk1_hz, baud);
  if (brr < 16 || brr > 0xFFFF) return StatusCode::kInvalidArgument;
  const std::uint32_t actual = tree.pclk1_hz / brr;
  const std::uint32_t err = actual > baud ? actual - baud : baud - actual;
  if (err * 50 > baud) return StatusCode::kInvalidArgument;  // > 2 %

  irq_disable(Irq::kUsart2);
  rcc::kApb1enr.set(rcc::Apb1enr::kUsart2);
  (void)rcc::kApb1enr.read();
  configure_alternate(kTxPin, AltFn::kUsart2, PinSpeed::kMedium);
  configure_alternate(kRxPin, AltFn::kUsart2, PinSpeed::kMedium, PinPull::kUp);

  kUsart2.cr1().write(0);
  kUsart2.cr2().write(0);  // 1 stop bit
  kUsart2.cr3().write(0);
  kUsart2.brr().write(brr);
  head_ = 0;
  tail_ = 0;
  g_usart2 = this;
  kUsart2.cr1().write_bits(usart::Cr1::kUe, usart::Cr1::kTe, usart::Cr1::kRe);
  irq_enable(Irq::kUsart2, kUsart2Priority);
  ready_ = true;
  return Status::Ok();
}

std::size_t Usart2::tx_pending() const { return (head_ - tail_) & (2 * kTxCapacity - 1); }

std::size_t Usart2::DoWriteSpace() const { return ready_ ? kTxCapacity - tx_pending() : 0; }

Result<std::size_t> Usart2::DoWrite(std::span<const std::byte> data) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  const std::size_t space = kTxCapacity - tx_pending();
  const std::size_t n = data.size() < space ? data.size() : space;
  std::uint32_t head = head_;
  for (std::size_t i = 0; i < n; ++i) {
    g_ring[head & kMask] = data[i];
    ++head;
  }
  dmb();  // bytes in the ring before the new head is visible to the interrupt
  head_ = head & (2 * kTxCapacity - 1);
  bytes_refused_ += static_cast<std::uint32_t>(data.size() - n);
  {
    CriticalSection cs;
    pump();
  }
  return n;
}

void Usart2::pump() {
  // Counters run modulo 2 * capacity so that full and empty differ.
  std::uint32_t tail = tail_;
  const std::uint32_t head = head_;
  while (tail != head && kUsart2.sr().test(usart::Sr::kTxe)) {
    kUsart2.dr().write(static_cast<std::uint32_t>(g_ring[tail & kMask]));
    tail = (tail + 1) & (2 * kTxCapacity - 1);
  }
  tail_ = tail;
  if (tail != head) {
    kUsart2.cr1().set(usart::Cr1::kTxeie);
  } else {
    kUsart2.cr1().clear(usart::Cr1::kTxeie);
  }
}

void Usart2::on_interrupt() {
  const std::uint32_t sr = kUsart2.sr().read();
  if ((sr & (mask(usart::Sr::kRxne) | mask(usart::Sr::kOre))) != 0) {
    (void)kUsart2.dr().read();  // RX is not used: read to clear RXNE / ORE
  }
  pump();
}

bool Usart2::drain(std::uint32_t max_polls) {
  if (!ready_) return false;
  return wait_until(
      [this] {
        {
          CriticalSection cs;
          pump();
        }
        return tx_pending() == 0 && kUsart2.sr().test(usart::Sr::kTc);
      },
      max_polls);
}

}  // namespace ahrs::hal::stm32f4

extern "C" void USART2_IRQHandler() {
  if (ahrs::hal::stm32f4::g_usart2 != nullptr) ahrs::hal::stm32f4::g_usart2->on_interrupt();
}
