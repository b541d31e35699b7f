// Paces the loop: sleeps to absolute deadlines next += period (clock_nanosleep, CLOCK_MONOTONIC,
// TIMER_ABSTIME). A late wake-up is an overrun: counted, and the schedule skips to the next
// future deadline rather than bursting to catch up. Measures jitter (wake - deadline).
// Real-time safe: no allocation, lock or exception.
#pragma once

#include <cstdint>

namespace exc::daemon {

std::int64_t monotonic_ns() noexcept;

struct PacerStats {
  std::int64_t cycles = 0;
  std::int64_t overruns = 0;        ///< deadlines missed in all
  int consecutive_overruns = 0;     ///< deadlines missed in a row, up to the last wait
  std::int64_t last_jitter_ns = 0;  ///< wake-up minus deadline of the last wait
  std::int64_t max_jitter_ns = 0;
};

/// Sleeps until an absolute CLOCK_MONOTONIC time (clock_nanosleep, TIMER_ABSTIME, EINTR retried).
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

class Pacer {
 public:
  using NowFn = std::int64_t (*)() noexcept;
  using SleepUntilFn = void (*)(std::int64_t deadline_ns) noexcept;

  /// now / sleep_until are injectable so tests can run the schedule on a fake clock.
  explicit Pacer(std::int64_t period_ns, NowFn now = monotonic_ns,
                 SleepUntilFn sleep_until = sleep_until_ns) noexcept
      : period_ns_(period_ns), now_(now), sleep_until_(sleep_until) {}
  /// Starts the schedule at `now_ns` (the first deadline is now + period).
  void start(std::int64_t now_ns) noexcept;
  /// Sleeps until the next deadline; returns the number of deadlines missed before it (0 normally).
  int wait() noexcept;
  /// For lock-step runs and tests: accounts a cycle whose deadline was met by simulated time.
  void tick_lockstep() noexcept;
  /// For a cycle started by the sensor-group trigger in real time (LoopRunner): `late` when its
  /// compute ran past the fallback deadline (an overrun); `offset_ns` = start of the next cycle
  /// minus one period after this one's (recorded as jitter). Restarts the schedule from now.
  void tick_triggered(bool late, std::int64_t offset_ns) noexcept;
  [[nodiscard]] const PacerStats& stats() const noexcept { return stats_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] std::int64_t deadline_ns() const noexcept { return next_ns_; }

 private:
  std::int64_t period_ns_;
  NowFn now_;
  SleepUntilFn sleep_until_;
  std::int64_t next_ns_ = 0;
  PacerStats stats_;
};

}  // namespace exc::daemon
