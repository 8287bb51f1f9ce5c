#include "ahrs/hal/posix/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace ahrs::hal::posix {

std::int64_t monotonic_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

std::int64_t monotonic_now_ms() { return monotonic_now_us() / 1000; }

std::uint64_t MonotonicClock::DoNowUs() const {
  return static_cast<std::uint64_t>(monotonic_now_us());
}

bool MonotonicClock::sleep_until_us(std::uint64_t deadline_us) const {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_us / 1'000'000ULL);
  ts.tv_nsec = static_cast<long>((deadline_us % 1'000'000ULL) * 1000ULL);
  const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  return rc == 0;  // EINTR: a signal arrived
}

}  // namespace ahrs::hal::posix
