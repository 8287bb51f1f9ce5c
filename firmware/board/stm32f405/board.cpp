// Bring-up of the STM32F405 board and its boot banner (see board.hpp).
#include "board.hpp"

#include <array>
#include <span>

#include "ahrs/can_layout.hpp"
#include "fault_record.hpp"

namespace ahrs::board {

[[gnu::section(".noinit")]] PersistentCounters g_persistent;

namespace {

const char* to_string(hw::SysclkSource s) {
  switch (s) {
    case hw::SysclkSource::kHsePll:
      return "hse-pll";
    case hw::SysclkSource::kHsiPll:
      return "hsi-pll";
    case hw::SysclkSource::kHsi:
      return "hsi";
  }
  return "?";
}

const char* to_string(hw::ClockFault f) {
  switch (f) {
    case hw::ClockFault::kNone:
      return "none";
    case hw::ClockFault::kHseNotReady:
      return "hse-not-ready";
    case hw::ClockFault::kPllNotReady:
      return "pll-not-ready";
    case hw::ClockFault::kFlashLatency:
      return "flash-latency";
    case hw::ClockFault::kSwitchTimeout:
      return "switch-timeout";
    case hw::ClockFault::kCrystalFailedLive:
      return "crystal-failed-live";
  }
  return "?";
}

const char* reset_name(hw::ResetCause c) {
  if (c.watchdog()) return "iwdg";
  if (c.software()) return "software";
  if (c.brown_out() && c.power_on()) return "power-on";
  if (c.brown_out()) return "brown-out";
  if (c.pin()) return "pin";
  return "other";
}

/// Counters kept in .noinit across resets; garbage after power-up, so validated.
void update_persistent(hw::ResetCause cause) {
  PersistentCounters& p = g_persistent;
  const bool valid = p.magic == PersistentCounters::kMagic &&
                     p.check == static_cast<std::uint16_t>(~p.watchdog_resets);
  if (!valid || cause.power_on()) {
    p = PersistentCounters{PersistentCounters::kMagic, 0, 0, 0xFFFF};
    g_fault_record.magic = 0;
  }
  ++p.boots;
  if (cause.watchdog() && p.watchdog_resets != 0xFFFF) ++p.watchdog_resets;
  p.check = static_cast<std::uint16_t>(~p.watchdog_resets);
}

}  // namespace

Board::Board(const BoardSettings& settings)
    : settings_(settings),
      spi_(hw::Spi1Config{}),
      timer_(clock_),
      watchdog_(hw::ResetCause{}),
      flash_(hw::FlashSector::calibration_sector()) {}

void Board::send(fw::TextSeverity severity) {
  std::array<char, fw::kMaxTextSentenceLength> out{};
  const std::size_t n = fw::encode_text_sentence(severity, line_.text(), out);
  if (uart_ok_ && n != 0) (void)uart_.write(std::as_bytes(std::span<const char>(out.data(), n)));
  line_.clear();
}

void Board::initialize() {
  cause_ = hw::capture_reset_cause();
  update_persistent(cause_);
  watchdog_ = hw::Iwdg(cause_);

  clocks_ = hw::configure_clocks(settings_.clock);
  clock_.start(clocks_);
  // A baud rate the clock cannot divide within 2 % (921600 from plain 16 MHz HSI: 2.1 %) steps
  // down, halving, rather than leaving the board silent; the banner says so.
  for (baud_ = settings_.baud; baud_ >= 9600; baud_ /= 2) {
    uart_ok_ = uart_.init(clocks_, baud_, &clock_).ok();
    if (uart_ok_) break;
  }
  report_reset_and_clock();
  if (uart_ok_ && baud_ != settings_.baud) {
    line_.str("uart=").num(baud_).str(" fallback=1 wanted=").num(settings_.baud);
    send(fw::TextSeverity::kWarning);
  }
  report_fault_record();

  spi_ok_ = spi_.init(clocks_).ok();
  // On the internal oscillator the bit timing cannot hold CAN's tolerance: listen only
  // (docs/firmware.md, "Clock fall-back").
  const hw::CanConfig can{.bitrate = 1'000'000,
                          .listen_only = clocks_.fallback(),
                          .accept_id = static_cast<std::uint16_t>(
                              ahrs::CanLayout{fw::AppConfig{}.can_base_id}.command_request_id())};
  can_ok_ = settings_.can && can_.init(clocks_, can, &clock_).ok();
}

void Board::report_reset_and_clock() {
  line_.str("ahrs-fw ")
      .num(fw::kFirmwareVersionMajor)
      .str(".")
      .num(fw::kFirmwareVersionMinor)
      .str(" stm32f405 reset=")
      .str(reset_name(cause_));
  send(fw::TextSeverity::kNotice);
  line_.str("clock=")
      .str(to_string(clocks_.source))
      .str(" fallback=")
      .num(clocks_.fallback() ? 1 : 0)
      .str(" sysclk=")
      .num(clocks_.sysclk_hz)
      .str(" fault=")
      .str(to_string(clocks_.fault));
  send(clocks_.fallback() ? fw::TextSeverity::kWarning : fw::TextSeverity::kNotice);
}

void Board::report_fault_record() {
  if (g_fault_record.magic != FaultRecord::kMagic) return;
  line_.str("last-fault ipsr=")
      .num(g_fault_record.ipsr)
      .str(" pc=")
      .hex(g_fault_record.pc)
      .str(" lr=")
      .hex(g_fault_record.lr);
  send(fw::TextSeverity::kError);
  line_.str("last-fault cfsr=")
      .hex(g_fault_record.cfsr)
      .str(" hfsr=")
      .hex(g_fault_record.hfsr)
      .str(" count=")
      .num(g_fault_record.count);
  send(fw::TextSeverity::kError);
  line_.str("last-fault sp=")
      .hex(g_fault_record.sp)
      .str(" addr=")
      .hex(g_fault_record.address)
      .str(g_fault_record.stack_overflow != 0 ? " stack=overflow" : " stack=ok");
  send(fw::TextSeverity::kError);
  g_fault_record.magic = 0;
}

void Board::reboot() {
  (void)uart_.drain(10'000'000);
  system_reset();
}

fw::AppHal Board::app_hal() {
  return fw::AppHal{.spi = adc_bus_ != nullptr ? *adc_bus_ : spi_,
                    .clock = clock_,
                    .timer = timer_,
                    .watchdog = watchdog_,
                    .flash = flash_,
                    .uart = uart_ok_ ? &uart_ : nullptr,
                    .can = can_ok_ ? &can_ : nullptr,
                    .uart_rx = uart_ok_ ? &uart_ : nullptr};
}

fw::AppConfig Board::app_config() const {
  fw::AppConfig config;
  config.sample_rate_hz = settings_.sample_rate_hz;
  config.uart_form = settings_.uart_form;
  config.can_enabled = can_ok_;
  config.watchdog_resets = g_persistent.watchdog_resets;
#ifdef AHRS_FW_BUILD_ID
  config.build_id = AHRS_FW_BUILD_ID;
#endif
  // The 96-bit unique device ID, three words from 0x1FFF7A10 (RM0090 39.1), set at manufacture.
  // Probed: QEMU's netduinoplus2 maps nothing there (a bus fault), and INFO then reports zeros.
  constexpr std::uintptr_t kUidBase = 0x1FFF'7A10U;
  for (std::size_t i = 0; i < config.uid.size(); ++i) {
    if (!probe_read(kUidBase + 4U * i, config.uid[i])) {
      config.uid = {};
      break;
    }
  }
  return config;
}

const char* Board::can_text() const {
  if (!can_ok_) return "off";
  return clocks_.fallback() ? "listen-only" : "1mbit";
}

void Board::report_start(const fw::App& app, Status started) {
  const bool systick = timer_.on_systick_fallback();
  line_.str("tick=")
      .str(systick ? "systick fallback=tim2-not-counting" : "tim2")
      .str(" rate=")
      .num(settings_.sample_rate_hz);
  send(systick ? fw::TextSeverity::kWarning : fw::TextSeverity::kNotice);
  // The longest, "spi_hz=1312500 spi=polled can=listen-only uart=921600 tx=irq", is 60
  // characters, within kMaxText (61).
  line_.str("spi_hz=")
      .num(spi_ok_ ? spi_.clock_hz() : 0)
      .str(spi_.dma() ? " spi=dma" : " spi=polled")
      .str(" can=")
      .str(can_text())
      .str(" uart=")
      .num(baud_)
      .str(uart_.tx_dma() ? " tx=dma" : " tx=irq");
  send(can_ok_ && clocks_.fallback() ? fw::TextSeverity::kWarning : fw::TextSeverity::kNotice);
  line_.str("cal=").str(ahrs::to_string(app.calibration_state())).str(" start=").str(started.str());
  send(started.ok() ? fw::TextSeverity::kNotice : fw::TextSeverity::kError);
  tick_fallback_reported_ = systick;
  if (!started.ok()) {
    // Nothing to run: start over once the banner is out (the watchdog may not be running).
    (void)uart_.drain(10'000'000);
    system_reset();
  }
}

void Board::idle() {
  if (!tick_fallback_reported_ && timer_.on_systick_fallback()) {
    // TIM2 counted at start but its interrupts did not come at the configured rate.
    line_.str("tick=systick fallback=tim2-rate tim2_ticks=")
        .num(timer_.bad_window_ticks())
        .str(" expected=")
        .num(timer_.window_expected_ticks());
    send(fw::TextSeverity::kWarning);
    tick_fallback_reported_ = true;
  }
  asm volatile("wfi");  // the next SysTick, TIM2 or USART interrupt wakes us
}

}  // namespace ahrs::board
