#include "ahrs/hal/stm32f4/can.hpp"

#include "ahrs/hal/stm32f4/gpio.hpp"
#include "ahrs/hal/stm32f4/regs.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr Pin kRxPin{Port::kB, 8};
constexpr Pin kTxPin{Port::kB, 9};
Can1* g_can1 = nullptr;

std::uint32_t pack(const std::array<std::byte, 8>& d, unsigned first) {
  return static_cast<std::uint32_t>(d[first]) | static_cast<std::uint32_t>(d[first + 1]) << 8 |
         static_cast<std::uint32_t>(d[first + 2]) << 16 |
         static_cast<std::uint32_t>(d[first + 3]) << 24;
}
void unpack(std::uint32_t w, std::array<std::byte, 8>& d, unsigned first) {
  for (unsigned i = 0; i < 4; ++i) d[first + i] = static_cast<std::byte>((w >> (8 * i)) & 0xFF);
}

Can1::MailboxFrame to_mailbox(const CanFrame& frame) {
  const std::uint32_t id = frame.extended ? can::TirExid::value(frame.id) | mask(can::Tir::kIde)
                                          : can::TirStid::value(frame.id);
  return {id | (frame.remote ? mask(can::Tir::kRtr) : 0u), can::TdtrDlc::value(frame.dlc),
          pack(frame.data, 0), pack(frame.data, 4)};
}

/// Filter bank 0 in 32-bit identifier-list mode: exactly `id` as a standard data frame (IDE and
/// RTR 0), twice (the bank's two list entries), into FIFO 0.
void accept_only(std::uint16_t id) {
  can::kFmr.set(can::Fmr::kFinit);
  can::kFa1r.write(can::kFa1r.read() & ~1u);
  can::kFm1r.write(can::kFm1r.read() | 1u);     // list mode
  can::kFs1r.write(can::kFs1r.read() | 1u);     // single 32-bit scale
  can::kFfa1r.write(can::kFfa1r.read() & ~1u);  // FIFO 0
  can::filter_r1(0).write(can::TirStid::value(id));
  can::filter_r2(0).write(can::TirStid::value(id));
  can::kFa1r.write(can::kFa1r.read() | 1u);
  can::kFmr.clear(can::Fmr::kFinit);
}

}  // namespace

Status Can1::init(const ClockTree& tree, const CanConfig& config, const hal::Clock* clock) {
  const CanTiming t = can_timing_for(tree.pclk1_hz, config.bitrate);
  if (!t.valid() || config.accept_id > kCanMaxStandardId) return StatusCode::kInvalidArgument;
  clock_ = clock;
  listen_only_ = config.listen_only;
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
                  can::BtrTs2::value(t.ts2 - 1) | can::BtrSjw::value(t.sjw - 1) |
                  (config.listen_only ? mask(can::Btr::kSilm) : 0u));
  accept_only(config.accept_id);

  g_can1 = this;
  queue_head_ = 0;
  queue_tail_ = 0;
  can::kIer.write(can::kIerTmeie | can::kIerBofie | can::kIerEpvie | can::kIerErrie);
  irq_enable(Irq::kCan1Tx, kCan1Priority);
  irq_enable(Irq::kCan1Sce, kCan1Priority);

  // Leave initialisation mode: the controller waits for 11 recessive bits (bus idle).
  can::kMcr.clear(can::Mcr::kInrq);
  if (!wait_until([] { return !can::kMsr.test(can::Msr::kInak); }, kModePolls)) {
    return StatusCode::kUnavailable;
  }
  ready_ = true;
  return Status::Ok();
}

std::uint32_t Can1::now_us32() const {
  return clock_ != nullptr ? static_cast<std::uint32_t>(clock_->now_us()) : 0;
}

void Can1::load_mailboxes() {
  while (queue_tail_ != queue_head_) {
    const std::uint32_t tsr = can::kTsr.read();
    if ((tsr & (can::tsr_tme(0) | can::tsr_tme(1) | can::tsr_tme(2))) == 0) return;
    const unsigned mb = can::TsrCode::get(tsr);  // the next empty mailbox
    const MailboxFrame& m = queue_[queue_tail_ % kQueueFrames];
    can::tdtr(mb).write(m.tdtr);
    can::tdlr(mb).write(m.tdlr);
    can::tdhr(mb).write(m.tdhr);
    can::tir(mb).write(m.tir | mask(can::Tir::kTxrq));
    loaded_us32_[mb] = now_us32();
    queue_tail_ = queue_tail_ + 1;
  }
}

