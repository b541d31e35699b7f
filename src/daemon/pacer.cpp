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

void Pacer::note_lateness(std::int64_t lateness_ns) noexcept {
  stats_.last_lateness_ns = lateness_ns;
  stats_.max_lateness_ns = std::max(stats_.max_lateness_ns, lateness_ns);
  if (lateness_ns > late_threshold_ns()) ++stats_.late_cycles;
}

int Pacer::wait() noexcept {
  std::int64_t now = now_();
  const std::int64_t due = next_ns_;  // the deadline the next cycle was due at
  int missed = 0;
  if (now > next_ns_) {
    // The cycle's work ran past its deadline: that deadline is gone. Skip to the first one in
    // the future instead of running the missed cycles back to back.
    missed = static_cast<int>((now - next_ns_) / period_ns_) + 1;
    next_ns_ += static_cast<std::int64_t>(missed) * period_ns_;
  }
  sleep_until_(next_ns_);
  now = now_();
  // Late against the deadline it was due at, not the one it skipped to: a 30 ms stall makes the
  // next cycle one late cycle (about 30 ms late), not three missed ones.
  note_lateness(now - due);
  stats_.missed_deadlines += missed;
  ++stats_.cycles;
  next_ns_ += period_ns_;
  return missed;
}

void Pacer::tick_triggered(std::int64_t lateness_ns) noexcept {
  ++stats_.cycles;
  note_lateness(std::max<std::int64_t>(lateness_ns, 0));
  next_ns_ = now_() + period_ns_;  // a switch back to the timer starts from here
}

void Pacer::tick_lockstep() noexcept {
  ++stats_.cycles;
  stats_.last_lateness_ns = 0;
  next_ns_ += period_ns_;
}

}  // namespace exc::daemon
