#include "ahrs/hal/stm32f4/can.hpp"

#include "ahrs/hal/stm32f4/gpio.hpp"
#include "ahrs/hal/stm32f4/regs.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr Pin kRxPin{Port::kB, 8};
constexpr Pin kTxPin{Port::kB, 9};
constexpr std::uint32_t kIerBofie = 1u << 10;  // CAN_IER: bus-off interrupt enable
constexpr std::uint32_t kIerEpvie = 1u << 9;   // error passive
constexpr std::uint32_t kIerErrie = 1u << 15;  // error interrupt (gates the three above)
constexpr std::uint32_t kMsrErri = 1u << 2;    // CAN_MSR: error interrupt flag, write 1 to clear
Can1* g_can1 = nullptr;

std::uint32_t pack(const std::array<std::byte, 8>& d, unsigned first) {
  return static_cast<std::uint32_t>(d[first]) | static_cast<std::uint32_t>(d[first + 1]) << 8 |
         static_cast<std::uint32_t>(d[first + 2]) << 16 |
         static_cast<std::uint32_t>(d[first + 3]) << 24;
}
void unpack(std::uint32_t w, std::array<std::byte, 8>& d, unsigned first) {
  for (unsigned i = 0; i < 4; ++i) d[first + i] = static_cast<std::byte>((w >> (8 * i)) & 0xFF);
}

}  // namespace

Status Can1::init(const ClockTree& tree, std::uint32_t bitrate, const hal::Clock* clock) {
  const CanTiming t = can_timing_for(tree.pclk1_hz, bitrate);
  if (!t.valid()) return StatusCode::kInvalidArgument;
  clock_ = clock;
  rcc::kApb1enr.set(rcc::Apb1enr::kCan1);
  (void)rcc::kApb1enr.read();
  configure_alternate(kRxPin, AltFn::kCan1, PinSpeed::kHigh, PinPull::kUp);
  configure_alternate(kTxPin, AltFn::kCan1, PinSpeed::kHigh);

  // Sleep -> initialisation mode.
  can::kMcr.clear(can::Mcr::kSleep);
  can::kMcr.set(can::Mcr::kInrq);
  if (!wait_until([] { return can::kMsr.test(can::Msr::kInak); }, kModePolls)) {
    return StatusCode::kUnavailable;
  }

  // Automatic bus-off recovery, TX in request order, no automatic wake-up, retransmit on error.
  can::kMcr.write(mask(can::Mcr::kInrq, can::Mcr::kAbom, can::Mcr::kTxfp));
  can::kBtr.write(can::BtrBrp::value(t.brp - 1) | can::BtrTs1::value(t.ts1 - 1) |
                  can::BtrTs2::value(t.ts2 - 1) | can::BtrSjw::value(t.sjw - 1));

  // Filter bank 0: 32-bit mask mode, mask 0 -> accept every frame into FIFO 0.
  can::kFmr.set(can::Fmr::kFinit);
  can::kFa1r.write(can::kFa1r.read() & ~1u);
  can::kFm1r.write(can::kFm1r.read() & ~1u);
  can::kFs1r.write(can::kFs1r.read() | 1u);
  can::kFfa1r.write(can::kFfa1r.read() & ~1u);
  can::filter_r1(0).write(0);
  can::filter_r2(0).write(0);
  can::kFa1r.write(can::kFa1r.read() | 1u);
  can::kFmr.clear(can::Fmr::kFinit);

  g_can1 = this;
  can::kIer.write(kIerBofie | kIerEpvie | kIerErrie);
  irq_enable(Irq::kCan1Sce, kCan1Priority);

  // Leave initialisation mode: the controller waits for 11 recessive bits (bus idle).
  can::kMcr.clear(can::Mcr::kInrq);
  if (!wait_until([] { return !can::kMsr.test(can::Msr::kInak); }, kModePolls)) {
    return StatusCode::kUnavailable;
  }
  ready_ = true;
  return Status::Ok();
}

