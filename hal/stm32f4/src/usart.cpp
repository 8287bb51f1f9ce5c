#include "ahrs/hal/stm32f4/usart.hpp"

#include <array>

#include "ahrs/hal/stm32f4/gpio.hpp"
#include "ahrs/hal/stm32f4/regs.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr usart::Regs kUsart2{kUsart2Base};
constexpr dma::Stream kTxStream{kDma1Base, 6};  // RM0090 table 42: DMA1 stream 6 channel 4
constexpr std::uint32_t kTxChannel = 4;
constexpr Pin kTxPin{Port::kA, 2};
constexpr Pin kRxPin{Port::kA, 3};
Usart2* g_usart2 = nullptr;
std::array<std::byte, Usart2::kTxCapacity> g_ring;     // .bss
std::array<std::byte, Usart2::kRxCapacity> g_rx_ring;  // .bss

constexpr std::uint32_t kMask = Usart2::kTxCapacity - 1;
constexpr std::uint32_t kWrap = 2 * Usart2::kTxCapacity - 1;  // counters run mod 2 * capacity
constexpr std::uint32_t kRxMask = Usart2::kRxCapacity - 1;
static_assert((Usart2::kTxCapacity & kMask) == 0, "capacity must be a power of two");
static_assert((Usart2::kRxCapacity & kRxMask) == 0, "capacity must be a power of two");

std::uint32_t address_of(const void* p) {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(p));
}

}  // namespace

bool Usart2::probe_dma() {
  // The stream's address registers are plain read/write while it is off: a controller that is
  // not there (an emulator without DMA) reads back 0.
  rcc::kAhb1enr.set(rcc::Ahb1enr::kDma1);
  (void)rcc::kAhb1enr.read();
  kTxStream.cr().write(0);
  kTxStream.m0ar().write(address_of(g_ring.data()));
  kTxStream.par().write(static_cast<std::uint32_t>(kUsart2.dr().address()));
  return kTxStream.m0ar().read() == address_of(g_ring.data()) &&
         kTxStream.par().read() == kUsart2.dr().address();
}

Status Usart2::init(const ClockTree& tree, std::uint32_t baud, const hal::Clock* clock) {
  if (baud == 0) return StatusCode::kInvalidArgument;
  const std::uint32_t brr = brr_for(tree.pclk1_hz, baud);
  if (brr < 16 || brr > 0xFFFF) return StatusCode::kInvalidArgument;
  const std::uint32_t actual = tree.pclk1_hz / brr;
  const std::uint32_t err = actual > baud ? actual - baud : baud - actual;
  if (err * 50 > baud) return StatusCode::kInvalidArgument;  // > 2 %

  irq_disable(Irq::kUsart2);
  irq_disable(Irq::kDma1Stream6);
  clock_ = clock;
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
  chunk_ = 0;
  rx_head_ = 0;
  rx_tail_ = 0;
  g_usart2 = this;
  tx_dma_ = probe_dma();
  if (tx_dma_) {
    kTxStream.ifcr().write(kTxStream.flags(dma::kFlagAll));
    kTxStream.fcr().write(0);  // direct mode
    kUsart2.cr3().write_bits(usart::Cr3::kDmat);
    irq_enable(Irq::kDma1Stream6, kUsart2Priority);
  }
  kUsart2.cr1().write_bits(usart::Cr1::kUe, usart::Cr1::kTe, usart::Cr1::kRe, usart::Cr1::kRxneie);
  irq_enable(Irq::kUsart2, kUsart2Priority);
  ready_ = true;
  return Status::Ok();
}

std::size_t Usart2::tx_pending() const { return (head_ - tail_) & kWrap; }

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
  head_ = head & kWrap;
  bytes_refused_ += static_cast<std::uint32_t>(data.size() - n);
  {
    CriticalSection cs;
    if (tx_dma_) {
      if (chunk_ == 0) start_chunk();
    } else {
      pump();
    }
  }
  return n;
}

