// The bench's long joint-teleop run (exp_sim_speed's run B, exp_soak): the daemon's ControlLoop in
// lock-step with the plant, joint teleop streaming a sinusoid on each axis every cycle as an
// operator would, and, when the supervisor latches a fault, the operator's re-enable (deadman
// released 3 cycles, pressed with an enable request, held) so the run keeps the arm moving. The
// faults are counted with their reasons: nothing is injected, so each is a false trip.
// Bench code (allocates, not real-time); the time of rig.cycle_only() alone is handed to on_cycle.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "commission.hpp"

namespace exc::bench {

struct TeleopSines {
  std::array<double, 3> amplitude{};  ///< normalised joint speed demand, boom, stick, bucket
  std::array<double, 3> period_s{};   ///< of each sinusoid [s]
};

struct TeleopRunResult {
  int faults = 0;                      ///< faults latched (each re-enabled)
  std::map<std::string, int> reasons;  ///< "SensorStale (bucket)" -> how many
  std::int64_t moving_cycles = 0;      ///< cycles in which the daemon did not command neutral
  double wall_s = 0.0;                 ///< wall time of the whole run [s]
};

/// Runs `cycles` control periods of `period_s` on an engaged rig (LockstepRig::engage()).
/// on_cycle(i, seconds) gets each cycle's compute time: CLOCK_MONOTONIC around rig.cycle_only().
TeleopRunResult run_teleop_sines(LockstepRig& rig, std::int64_t cycles, double period_s,
                                 const TeleopSines& sines,
                                 const std::function<void(std::int64_t, double)>& on_cycle);

/// "SensorStale (bucket) x2; Deadman x1" (the reasons, in order).
[[nodiscard]] std::string fault_list(const std::map<std::string, int>& reasons);

}  // namespace exc::bench
