// The sensor-board application (see app.hpp): sample in the tick, transmit in the main loop.
#include "ahrs/fw/app.hpp"

#include <algorithm>
#include <array>

#include "ahrs/can_layout.hpp"
#include "ahrs/gpadc.hpp"

namespace ahrs::fw {
namespace {

constexpr std::uint32_t kQueueMask = App::kSampleQueueDepth - 1;
static_assert((App::kSampleQueueDepth & kQueueMask) == 0, "queue depth is a power of two");

std::span<const std::byte> as_bytes(const char* p, std::size_t n) {
  return {reinterpret_cast<const std::byte*>(p), n};
}

/// Whole seconds of `us`, by shift and subtract: no 64-bit division (the M4 has none, and the
/// library routine costs 700 bytes of flash for this one use).
std::uint32_t whole_seconds(std::uint64_t us) {
  constexpr std::uint64_t kUsPerS = 1'000'000;
  std::uint64_t rest = 0;
  std::uint32_t s = 0;
  for (int bit = 63; bit >= 0; --bit) {
    rest = (rest << 1) | ((us >> bit) & 1U);
    s <<= 1;  // the quotient fits 32 bits (136 years); its higher bits fall off
    if (rest >= kUsPerS) {
      rest -= kUsPerS;
      s |= 1U;
    }
  }
  return s;
}

}  // namespace

App::App(const AppHal& hal, const AppConfig& config) : hal_(hal), config_(config), adc_(hal.spi) {}

Status App::start() {
  if (config_.sample_rate_hz == 0 || config_.sample_rate_hz > kMaxSampleRateHz) {
    return StatusCode::kInvalidArgument;
  }
  if (config_.can_enabled) {
    if (hal_.can == nullptr) return StatusCode::kInvalidArgument;
    if (!ahrs::CanLayout{config_.can_base_id}.validate().ok()) return StatusCode::kInvalidArgument;
  }
  if (config_.status_period_ms == 0 || config_.watchdog_kick_ms == 0) {
    return StatusCode::kInvalidArgument;
  }

  // A record that is missing or bad leaves state() saying why; raw frames stream regardless.
  (void)cal_.load(hal_.flash);

  // The watchdog must outlast the kick cadence and a few tick periods (kicks need fresh ticks).
  const std::uint32_t period_ms = (1000 + config_.sample_rate_hz - 1) / config_.sample_rate_hz;
  const std::uint32_t timeout_ms =
      std::max({config_.watchdog_timeout_ms, 2 * config_.watchdog_kick_ms, 3 * period_ms});
  if (Status s = hal_.watchdog.start(timeout_ms); !s.ok()) return s;
  hal_.watchdog.kick();
  ++tx_.watchdog_kicks;

  start_us_ = hal_.clock.now_us();
  last_tick_us32_.store(static_cast<std::uint32_t>(start_us_),
                        std::memory_order_relaxed);  // the grid starts here
  last_kick_us_ = start_us_;
  next_status_us_ = start_us_ + std::uint64_t{config_.status_period_ms} * 1000;
  ticks_at_last_kick_ = ticks_.load(std::memory_order_relaxed);
  if (Status s = hal_.timer.start(config_.sample_rate_hz, *this); !s.ok()) return s;
  started_ = true;
  return Status::Ok();
}

void App::on_tick() {
  const std::uint32_t tick = ticks_.load(std::memory_order_relaxed);
  ticks_.store(tick + 1, std::memory_order_relaxed);
  last_tick_us32_.store(static_cast<std::uint32_t>(hal_.clock.now_us()), std::memory_order_relaxed);
  // The last read did not end within a period (a stuck bus or DMA): give it up; its handler
  // call counts it as an SPI fault.
  if (adc_.busy()) adc_.abort();
  reading_counter_ = tick;
  if (!adc_.start_read(*this).ok()) {
    spi_faults_.store(spi_faults_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
}

void App::on_adc_read(const AdcReadReport& report, const RawSample& sample) {
  const std::uint32_t tick = reading_counter_;
  if (!report.status.ok()) {
    // No frame: the host sees a gap in the counter, the status message says why.
    spi_faults_.store(spi_faults_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return;
  }
  if (report.railed_channels != 0) {
    railed_.store(railed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  samples_.store(samples_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  last_sample_ = sample;

  const std::uint32_t head = head_.load(std::memory_order_relaxed);
  const std::uint32_t tail = tail_.load(std::memory_order_acquire);
  if (head - tail >= kSampleQueueDepth) {
    overruns_.store(overruns_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return;
  }
  queue_[head & kQueueMask] = Queued{sample, tick};
  head_.store(head + 1, std::memory_order_release);
}

std::size_t App::poll() {
  std::size_t handled = 0;
  std::uint32_t tail = tail_.load(std::memory_order_relaxed);
  while (tail != head_.load(std::memory_order_acquire)) {
    send_sample(queue_[tail & kQueueMask]);
    ++tail;
    tail_.store(tail, std::memory_order_release);
    ++handled;
  }

  const std::uint64_t now = hal_.clock.now_us();
  if (started_ && now >= next_status_us_) {
    take_status();
    const std::uint64_t period = std::uint64_t{config_.status_period_ms} * 1000;
    next_status_us_ += period;
    if (next_status_us_ <= now) next_status_us_ = now + period;  // fell behind: no burst
  }
  send_pending_status();
  service_receive();
  kick_watchdog(now);
  return handled;
}

void App::kick_watchdog(std::uint64_t now_us) {
  // Kick on the cadence, and only while the sample timer is alive: a stopped timer or a stuck
  // tick lets the watchdog reset the board.
  const std::uint32_t ticks = ticks_.load(std::memory_order_relaxed);
  if (started_ && now_us - last_kick_us_ >= std::uint64_t{config_.watchdog_kick_ms} * 1000 &&
      ticks != ticks_at_last_kick_) {
    hal_.watchdog.kick();
    ++tx_.watchdog_kicks;
    last_kick_us_ = now_us;
    ticks_at_last_kick_ = ticks;
  }
}

void App::service_receive() {
  service_uart_commands();
  service_can_commands();
}

void App::send_sample(const Queued& q) {
  send_uart_sample(q);
  send_can_sample(q);
}

void App::send_uart_sample(const Queued& q) {
  if (hal_.uart == nullptr || config_.uart_form == UartForm::kOff || !config_.uart_output) return;
  char buf[ahrs::kMaxFrameLength];
  const ahrs::FrameForm form =
      config_.uart_form == UartForm::kPaper ? ahrs::FrameForm::kPaper : ahrs::FrameForm::kChecked;
  const std::size_t n =
      ahrs::encode_frame(q.sample, form, static_cast<std::uint16_t>(q.counter & 0xFFFFU), buf);
  if (n == 0) return;
  if (hal_.uart->write_space() < n) {
    ++tx_.uart_frames_dropped;
    return;
  }
  const Result<std::size_t> w = hal_.uart->write(as_bytes(buf, n));
  if (!w.ok()) {
    ++tx_.uart_write_errors;
    ++tx_.uart_frames_dropped;
  } else if (*w != n) {
    ++tx_.uart_frames_dropped;  // the backend promised space it did not have: frame torn
  } else {
    ++tx_.uart_frames_sent;
  }
}

bool App::can_sending() const {
  // Listen-only (clock fall-back): off the bus by design, nothing is sent and nothing dropped.
  return hal_.can != nullptr && config_.can_enabled && config_.can_output &&
         hal_.can->state() != hal::CanBusState::kListenOnly;
}

void App::send_can_sample(const Queued& q) {
  if (!can_sending()) return;
  const ahrs::CanLayout layout{config_.can_base_id};
  const auto frames =
      ahrs::pack_sample(layout, q.sample, static_cast<std::uint16_t>(q.counter & 0xFFFFU));
  if (hal_.can->tx_space() < frames.size()) {
    ++tx_.can_sets_dropped;
    return;
  }
  for (const ahrs::CanFrame& f : frames) {
    if (!hal_.can->send(hal::to_hal(f)).ok()) {
      ++tx_.can_sets_dropped;  // the receiver drops the incomplete set by its counter
      return;
    }
    ++tx_.can_frames_sent;
  }
}

ahrs::CanState App::can_state() const {
  if (hal_.can == nullptr || !config_.can_enabled) return ahrs::CanState::kOff;
  switch (hal_.can->state()) {
    case hal::CanBusState::kErrorActive:
      return ahrs::CanState::kErrorActive;
    case hal::CanBusState::kErrorPassive:
      return ahrs::CanState::kErrorPassive;
    case hal::CanBusState::kBusOff:
      return ahrs::CanState::kBusOff;
    case hal::CanBusState::kListenOnly:
      return ahrs::CanState::kListenOnly;
  }
  return ahrs::CanState::kOff;
}

ahrs::BoardStatus App::board_status() const {
  const AppCounters c = counters();
  ahrs::BoardStatus s;
  s.uptime_s = whole_seconds(hal_.clock.now_us() - start_us_);
  s.samples = c.samples;
  s.uart_frames_dropped = c.uart_frames_dropped;
  s.spi_faults = c.spi_faults;
  s.firmware_version = ahrs::make_firmware_version(kFirmwareVersionMajor, kFirmwareVersionMinor);
  s.watchdog_resets = config_.watchdog_resets;
  s.sample_rate_hz = static_cast<std::uint16_t>(config_.sample_rate_hz);
  s.calibration_state = cal_.state();
  s.clock_fallback = hal_.clock.source() == hal::ClockSource::kInternalFallback;
  s.sample_gap = gap_pending_;
  s.can_state = can_state();
  s.can_sets_dropped = c.can_sets_dropped;
  if (hal_.can != nullptr && config_.can_enabled) {
    const hal::CanCounters cc = hal_.can->counters();  // the wire fields wrap at their width
    s.can_tx_aborted = static_cast<std::uint16_t>(cc.tx_aborted);
    s.can_bus_off = static_cast<std::uint8_t>(cc.bus_off_events);
    s.can_rx_overruns = static_cast<std::uint8_t>(cc.rx_overruns);
  }
  s.uart_rx_bytes = c.uart_rx_bytes;
  s.uart_rx_overruns = hal_.uart_rx != nullptr ? hal_.uart_rx->bytes_lost() : 0;
  return s;
}

void App::take_status() {
  // A status still waiting for room is replaced: it counts as dropped on its link.
  if (uart_status_pending_) ++tx_.status_dropped;
  if (can_status_pending_) ++tx_.status_dropped;
  status_ = board_status();
  uart_status_pending_ = hal_.uart != nullptr && config_.uart_status && config_.uart_output;
  can_status_pending_ = can_sending();
}

void App::send_pending_status() {
  bool carried = false;  // a status carrying sample_gap went out on a link
  if (uart_status_pending_ && send_uart_status()) {
    uart_status_pending_ = false;
    carried = true;
  }
  if (can_status_pending_ && send_can_status()) {
    can_status_pending_ = false;
    carried = true;
  }
  if (carried && status_.sample_gap) gap_pending_ = false;
}

bool App::send_uart_status() {
  char buf[ahrs::kMaxStatusLength];
  const std::size_t n = ahrs::encode_status(status_, buf);
  if (n == 0 || hal_.uart->write_space() < n) return false;  // retried on the next poll
  const Result<std::size_t> w = hal_.uart->write(as_bytes(buf, n));
  if (w.ok() && *w == n) {
    ++tx_.status_sent;
  } else {
    ++tx_.status_dropped;  // refused or torn: not retried
    if (!w.ok()) ++tx_.uart_write_errors;
  }
  return true;
}

bool App::send_can_status() {
  const auto frames = ahrs::pack_status(ahrs::CanLayout{config_.can_base_id}, status_);
  if (hal_.can->tx_space() < frames.size()) return false;  // retried on the next poll
  for (const ahrs::CanFrame& f : frames) {
    if (!hal_.can->send(hal::to_hal(f)).ok()) {
      ++tx_.status_dropped;  // refused part-way: the host sees an incomplete status
      return true;
    }
    ++tx_.can_frames_sent;
  }
  ++tx_.status_sent;
  return true;
}

Status App::store_calibration(const ahrs::Calibration& calibration) {
  if (Status s = calibration.validate(); !s.ok()) return s;
  std::array<std::byte, ahrs::kRecordSize> buf{};
  const Result<std::size_t> n = ahrs::serialize(calibration, buf);
  if (!n.ok()) return n.status();
  return store_record_bytes(std::span<const std::byte>(buf.data(), *n));
}

Status App::store_record_bytes(std::span<const std::byte> record) {
  // Checked before the timer stops: a bad record erases nothing and costs no samples.
  if (const Result<ahrs::Calibration> r = ahrs::deserialize(record); !r.ok()) return r.status();
  // The erase stalls the chip (every interrupt waits): stop the ticks rather than lose them
  // unseen, then skip the ones that did not happen.
  const bool sampling = started_;
  if (sampling) hal_.timer.stop();
  const Status stored = cal_.store_bytes(hal_.flash, record);
  if (sampling) {
    skip_ticks();
    if (Status s = hal_.timer.start(config_.sample_rate_hz, *this); !s.ok()) return s;
  }
  return stored;
}

void App::skip_ticks() {
  // The timer restarts now, its first tick one period from now. The ticks of the old grid
  // between the last one taken and that one did not happen: skip their numbers, so that every
  // counter stays at its time (to within one period) on the board's clock.
  const std::uint32_t period_us = 1'000'000 / config_.sample_rate_hz;
  const std::uint32_t since_last_us = static_cast<std::uint32_t>(hal_.clock.now_us()) -
                                      last_tick_us32_.load(std::memory_order_relaxed);
  // The stall is below a second: no overflow.
  const std::uint32_t slots = (since_last_us + period_us + period_us / 2) / period_us;
  if (slots <= 1) return;
  const auto skipped = static_cast<std::uint32_t>(slots - 1);
  ticks_.store(ticks_.load(std::memory_order_relaxed) + skipped, std::memory_order_relaxed);
  tx_.samples_skipped += skipped;
  gap_pending_ = true;
}

AppCounters App::counters() const {
  AppCounters c = tx_;
  c.ticks = ticks_.load(std::memory_order_relaxed);
  c.samples = samples_.load(std::memory_order_relaxed);
  c.sample_overruns = overruns_.load(std::memory_order_relaxed);
  c.spi_faults = spi_faults_.load(std::memory_order_relaxed);
  c.railed_samples = railed_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace ahrs::fw