Status Can1::DoSend(const CanFrame& frame) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  if (listen_only_) return StatusCode::kUnavailable;                     // never transmits
  if (can::kEsr.test(can::Esr::kBoff)) return StatusCode::kUnavailable;  // recovering (ABOM)
  service();
  const MailboxFrame m = to_mailbox(frame);
  CriticalSection cs;  // the TX interrupt moves the queue too
  if (queue_head_ - queue_tail_ >= kQueueFrames) return StatusCode::kResourceExhausted;
  queue_[queue_head_ % kQueueFrames] = m;
  queue_head_ = queue_head_ + 1;
  load_mailboxes();
  ++frames_sent_;
  return Status::Ok();
}

void Can1::on_tx_interrupt() {
  const std::uint32_t tsr = can::kTsr.read();
  std::uint32_t done = 0;
  for (unsigned mb = 0; mb < 3; ++mb) {
    if ((tsr & can::tsr_rqcp(mb)) == 0) continue;
    done |= can::tsr_rqcp(mb);
    // With automatic retransmission a request ends without TXOK only when it was aborted.
    if ((tsr & can::tsr_txok(mb)) == 0) tx_aborted_ = tx_aborted_ + 1;
  }
  can::kTsr.write(done);  // rc_w1: clears RQCP, TXOK, ALST, TERR of those mailboxes
  load_mailboxes();
}

void Can1::service() {
  const std::uint32_t now = now_us32();
  const std::uint32_t tsr = can::kTsr.read();
  bool gave_up = false;
  for (unsigned mb = 0; mb < 3; ++mb) {
    const bool pending = (tsr & can::tsr_tme(mb)) == 0 && (tsr & can::tsr_abrq(mb)) == 0;
    if (pending && now - loaded_us32_[mb] >= kTxTimeoutMs * 1000) {
      can::kTsr.write(can::tsr_abrq(mb));  // counted when the abort completes (on_tx_interrupt)
      gave_up = true;
    }
  }
  if (gave_up && can::EsrLec::get(can::kEsr.read()) == can::kLecAckError) {
    // Nobody acknowledges: what waits behind the aborted frames would only time out too.
    CriticalSection cs;
    tx_aborted_ = tx_aborted_ + (queue_head_ - queue_tail_);
    queue_tail_ = queue_head_;
  }
  if (can::kRf0r.test(can::Rf0r::kFovr)) {
    ++rx_overruns_;
    can::kRf0r.write_bits(can::Rf0r::kFovr);  // rc_w1
  }
}

std::size_t Can1::DoTxSpace() const {
  if (!ready_ || listen_only_ || can::kEsr.test(can::Esr::kBoff)) return 0;
  const std::uint32_t tsr = can::kTsr.read();
  std::size_t empty = 0;
  for (unsigned mb = 0; mb < 3; ++mb) empty += (tsr & can::tsr_tme(mb)) != 0 ? 1 : 0;
  return empty + kQueueFrames - (queue_head_ - queue_tail_);
}

Result<CanFrame> Can1::DoReceive(std::uint32_t timeout_ms) {
  if (!ready_) return StatusCode::kFailedPrecondition;
  service();
  const std::uint64_t start = clock_ != nullptr ? clock_->now_us() : 0;
  while (can::Rf0rFmp::get(can::kRf0r.read()) == 0) {
    if (timeout_ms == 0 || clock_ == nullptr ||
        clock_->now_us() - start >= std::uint64_t{timeout_ms} * 1000) {
      return StatusCode::kDeadlineExceeded;
    }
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
  if (listen_only_) return CanBusState::kListenOnly;
  const std::uint32_t esr = can::kEsr.read();
  if ((esr & mask(can::Esr::kBoff)) != 0) return CanBusState::kBusOff;
  if ((esr & mask(can::Esr::kEpvf)) != 0) return CanBusState::kErrorPassive;
  return CanBusState::kErrorActive;
}

hal::CanCounters Can1::DoCounters() const {
  return {
      .bus_off_events = bus_off_events_, .tx_aborted = tx_aborted_, .rx_overruns = rx_overruns_};
}

std::uint8_t Can1::tx_error_count() const {
  return static_cast<std::uint8_t>(can::EsrTec::get(can::kEsr.read()));
}

void Can1::on_status_change() {
  if (can::kEsr.test(can::Esr::kBoff)) bus_off_events_ = bus_off_events_ + 1;
  can::kMsr.write(can::kMsrErri);  // rc_w1
}

}  // namespace ahrs::hal::stm32f4

extern "C" void CAN1_TX_IRQHandler() {
  if (ahrs::hal::stm32f4::g_can1 != nullptr) ahrs::hal::stm32f4::g_can1->on_tx_interrupt();
}

extern "C" void CAN1_SCE_IRQHandler() {
  if (ahrs::hal::stm32f4::g_can1 != nullptr) ahrs::hal::stm32f4::g_can1->on_status_change();
}
