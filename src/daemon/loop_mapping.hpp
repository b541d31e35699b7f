// The loop's translations between the wire (CAN PLC status, LCM teleop and task messages) and
// exc_control's plain structs, and the controllers' settings from the machine file. Kept out of
// control_loop.cpp so that the loop reads as the cycle of docs/ARCHITECTURE.md and the wire
// constants live in one place (control_loop.cpp and task_runner.cpp use none of them).
//
// Real time: the to_* functions are constexpr-simple, noexcept and allocation-free (called every
// cycle); mode_manager_settings() runs at start-up only and may throw.
#pragma once

#include <cstdint>

#include "exc/can/j1939.hpp"
#include "exc/control/mode_manager.hpp"
#include "exc/control/supervisor.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/planning/tasks.hpp"
#include "task_runner.hpp"

namespace exc::daemon {

/// PLC state byte (CAN) -> the supervisor's view of it.
[[nodiscard]] control::PlcState to_control(can::PlcState s) noexcept;

/// teleop_cmd_t's mode -> the supervisor's teleop mode.
[[nodiscard]] control::Mode to_control(lcm::TeleopMode m) noexcept;

/// arm_state_t.mode: the supervisor's mode, or MODE_FAULT while a fault is latched.
[[nodiscard]] std::int8_t to_wire_mode(const control::SupervisorOutput& sup) noexcept;
/// The task state machine's state -> task_status_t's STATE_* byte.
[[nodiscard]] std::int8_t to_wire(TaskState s) noexcept;
/// The command a task status answers -> task_status_t.kind (task_cmd_t's KIND_*, 0 for none).
[[nodiscard]] std::int8_t to_wire(CommandKind t) noexcept;
/// task_cmd_t's kind -> the task state machine's command type.
[[nodiscard]] CommandKind to_task_type(lcm::TaskKind k) noexcept;

// task_cmd_t parameters -> the plain requests of exc_planning / exc_control. The command gate
// (lcm::to_task_command) has already checked each kind's parameter count and finiteness; these
// check what needs the machine file or more than the count, and return the static reason of a
// refusal (nullptr when `out` is filled). Allocation-free; every cycle a command arrives.

/// KIND_TRAJECTORY: 4*N params (t_s, theta boom, stick, bucket) -> `out` (velocities derived,
/// zero at the ends). Refused: a waypoint whose bucket tip (by the machine file's arm) is outside
/// the workspace box, more waypoints than fit.
[[nodiscard]] const char* to_trajectory(const lcm::TaskCommand& t, const core::MachineConfig& m,
                                        control::JointTrajectory& out) noexcept;
/// KIND_DIG: x, z, depth [, dump x, dump z [, cycles]]. Refused: cycles not a whole 1..10.
[[nodiscard]] const char* to_dig_request(const lcm::TaskCommand& t, planning::DigRequest& out) noexcept;
/// KIND_GRADE: x, z, slope, length.
[[nodiscard]] planning::GradeRequest to_grade_request(const lcm::TaskCommand& t) noexcept;
/// KIND_CALIBRATION_SWEEP: joint, duty, theta_stop.
[[nodiscard]] control::CalibrationSweep to_sweep(const lcm::TaskCommand& t) noexcept;

/// Every controller's settings from a loaded machine file: the limits section, the gains section
/// (velocity gains in the normalised units of Eq. (11), trajectory and bucket-lock gains), the
/// soft joint limits and speeds the trajectory and Cartesian controllers check. Throws
/// std::invalid_argument naming the machine file and the bad part (start-up only).
[[nodiscard]] control::ModeManagerSettings mode_manager_settings(const core::MachineConfig& m);

}  // namespace exc::daemon
