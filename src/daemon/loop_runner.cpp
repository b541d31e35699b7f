#include "loop_runner.hpp"

#include <algorithm>
#include <cmath>

namespace exc::daemon {

std::int64_t control_period_ns(const core::MachineConfig& machine) noexcept {
  return std::llround(machine.plc.command_period_s * 1e9);
}

LoopRunner::LoopRunner(ControlLoop& loop, std::int64_t period_ns, can::TimeSource& time,
                       Pacing pacing) noexcept
    : loop_(loop),
      period_ns_(std::max<std::int64_t>(period_ns, 1)),
      time_(time),
      pacing_(pacing),
      pacer_(period_ns_) {
  start();
}

void LoopRunner::start() noexcept {
  // The pacer's deadlines are CLOCK_MONOTONIC whatever `time` is: a simulation paced in real time
  // sleeps on the wall clock while its own time advances by the period.
  pacer_.start(monotonic_ns());
}

void LoopRunner::cycle() noexcept {
  cycle_start_ns_ = monotonic_ns();
  PacerStats stats = pacer_.stats();
  stats.stall_ns = forced_stall_ns_;
  forced_stall_ns_ = 0;
  loop_.cycle(time_.now_ns(), stats);
  ++cycles_;
}

void LoopRunner::advance_within(std::int64_t dt_ns) noexcept {
  const std::int64_t dt = std::min(dt_ns, period_ns_ - advanced_ns_);
  if (dt <= 0) return;
  time_.advance(dt);
  advanced_ns_ += dt;
  if (advanced_ns_ == period_ns_) finish_period();  // the last sub-step ends the period
}

void LoopRunner::finish_period() noexcept {
  if (trigger_ == Trigger::kSensorGroup) {
    finish_triggered();
    return;
  }
  if (advanced_ns_ < period_ns_) time_.advance(period_ns_ - advanced_ns_);
  advanced_ns_ = 0;
  if (pacing_ == Pacing::kRealTime) {
    pacer_.wait();
  } else {
    pacer_.tick_lockstep();
  }
}

void LoopRunner::finish_triggered() noexcept {
  // Not before half a period (a group completing right after a cycle is the next one's), at the
  // latest a period and a fifth after the last start (the timer, with room for the group's jitter).
  const std::int64_t min_gap = period_ns_ / 2;
  const std::int64_t latest = period_ns_ + period_ns_ / 5;
  if (pacing_ == Pacing::kLockstep) {
    constexpr std::int64_t kPollNs = 1'000'000;  // the plant's step: frames arrive on it
    std::int64_t t = advanced_ns_;
    while (t < latest) {
      const std::int64_t dt = std::min(kPollNs, latest - t);
      time_.advance(dt);
      t += dt;
      if (t >= min_gap && loop_.poll_sensor_group()) break;
    }
    advanced_ns_ = 0;
    pacer_.tick_lockstep();
    return;
  }
  constexpr std::int64_t kPollNs = 250'000;
  const std::int64_t start = cycle_start_ns_;
  for (;;) {
    const std::int64_t now = monotonic_ns();
    if (now - start >= latest) break;
    if (now - start >= min_gap && loop_.poll_sensor_group()) break;
    sleep_until_ns(std::min(now + kPollNs, start + latest));
  }
  advanced_ns_ = 0;
  pacer_.tick_triggered(monotonic_ns() - start - latest);  // > 0: past the fallback deadline
}

std::int64_t LoopRunner::cycles_in(double seconds) const noexcept {
  return std::llround(seconds * 1e9 / static_cast<double>(period_ns_));
}

}  // namespace exc::daemon
