// Paces the loop: sleeps to absolute deadlines next += period (clock_nanosleep, CLOCK_MONOTONIC,
// TIMER_ABSTIME). A cycle's lateness is its start minus the deadline it was due at; a wake-up
// past a deadline skips to the next future deadline rather than bursting to catch up, and the
// cycle that follows is late by the time since the first deadline it missed. A cycle later than
// a fifth of a period is counted as a late cycle. Lateness is measured and counted, never a fault
// by itself: what endangers the machine is judged by the loop (the PLC's command deadline, the
// sensors' age; docs/SAFETY.md).
// Real-time safe: no allocation, lock or exception.
#pragma once

#include <cstdint>

namespace exc::daemon {

std::int64_t monotonic_ns() noexcept;

struct PacerStats {
  std::int64_t cycles = 0;
  std::int64_t late_cycles = 0;       ///< cycles that started more than late_threshold_ns() late
  std::int64_t missed_deadlines = 0;  ///< deadlines the schedule skipped in all
  std::int64_t last_lateness_ns = 0;  ///< lateness of the cycle about to run (wake-up minus deadline)
  std::int64_t max_lateness_ns = 0;
  /// Tests only (LoopRunner::force_stall): time the loop is told it stood still before the next
  /// cycle, added to the time since its previous command frame [ns]. 0 in every real run.
  std::int64_t stall_ns = 0;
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
  /// For a cycle started by the sensor-group trigger in real time (LoopRunner): `lateness_ns` =
  /// start of the next cycle minus its fallback deadline (<= 0 when the group or the timer started
  /// it on time). Restarts the schedule from now.
  void tick_triggered(std::int64_t lateness_ns) noexcept;
  [[nodiscard]] const PacerStats& stats() const noexcept { return stats_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] std::int64_t deadline_ns() const noexcept { return next_ns_; }
  /// A cycle starting later than this after its deadline is a late cycle: a fifth of a period.
  [[nodiscard]] std::int64_t late_threshold_ns() const noexcept { return period_ns_ / 5; }

 private:
  void note_lateness(std::int64_t lateness_ns) noexcept;

  std::int64_t period_ns_;
  NowFn now_;
  SleepUntilFn sleep_until_;
  std::int64_t next_ns_ = 0;
  PacerStats stats_;
};

}  // namespace exc::daemon
