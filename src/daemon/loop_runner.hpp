// The one owner of the control period. LoopRunner runs a ControlLoop in a TimeSource (the bus's
// own simulated time, or CLOCK_MONOTONIC on the machine), one cycle per period of the machine
// file (plc.command_period_s), and hands that period (dt) to everything it steps:
//   cycle()          loop.cycle(time.now_ns(), pacer stats)
//   finish_period()  time.advance(what is left of the period), then, paced in real time, sleep to
//                    the period's absolute deadline (Pacer); in lock-step, count the cycle as on
//                    time and go on at once.
// What starts a cycle (Trigger):
//   kTimer        the free-running schedule: one cycle per period (the default).
//   kSensorGroup  the arrival of the inclinometer group: the next cycle starts as soon as every
//                 sensor has delivered a sample since the last cycle (ControlLoop::
//                 poll_sensor_group, polled every 1 ms of simulated time in lock-step, every
//                 250 us on CLOCK_MONOTONIC in real time), but not before half a period and at the
//                 latest one period plus a grace of a fifth of a period after the last start: the
//                 timer is the fallback deadline, so a lost sensor never stops the loop (the
//                 supervisor judges the staleness). With sensors at the loop's rate the cycles
//                 lock to the group's phase and the command frame leaves on the freshest samples.
//                 In real time, a cycle that starts past that deadline is late by the excess.
// excavatord (--lockstep or not) and the lock-step rig (exc/rig/lockstep_rig.hpp: the closed-loop
// tests, exc-bench) all step the loop through it; none of them knows a period of its own.
//
// Real-time contract: everything but the constructor neither allocates, locks nor throws.
#pragma once

#include <cstdint>

#include "control_loop.hpp"
#include "exc/can/can_bus.hpp"
#include "exc/core/machine_config.hpp"
#include "pacer.hpp"

namespace exc::daemon {

enum class Pacing : std::uint8_t {
  kRealTime,  ///< sleep to each period's deadline (CLOCK_MONOTONIC), lateness measured
  kLockstep,  ///< next cycle as soon as this one is done: simulated time, tests, benchmarks
};

enum class Trigger : std::uint8_t {
  kTimer,        ///< one cycle per period on the free-running schedule
  kSensorGroup,  ///< on the inclinometer group's arrival, the timer as the fallback deadline
};

/// The control period of a machine file [ns] (plc.command_period_s, validated <= 25 ms).
[[nodiscard]] std::int64_t control_period_ns(const core::MachineConfig& machine) noexcept;

class LoopRunner {
 public:
  /// `time` is the bus's own_time() if it has one, else can::monotonic_time().
  LoopRunner(ControlLoop& loop, std::int64_t period_ns, can::TimeSource& time, Pacing pacing) noexcept;

  /// Starts the pacer's schedule at time.now_ns() (done by the constructor; again after a pause).
  void start() noexcept;
  /// One control cycle at time.now_ns().
  void cycle() noexcept;
  /// Advances time by dt_ns within the current period (sub-steps between cycles; benchmarks).
  /// Clipped to the end of the period; the sub-step that reaches it ends the period
  /// (finish_period()). The part advanced so far is not advanced again by finish_period().
  void advance_within(std::int64_t dt_ns) noexcept;
  /// Lets the rest of the period pass (see the file comment).
  void finish_period() noexcept;
  /// cycle() then finish_period().
  void step() noexcept {
    cycle();
    finish_period();
  }
  /// n steps.
  void run(std::int64_t n) noexcept {
    for (std::int64_t i = 0; i < n; ++i) step();
  }
  /// The steps that make `seconds` of control, rounded to whole periods.
  void run_s(double seconds) noexcept { run(cycles_in(seconds)); }
  /// Whole periods in `seconds` (rounded to the nearest).
  [[nodiscard]] std::int64_t cycles_in(double seconds) const noexcept;

  /// What starts the next cycle (see the file comment). Real-time safe.
  void set_trigger(Trigger t) noexcept { trigger_ = t; }
  [[nodiscard]] Trigger trigger() const noexcept { return trigger_; }

  /// Makes the next cycle see its previous command frame `stall_ns` older than it is, as if the
  /// loop had stood still that long: the PLC command-deadline rule, in tests and benchmarks of a
  /// lock-step run (which never stalls). One cycle only.
  void force_stall(std::int64_t stall_ns) noexcept { forced_stall_ns_ = stall_ns; }

  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] double period_s() const noexcept { return static_cast<double>(period_ns_) * 1e-9; }
  [[nodiscard]] std::int64_t now_ns() const noexcept { return time_.now_ns(); }
  /// Cycles run since construction.
  [[nodiscard]] std::int64_t cycles() const noexcept { return cycles_; }
  [[nodiscard]] const PacerStats& pacer() const noexcept { return pacer_.stats(); }
  [[nodiscard]] Pacing pacing() const noexcept { return pacing_; }

 private:
  ControlLoop& loop_;
  std::int64_t period_ns_;
  can::TimeSource& time_;
  Pacing pacing_;
  Pacer pacer_;
  void finish_triggered() noexcept;

  Trigger trigger_ = Trigger::kTimer;
  std::int64_t cycle_start_ns_ = 0;  // CLOCK_MONOTONIC at the last cycle's start (real time)
  std::int64_t advanced_ns_ = 0;     // advanced within the current period so far
  std::int64_t cycles_ = 0;
  std::int64_t forced_stall_ns_ = 0;
};

}  // namespace exc::daemon
