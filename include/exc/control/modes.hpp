// Control modes and fault codes of the safety supervisor (exc/control/supervisor.hpp).
//
// Plain enumerations with fixed underlying types, so they can be published as integers in
// exc.arm_state_t and logged; values are stable once released (append new ones before kCount).
// to_string() returns a static, human-readable reason: no allocation, safe in the 100 Hz loop.
#pragma once

#include <cstddef>
#include <cstdint>

namespace exc::control {

/// What drives the valves this cycle. Only one mode is active at a time; kNeutral means every
/// valve duty is zero.
enum class Mode : std::uint8_t {
  kNeutral = 0,           ///< valves neutral (start-up, stop, fault)
  kJointTeleop = 1,       ///< teleop axes -> linearised PWM per joint (Section IV)
  kCartesianTeleop = 2,   ///< teleop axes -> tip velocity -> joint velocities (Eq. 14)
  kTrajectory = 3,        ///< planned joint trajectory (Eq. 13)
  kDig = 4,               ///< semi-automatic dig
  kGrade = 5,             ///< semi-automatic grade
  kCalibrationSweep = 6,  ///< constant-PWM sweeps of exc-fit-joints
  kCount = 7,             ///< number of modes (not a mode)
};

/// The teleop modes: selected by the teleop client, need a fresh command and the deadman.
[[nodiscard]] constexpr bool is_teleop_mode(Mode m) noexcept {
  return m == Mode::kJointTeleop || m == Mode::kCartesianTeleop;
}
/// The automation modes: selected by a task command, cancelled by any stop.
[[nodiscard]] constexpr bool is_automation_mode(Mode m) noexcept {
  return m == Mode::kTrajectory || m == Mode::kDig || m == Mode::kGrade || m == Mode::kCalibrationSweep;
}

[[nodiscard]] const char* to_string(Mode m) noexcept;

/// Why motion is stopped. The supervisor reports three kinds (see SupervisorOutput):
///   latched faults   — drop the supervisor out of enabled; cleared only by an explicit enable
///                      once the condition has gone;
///   enable blockers  — conditions that refuse an enable while present (every latched-fault
///                      condition that is a state of the machine, e.g. e-stop pressed);
///   inhibits         — non-latching stops of this cycle (deadman released, teleop timeout, ...).
/// Values below 32 so that a set of them fits a uint32_t bit mask (1u << value).
enum class Fault : std::uint16_t {
  kNone = 0,
  // Sensors, per inclinometer (the fault's joint field names it: 0 boom, 1 stick, 2 bucket, 3 cab).
  kSensorMissing = 1,     ///< no valid frame from this sensor since start-up
  kSensorStale = 2,       ///< no valid frame for sensor_stale_periods periods
  kSensorFrozen = 3,      ///< identical readings while the arm is commanded to move
  kSensorJump = 4,        ///< implausible step between two frames
  kSensorError = 5,       ///< the sensor reports error / not available
  kAngleImplausible = 6,  ///< a joint angle far outside the joint limits (per joint)
  kRateImplausible = 7,   ///< a joint rate above any the machine can reach (per joint)
  kEstimatorInvalid = 8,  ///< the estimate is not valid or not of this cycle
  // PLC link and machine.
  kPlcStatusStale = 9,     ///< no valid PLC status frame for plc_status_timeout_s
  kPlcWatchdog = 10,       ///< the PLC reports its command watchdog tripped
  kPlcEStop = 11,          ///< the PLC reports e-stop state or the e-stop input
  kPlcNotEnabled = 12,     ///< the PLC did not enable, or dropped to neutral, while we requested enable
  kPlcKeyOff = 13,         ///< the machine key is off
  kOperatorOverride = 14,  ///< the operator in the cab moved a lever: automation yields
  // Commands.
  kTeleopTimeout = 15,    ///< latest teleop command older than teleop_timeout_s (local receive time)
  kDeadmanReleased = 16,  ///< the teleop deadman is not held
  kDeadmanRearm = 17,     ///< after a teleop timeout, release and press the deadman again
  kNoCommand = 18,        ///< enabled, but no teleop command and no task asks for motion
  kNotEnabled = 19,       ///< no explicit enable since start-up, the last fault, or a disable
  kInvalidRequest = 20,   ///< a teleop or task command asked for a mode it may not select
  // The loop itself.
  kOverrun = 21,            ///< command frames further apart than the PLC's deadline (watchdog)
  kBusOff = 22,             ///< the CAN controller is bus-off
  kClockError = 23,         ///< the injected time went backwards
  kConfigInvalid = 24,      ///< the supervisor was built with a configuration validate() refuses
  kAutomationBlocked = 25,  ///< a stopped automation task is still requested: withdraw it, send a new one
  kSticksNotCentred = 26,   ///< after an enable or a stop, motion waits for a centred sample
  kCount = 27,              ///< number of codes (not a fault)
};
static_assert(static_cast<int>(Fault::kCount) <= 32, "Fault values must fit a 32-bit mask");

/// A human-readable reason for f, e.g. "teleop command older than the timeout".
[[nodiscard]] const char* to_string(Fault f) noexcept;

/// The reason as EXC_STATE.fault_text and the task status give it: for the sensor and joint
/// faults it names the sensor or joint and the numbers (SupervisorOutput::fault_value and
/// fault_limit, NaN where there is none), e.g. "boom inclinometer stale: last sample 41 ms ago
/// (limit 25 ms)", "stick angle 3.102 rad implausible: beyond 3.110 rad"; every other fault is
/// to_string(f). Writes at most `size` bytes into `buf` (NUL-terminated, a 64-byte buffer holds
/// every text) and returns buf. No allocation (snprintf of numbers): safe in the 100 Hz loop.
const char* describe_fault(Fault f, int joint, double value, double limit, char* buf,
                           std::size_t size) noexcept;

/// Bit of f in a uint32_t fault set.
[[nodiscard]] constexpr std::uint32_t fault_bit(Fault f) noexcept {
  return std::uint32_t{1} << static_cast<unsigned>(f);
}

/// "No joint": the joint field of a fault that concerns none (0 boom, 1 stick, 2 bucket, 3 cab).
inline constexpr int kNoJoint = -1;

[[nodiscard]] const char* joint_name(int joint) noexcept;  ///< "boom", ..., "cab", "none"

}  // namespace exc::control