void Usart2::start_chunk() {
  const std::uint32_t pending = (head_ - tail_) & kWrap;
  if (pending == 0) return;
  const std::uint32_t start = tail_ & kMask;
  const std::uint32_t to_end = kTxCapacity - start;
  const std::uint32_t n = pending < to_end ? pending : to_end;
  chunk_ = n;
  kTxStream.ifcr().write(kTxStream.flags(dma::kFlagAll));
  kTxStream.m0ar().write(address_of(&g_ring[start]));
  kTxStream.ndtr().write(n);
  kTxStream.cr().write(dma::CrChsel::value(kTxChannel) |
                       dma::CrDir::value(dma::kDirMemoryToPeripheral) | dma::CrPl::value(1) |
                       mask(dma::Cr::kMinc, dma::Cr::kTcie, dma::Cr::kTeie, dma::Cr::kEn));
}

void Usart2::on_dma_interrupt() {
  const std::uint32_t isr = kTxStream.isr().read();
  kTxStream.ifcr().write(kTxStream.flags(dma::kFlagAll));
  if ((isr & kTxStream.flags(dma::kFlagTc | dma::kFlagTe)) == 0) return;
  // A transfer error (the ring is plain SRAM: never expected) ends the chunk like a completion:
  // its bytes are given up rather than retried forever.
  tail_ = (tail_ + chunk_) & kWrap;
  chunk_ = 0;
  start_chunk();
}

void Usart2::pump() {
  std::uint32_t tail = tail_;
  const std::uint32_t head = head_;
  while (tail != head && kUsart2.sr().test(usart::Sr::kTxe)) {
    kUsart2.dr().write(static_cast<std::uint32_t>(g_ring[tail & kMask]));
    tail = (tail + 1) & kWrap;
  }
  tail_ = tail;
  if (tail != head) {
    kUsart2.cr1().set(usart::Cr1::kTxeie);
  } else {
    kUsart2.cr1().clear(usart::Cr1::kTxeie);
  }
}

void Usart2::receive_bytes() {
  // Reading SR then DR clears RXNE and ORE; an overrun lost at least one byte.
  for (int i = 0; i < 4; ++i) {
    const std::uint32_t sr = kUsart2.sr().read();
    if ((sr & (mask(usart::Sr::kRxne) | mask(usart::Sr::kOre))) == 0) return;
    const auto b = static_cast<std::byte>(kUsart2.dr().read() & 0xFF);
    if ((sr & mask(usart::Sr::kOre)) != 0) rx_lost_ = rx_lost_ + 1;
    if ((sr & mask(usart::Sr::kRxne)) == 0) continue;
    if (rx_head_ - rx_tail_ >= kRxCapacity) {
      rx_lost_ = rx_lost_ + 1;  // the main loop has not taken the earlier bytes
    } else {
      g_rx_ring[rx_head_ & kRxMask] = b;
      rx_head_ = rx_head_ + 1;
    }
  }
}

void Usart2::on_interrupt() {
  receive_bytes();
  if (!tx_dma_) pump();
}

Result<std::size_t> Usart2::DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  const std::uint64_t start = clock_ != nullptr ? clock_->now_us() : 0;
  while (rx_head_ == rx_tail_) {
    if (timeout_ms == 0 || clock_ == nullptr ||
        clock_->now_us() - start >= std::uint64_t{timeout_ms} * 1000) {
      return StatusCode::kDeadlineExceeded;
    }
  }
  std::size_t n = 0;
  std::uint32_t tail = rx_tail_;
  const std::uint32_t head = rx_head_;
  while (n < out.size() && tail != head) out[n++] = g_rx_ring[tail++ & kRxMask];
  dmb();  // bytes read before the slots are handed back to the interrupt
  rx_tail_ = tail;
  return n;
}

bool Usart2::drain(std::uint32_t max_polls) {
  if (!ready_) return false;
  return wait_until(
      [this] {
        if (!tx_dma_) {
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

extern "C" void DMA1_Stream6_IRQHandler() {
  if (ahrs::hal::stm32f4::g_usart2 != nullptr) ahrs::hal::stm32f4::g_usart2->on_dma_interrupt();
}