Status Can1::DoSend(const CanFrame& frame) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  if (can::kEsr.test(can::Esr::kBoff)) return StatusCode::kUnavailable;  // recovering (ABOM)
  const std::uint32_t tsr = can::kTsr.read();
  constexpr std::uint32_t kAnyEmpty = (1u << 26) | (1u << 27) | (1u << 28);
  if ((tsr & kAnyEmpty) == 0) return StatusCode::kResourceExhausted;
  const unsigned mb = can::TsrCode::get(tsr);  // next empty mailbox
  const std::uint32_t id = frame.extended ? can::TirExid::value(frame.id) | mask(can::Tir::kIde)
                                          : can::TirStid::value(frame.id);
  can::tdtr(mb).write(can::TdtrDlc::value(frame.dlc));
  can::tdlr(mb).write(pack(frame.data, 0));
  can::tdhr(mb).write(pack(frame.data, 4));
  can::tir(mb).write(id | (frame.remote ? mask(can::Tir::kRtr) : 0u) | mask(can::Tir::kTxrq));
  ++frames_sent_;
  return Status::Ok();
}

std::size_t Can1::DoTxSpace() const {
  if (!ready_ || can::kEsr.test(can::Esr::kBoff)) return 0;
  const std::uint32_t tsr = can::kTsr.read();
  std::size_t empty = 0;
  for (unsigned bit = 26; bit <= 28; ++bit) empty += (tsr >> bit) & 1u;  // TME0..TME2
  return empty;
}

Result<CanFrame> Can1::DoReceive(std::uint32_t timeout_ms) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  const std::uint64_t start = clock_ != nullptr ? clock_->now_us() : 0;
  while (can::Rf0rFmp::get(can::kRf0r.read()) == 0) {
    if (timeout_ms == 0 || clock_ == nullptr ||
        clock_->now_us() - start >= std::uint64_t{timeout_ms} * 1000) {
      return StatusCode::kDeadlineExceeded;
    }
  }
  if (can::kRf0r.test(can::Rf0r::kFovr)) {
    ++rx_overruns_;
    can::kRf0r.write_bits(can::Rf0r::kFovr);  // rc_w1
  }
  CanFrame f{};
  const std::uint32_t rir = can::kRi0r.read();
  f.extended = (rir & mask(can::Tir::kIde)) != 0;
  f.remote = (rir & mask(can::Tir::kRtr)) != 0;
  f.id = f.extended ? can::TirExid::get(rir) : can::TirStid::get(rir);
  f.dlc = static_cast<std::uint8_t>(can::TdtrDlc::get(can::kRdt0r.read()));
  if (f.dlc > 8) f.dlc = 8;
  unpack(can::kRdl0r.read(), f.data, 0);
  unpack(can::kRdh0r.read(), f.data, 4);
  f.timestamp_us = clock_ != nullptr ? clock_->now_us() : 0;
  can::kRf0r.write_bits(can::Rf0r::kRfom);  // release the FIFO slot
  return f;
}

CanBusState Can1::DoState() const {
  if (!ready_) return CanBusState::kBusOff;
  const std::uint32_t esr = can::kEsr.read();
  if ((esr & mask(can::Esr::kBoff)) != 0) return CanBusState::kBusOff;
  if ((esr & mask(can::Esr::kEpvf)) != 0) return CanBusState::kErrorPassive;
  return CanBusState::kErrorActive;
}

std::uint8_t Can1::tx_error_count() const {
  return static_cast<std::uint8_t>(can::EsrTec::get(can::kEsr.read()));
}

void Can1::on_status_change() {
  if (can::kEsr.test(can::Esr::kBoff)) bus_off_events_ = bus_off_events_ + 1;
  can::kMsr.write(kMsrErri);  // rc_w1
}

}  // namespace ahrs::hal::stm32f4

extern "C" void CAN1_SCE_IRQHandler() {
  if (ahrs::hal::stm32f4::g_can1 != nullptr) ahrs::hal::stm32f4::g_can1->on_status_change();
}
