#include "pacer.hpp"

#include <ctime>

#include <algorithm>
#include <cerrno>

namespace exc::daemon {

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void Pacer::start(std::int64_t now_ns) noexcept {
  next_ns_ = now_ns + period_ns_;
  stats_ = PacerStats{};
}

int Pacer::wait() noexcept {
  std::int64_t now = now_();
  int missed = 0;
  if (now > next_ns_) {
    // The cycle's work ran past its deadline: that deadline is gone. Skip to the first one in
    // the future instead of running the missed cycles back to back.
    missed = static_cast<int>((now - next_ns_) / period_ns_) + 1;
    next_ns_ += static_cast<std::int64_t>(missed) * period_ns_;
  }
  sleep_until_(next_ns_);
  now = now_();
  stats_.last_jitter_ns = now - next_ns_;
  stats_.max_jitter_ns = std::max(stats_.max_jitter_ns, stats_.last_jitter_ns);
  stats_.overruns += missed;
  stats_.consecutive_overruns = missed > 0 ? stats_.consecutive_overruns + missed : 0;
  ++stats_.cycles;
  next_ns_ += period_ns_;
  return missed;
}

void Pacer::tick_triggered(bool late, std::int64_t offset_ns) noexcept {
  ++stats_.cycles;
  stats_.overruns += late ? 1 : 0;
  stats_.consecutive_overruns = late ? stats_.consecutive_overruns + 1 : 0;
  stats_.last_jitter_ns = offset_ns;
  stats_.max_jitter_ns = std::max(stats_.max_jitter_ns, offset_ns);
  next_ns_ = now_() + period_ns_;  // a switch back to the timer starts from here
}

void Pacer::tick_lockstep() noexcept {
  ++stats_.cycles;
  stats_.consecutive_overruns = 0;
  stats_.last_jitter_ns = 0;
  next_ns_ += period_ns_;
}

}  // namespace exc::daemon
