#include "ahrs/hal/fake/fake_time.hpp"

namespace ahrs::hal::fake {

void FakeClock::advance_us(std::uint64_t dt_us, const std::function<void()>& after_tick) {
  const std::uint64_t end = now_ + dt_us;
  while (timer_ != nullptr && timer_->handler_ != nullptr) {
    const std::uint64_t t = timer_->next_tick_us();
    if (t > end) break;
    now_ = t;
    ++timer_->k_;
    ++timer_->fired_;
    timer_->handler_->on_tick();
    if (after_tick) after_tick();
  }
  now_ = end;
}

void FakeClock::stall_us(std::uint64_t dt_us) {
  const std::uint64_t end = now_ + dt_us;
  std::uint64_t due = 0;
  while (timer_ != nullptr && timer_->handler_ != nullptr && timer_->next_tick_us() <= end) {
    ++timer_->k_;
    ++due;
  }
  now_ = end;
  if (due == 0) return;
  timer_->lost_ += due - 1;
  ++timer_->fired_;
  timer_->handler_->on_tick();
}

Status FakeTimer::DoStart(std::uint32_t rate_hz, TickHandler& handler) {
  if (max_rate_ != 0 && rate_hz > max_rate_) return StatusCode::kInvalidArgument;
  rate_hz_ = rate_hz;
  handler_ = &handler;
  start_us_ = clock_.now_us();
  k_ = 0;
  return Status::Ok();
}

std::uint64_t FakeTimer::next_tick_us() const {
  const std::uint64_t k = k_ + 1;
  return start_us_ + (k * 1'000'000ULL + rate_hz_ - 1) / rate_hz_;
}

Status FakeWatchdog::DoStart(std::uint32_t timeout_ms) {
  started_ = true;
  timeout_ms_ = timeout_ms;
  last_us_ = clock_.now_us();
  return Status::Ok();
}

void FakeWatchdog::check_now() {
  if (started_ && clock_.now_us() - last_us_ > std::uint64_t{timeout_ms_} * 1000) expired_ = true;
}

void FakeWatchdog::DoKick() {
  check_now();
  last_us_ = clock_.now_us();
  kicks_.push_back(last_us_);
}

}  // namespace ahrs::hal::fake
