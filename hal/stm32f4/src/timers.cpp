#include "ahrs/hal/stm32f4/timers.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

// The interrupt handlers find their driver here (set by start(); one instance each).
SysTickClock* g_systick = nullptr;
Tim2SampleTimer* g_tim2 = nullptr;

constexpr tim::Regs kTim2{kTim2Base};

}  // namespace

// ---------------------------------------------------------------------------------------------
void SysTickClock::start(const ClockTree& tree) {
  cycles_per_ms_ = tree.hclk_hz / 1000;
  cycles_per_us_ = tree.hclk_hz / 1'000'000;
  g_systick = this;
  systick::kCtrl.write(0);
  systick::kLoad.write(cycles_per_ms_ - 1);
  systick::kVal.write(0);
  // SysTick is a system exception: its priority lives in SHPR3[31:24].
  scb::kShpr3.modify(0xFFu << 24, (kSysTickPriority << 4) << 24);
  systick::kCtrl.write_bits(systick::Ctrl::kClkSource, systick::Ctrl::kTickInt,
                            systick::Ctrl::kEnable);
}

void SysTickClock::on_interrupt() {
  ms_ = ms_ + 1;
  if (ms_sink_ != nullptr) ms_sink_->on_millisecond();
}

std::uint64_t SysTickClock::DoNowUs() const {
  // Read the millisecond count and the down-counter until no tick came in between. With
  // interrupts masked (or from a handler that SysTick cannot preempt) the count cannot move, so
  // also look at the pending tick (ICSR.PENDSTSET), before and after reading the counter: pending
  // before means one unaccounted wrap whatever the counter says; becoming pending in between
  // means the counter was read just before the wrap, so read it again after. Exact while
  // interrupts stay masked for less than 1 ms (a second wrap cannot be seen).
  constexpr std::uint32_t kPendStSet = 1u << 26;
  const Reg<> icsr{0xE000'ED04};
  std::uint64_t ms = 0;
  std::uint32_t val = 0;
  bool pending = false;
  for (int i = 0; i < 4; ++i) {
    ms = ms_;
    const bool before = (icsr.read() & kPendStSet) != 0;
    val = systick::kVal.read();
    pending = (icsr.read() & kPendStSet) != 0;
    if (!before && pending) val = systick::kVal.read();
    if (ms == ms_) break;
  }
  if (pending) ++ms;
  const std::uint32_t elapsed = cycles_per_ms_ - 1 - (val < cycles_per_ms_ ? val : 0);
  return ms * 1000 + elapsed / (cycles_per_us_ == 0 ? 1 : cycles_per_us_);
}

MaskedTime begin_masked_time() {
  constexpr std::uint32_t kPendStSet = 1u << 26;
  const Reg<> icsr{0xE000'ED04};
  (void)systick::kCtrl.read();  // clear COUNTFLAG: only wraps from here on count
  return MaskedTime{.tick_pending = (icsr.read() & kPendStSet) != 0};
}

void end_masked_time(MaskedTime started, std::uint32_t wraps_seen) {
  if (g_systick == nullptr || wraps_seen == 0) return;
  // The pending interrupt will count one wrap, unless it was pending for an earlier one.
  const std::uint32_t missed = started.tick_pending ? wraps_seen : wraps_seen - 1;
  g_systick->ms_ = g_systick->ms_ + missed;
}

// ---------------------------------------------------------------------------------------------
bool Tim2SampleTimer::tim2_counts() {
  rcc::kApb1enr.set(rcc::Apb1enr::kTim2);
  (void)rcc::kApb1enr.read();
  kTim2.cr1().write(0);
  kTim2.psc().write(0);
  kTim2.arr().write(0xFFFF'FFFF);
  kTim2.cnt().write(0);
  kTim2.egr().write_bits(tim::Egr::kUg);
  kTim2.cr1().write_bits(tim::Cr1::kCen);
  const std::uint32_t first = kTim2.cnt().read();
  const bool moved = wait_until([first] { return kTim2.cnt().read() != first; }, kCountCheckPolls);
  kTim2.cr1().write(0);
  return moved;
}

Status Tim2SampleTimer::DoStart(std::uint32_t rate_hz, hal::TickHandler& handler) {
  if (rate_hz > kMaxRateHz) return StatusCode::kInvalidArgument;
  DoStop();
  handler_ = &handler;
  rate_hz_ = rate_hz;
  phase_ = 0;
  window_ticks_ = 0;
  window_ms_ = 0;
  // A window of >= 200 ms and >= 20 periods: the phase of the window moves the count by one,
  // 5 % at most, well inside the +-20 % the check allows.
  window_len_ms_ = 20'000 / rate_hz > 200 ? 20'000 / rate_hz : 200;
  window_expected_ = rate_hz * window_len_ms_ / 1000;  // <= 10 kHz x 20 s: fits 32 bits
  g_tim2 = this;

  if (!tim2_counts()) {
    if (rate_hz > 1000) return StatusCode::kInvalidArgument;  // 1 ms resolution
    switch_to_systick(Fallback::kNotCounting);
    CriticalSection cs;
    systick_.ms_sink_ = this;
    return Status::Ok();
  }
  fallback_ = Fallback::kNone;
  const std::uint32_t reload = current_clocks().tim_apb1_hz() / rate_hz;
  if (reload < 2) return StatusCode::kInvalidArgument;
  kTim2.psc().write(0);
  kTim2.arr().write(reload - 1);
  kTim2.cnt().write(0);
  kTim2.cr1().write_bits(tim::Cr1::kUrs, tim::Cr1::kArpe);  // only overflow raises UIF
  kTim2.egr().write_bits(tim::Egr::kUg);                    // load PSC/ARR now
  kTim2.sr().write(0);
  kTim2.dier().write_bits(tim::Dier::kUie);
  const auto n = static_cast<unsigned>(Irq::kTim2);
  nvic::icpr(n).write(1u << (n % 32));
  {
    CriticalSection cs;
    systick_.ms_sink_ = this;
  }
  irq_enable(Irq::kTim2, kTim2Priority);
  kTim2.cr1().set(tim::Cr1::kCen);
  return Status::Ok();
}

void Tim2SampleTimer::switch_to_systick(Fallback why) {
  fallback_ = why;
  irq_disable(Irq::kTim2);
  if (rcc::kApb1enr.test(rcc::Apb1enr::kTim2)) {
    kTim2.dier().write(0);
    kTim2.cr1().clear(tim::Cr1::kCen);
  }
  phase_ = 0;
}

void Tim2SampleTimer::DoStop() {
  {
    CriticalSection cs;
    if (systick_.ms_sink_ == this) systick_.ms_sink_ = nullptr;
  }
  irq_disable(Irq::kTim2);
  if (rcc::kApb1enr.test(rcc::Apb1enr::kTim2)) {
    kTim2.cr1().clear(tim::Cr1::kCen);
    kTim2.dier().write(0);
  }
}

void Tim2SampleTimer::on_interrupt() {
  if (!kTim2.sr().test(tim::Sr::kUif)) return;
  // rc_w0: write 0 to UIF only. Read back so the clear lands before the exception returns (a late
  // clear re-enters the handler once).
  kTim2.sr().write(~mask(tim::Sr::kUif));
  (void)kTim2.sr().read();
  window_ticks_ = window_ticks_ + 1;
  if (handler_ != nullptr && fallback_ == Fallback::kNone) handler_->on_tick();
}

void Tim2SampleTimer::on_millisecond() {
  if (fallback_ == Fallback::kNone) {
    // Supervise TIM2 (a rate above 1 kHz cannot fall back: no supervision either).
    if (rate_hz_ > 1000 || ++window_ms_ < window_len_ms_) return;
    const std::uint32_t seen = window_ticks_;
    window_ticks_ = 0;
    window_ms_ = 0;
    // A rate off by more than 20 % (e.g. TIM2 clocked from something else than the tree says)
    // would mislabel the time of every sample: the host takes dt from the configured rate.
    if (5 * seen < 4 * window_expected_ || 5 * seen > 6 * window_expected_ + 5) {
      bad_window_ticks_ = seen;
      switch_to_systick(Fallback::kWrongRate);
    }
    return;
  }
  // Bresenham: rate_hz ticks per 1000 ms, spread as evenly as the 1 ms grid allows.
  phase_ += rate_hz_;
  if (phase_ >= 1000) {
    phase_ -= 1000;
    if (handler_ != nullptr) handler_->on_tick();
  }
}

}  // namespace ahrs::hal::stm32f4

extern "C" void SysTick_Handler() {
  if (ahrs::hal::stm32f4::g_systick != nullptr) ahrs::hal::stm32f4::g_systick->on_interrupt();
}

extern "C" void TIM2_IRQHandler() {
  if (ahrs::hal::stm32f4::g_tim2 != nullptr) ahrs::hal::stm32f4::g_tim2->on_interrupt();
}
