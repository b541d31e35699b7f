// The daemon's safety supervisor (docs/OVERVIEW.md "Safety"): turns what one control cycle knows —
// estimated state and sensor health, PLC status, teleop and task commands, bus and loop health —
// into whether the valves may move, in which mode, and which fault stopped them.
//
// Contract
//   - Deterministic: update() is a function of the configuration, the supervisor's own small
//     state (what is latched) and this cycle's inputs, including the injected time now_ns
//     (CLOCK_MONOTONIC or simulated nanoseconds). It reads no clock, does no I/O.
//   - Real time: update() neither allocates, locks nor throws; all state is fixed-size and the
//     object is a plain copyable value (tests snapshot it).
//   - Not thread-safe: one instance belongs to the control thread.
//   - exc_control knows no CAN or LCM: the daemon translates decoded PLC frames and authenticated
//     LCM commands into the plain input structs below.
//
// Rules (each is a scenario in test/control/supervisor_test.cpp)
//   1. Start-up is neutral: nothing moves before an explicit enable request (TaskInput::enable).
//   2. Any fault -> motion_allowed = false and mode = kNeutral in the same update() call, and the
//      fault is latched (the first one, with its joint and time). Latched faults:
//        sensor missing / stale / frozen / jumping / error (per sensor; stale is also checked here
//        from sample_age_ns against sensor_stale_periods, in case the estimate itself is old),
//        implausible angle or rate (per joint), estimator invalid, PLC status stale, PLC watchdog
//        tripped, PLC e-stop, PLC not enabling (or dropping to neutral) while we request enable,
//        key off, operator moving a cab lever, a command frame later than the PLC's command deadline
//        (its watchdog: the time since the previous one), CAN bus-off, time going back.
//   3. Re-enable only by an explicit enable request, and only once no fault condition is present
//      (the refused request is reported with the blocking condition). PLC watchdog / not-enabled
//      do not block: our enable request is what brings the PLC back, and the PLC is then given
//      plc_enable_timeout_s to report enabled.
//   4. Teleop (the operator is holding the controls): a command older than teleop_timeout_s by
//      local receive time stops motion, and so does a released deadman. These two do NOT latch:
//      they are the operator's normal way to stop (and radio links drop packets), so motion
//      resumes with the deadman held and, by rule 9, from a centred sample — and after a timeout
//      only once the deadman has been released and pressed again (kDeadmanRearm).
//   5. Operator lever in the cab -> automation (and remote teleop) yields at once: latched
//      kOperatorOverride, cleared by an enable once the lever is released.
//   6. Automation modes (trajectory, dig, grade, sweep) come from TaskInput::automation_mode. With
//      automation_requires_deadman (default) they also need a fresh teleop command with the
//      deadman held: the human stays in the loop. Any stop or fault while automation is requested
//      sets abort_task (the task layer must cancel its task); a request left standing is not
//      resumed: it must go back to kNeutral before a new one is accepted.
//   8. Hand-over: a change of the controlling client (SupervisorInputs::control_epoch, which the
//      command gate increments whenever another client takes control or control is released)
//      disengages at once; motion needs an explicit enable again and, as after every enable, a
//      centred-sticks sample first. A teleop sample counts only in the epoch it was accepted in
//      (TeleopInput::control_epoch): the previous holder's sample is no command at all for the
//      new holder, neither for motion nor for the centred-sticks rule. A new client's enable
//      therefore never inherits an engagement, and never the old holder's centred sticks.
//   9. Restart from neutral (ISO 15817 practice): after ANY interruption of motion, motion resumes
//      only from a neutral command — a fresh sample of the current epoch, received after the
//      interruption, with the deadman held and every axis inside its deadband. Interruptions:
//      every enable (also a repeated enable while engaged, which re-arms and stops), and every
//      cycle in which, engaged, motion is not allowed and the current sample is not itself such
//      a neutral command (deadman released, teleop timeout, a refused or blocked mode, a stopped
//      task); faults and disables end the engagement, so their enable re-arms. Not an
//      interruption: waiting for the PLC to report enabled (kPlcNotEnabled), and a neutral
//      command that selects no mode. Until then the inhibit is kSticksNotCentred. Automation
//      with the deadman (rule 6) is under the same rule: tasks are driven with centred sticks.
//   7. motion_allowed also needs the PLC to report enabled (the valves ignore us otherwise); while
//      we wait for it, the inhibit is kPlcNotEnabled.
//  10. Sensors without a gyro: a joint whose angle comes from an accelerometer-only sensor that is
//      dynamic (any joint commanded to move within misreading_time_s) may read an implausible angle
//      or rate for a while (the arm's own acceleration read as tilt): that condition is a fault
//      once it has lasted misreading_time_s without a break; otherwise, and always for fused
//      sensors, at once. The estimator bounds the sensor's own misreading (core::Estimator).
//   Limits (soft joint, velocity, workspace) are enforced on every command by exc/control/limits.hpp,
//   not latched here.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "exc/control/modes.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/core/config_structs.hpp"
#include "exc/core/estimator.hpp"

namespace exc::core {
struct MachineConfig;
}

namespace exc::control {

/// PLC state byte of the status frame (PGN 0xFF11, byte 0).
enum class PlcState : std::uint8_t { kNeutral = 0, kEnabled = 1, kWatchdog = 2, kEStop = 3 };

/// The latest valid PLC status frame, decoded by the daemon.
struct PlcInput {
  bool valid = false;                   ///< a status frame with good CRC has been received since start-up
  PlcState state = PlcState::kNeutral;  ///< byte 0 of the latest valid frame
  bool operator_lever = false;          ///< flag bit 0: the operator in the cab is moving a lever
  bool estop_input = false;             ///< flag bit 1: the hard-wired e-stop input is active
  bool key_on = false;                  ///< flag bit 2: machine key on
  std::int64_t last_valid_ns = 0;       ///< local receive time of that frame [ns]
};

/// The latest accepted (authenticated, in order) teleop command.
struct TeleopInput {
  bool present = false;                  ///< a command has been accepted since start-up
  std::int64_t receive_ns = 0;           ///< its local receive time [ns] (never the sender's clock)
  bool deadman = false;                  ///< the operator's enabling button is held
  Mode requested_mode = Mode::kNeutral;  ///< kNeutral, kJointTeleop or kCartesianTeleop
  bool axes_neutral = true;              ///< every axis within its deadband (sticks centred)
  std::uint32_t control_epoch = 0;       ///< SupervisorInputs::control_epoch it was accepted in
};

/// Task-channel requests of this cycle.
struct TaskInput {
  bool enable = false;   ///< an explicit enable request arrived this cycle (an event, not a level)
  bool disable = false;  ///< an explicit disable request arrived this cycle (wins over enable)
  Mode automation_mode = Mode::kNeutral;  ///< mode of the running task, kNeutral when none
};

/// Everything but the estimate that one cycle feeds the supervisor.
struct SupervisorInputs {
  std::int64_t now_ns = 0;  ///< time of this cycle [ns], monotonic
  PlcInput plc;
  TeleopInput teleop;
  TaskInput task;
  bool bus_off = false;  ///< the CAN bus backend reports bus-off
  /// Time from the previous command frame's send to this cycle [ns] (0 before the first): a gap
  /// beyond command_deadline_s means the PLC's watchdog has had no frame in time.
  std::int64_t command_gap_ns = 0;
  std::uint32_t control_epoch = 0;  ///< changes whenever the controlling client changes (rule 8)
};

/// Thresholds (defaults = the machine file's safety section, docs/CONFIG.md).
struct SupervisorConfig {
  std::array<double, core::kSensorCount> sensor_period_s{0.01, 0.01, 0.01, 0.01};  ///< nominal [s]
  // Defaults: the machine file's structs (exc/core/config_structs.hpp), defined once there.
  double sensor_stale_periods = core::SafetyConfig{}.sensor_stale_periods;  ///< older -> stale [periods]
  double teleop_timeout_s =
      core::SafetyConfig{}.teleop_timeout_s;  ///< teleop command older than this -> stop [s]
  double plc_status_timeout_s =
      core::PlcConfig{}.status_timeout_s;  ///< no valid PLC status this long -> fault [s]
  double plc_enable_timeout_s = 0.2;       ///< after our enable request the PLC must report enabled [s]
  double cycle_period_s = core::PlcConfig{}.command_period_s;  ///< control period; command receive
                                                               ///< times up to one period after now_ns
                                                               ///< are accepted (stamped mid-cycle) [s]
  /// The PLC's command deadline (its watchdog, the machine file's plc.watchdog_s): a command
  /// gap beyond it -> kOverrun [s]. Late cycles alone never fault.
  double command_deadline_s = core::PlcConfig{}.watchdog_s;
  double frozen_time_s =
      core::SafetyConfig{}.frozen_time_s;                   ///< the estimator's frozen limit (fault text) [s]
  double max_jump_rad = core::SafetyConfig{}.max_jump_rad;  ///< the estimator's jump limit (fault text) [rad]
  core::JointLimits plausible_range{core::JointVector(-1.05, 0.22, -0.9),
                                    core::JointVector(1.38, 2.81, 2.7)};  ///< beyond -> implausible [rad]
  double max_plausible_rate_rad_s =
      core::SafetyConfig{}.max_sensor_rate_rad_s;  ///< |omega| above -> implausible [rad/s]
  /// While a joint's angle or rate comes from an accelerometer-only sensor that is dynamic
  /// (core::EstimatedState::dynamic), its implausible angle or rate is a fault only once it has
  /// lasted this long without a break (the machine file's safety.misreading_time_s) [s].
  double misreading_time_s = core::SafetyConfig{}.misreading_time_s;
  bool automation_requires_deadman = true;  ///< automation needs a fresh teleop deadman too
  /// Modes the caller has a controller for (bit i = Mode i); a request for another mode is refused
  /// as kInvalidRequest instead of being granted and driving nothing.
  std::uint32_t drivable_modes = 0xFFFFFFFFu;
};

/// nullptr when c is usable, otherwise a static message naming the bad field.
[[nodiscard]] const char* validate(const SupervisorConfig& c) noexcept;

/// The supervisor's settings from a loaded machine file: sensor periods, safety and PLC sections;
/// the plausible range is the soft joint limits widened by plausible_margin_rad.
[[nodiscard]] SupervisorConfig supervisor_config_from(const core::MachineConfig& m,
                                                      double plausible_margin_rad = 0.3) noexcept;

/// Result of one cycle. Publish fault / inhibit / enable_blocker with to_string() as the reason.
struct SupervisorOutput {
  bool motion_allowed = false;      ///< valves may be driven this cycle (else all duties zero)
  Mode mode = Mode::kNeutral;       ///< mode that drives them; kNeutral whenever !motion_allowed
  bool engaged = false;             ///< explicitly enabled and not faulted since
  bool request_plc_enable = false;  ///< set the enable-request bit of the PLC command frame
  Fault fault = Fault::kNone;       ///< latched fault (kNone when none); cleared by a good enable
  int fault_joint = kNoJoint;       ///< sensor / joint the fault concerns (0..3), kNoJoint
  std::int64_t fault_time_ns = 0;   ///< now_ns of the cycle that latched it
  /// What was measured when it latched and the limit it broke, for the fault text
  /// (describe_fault): sensor stale -> sample age [s]; frozen / jump -> the reading phi [rad];
  /// error -> age of the last valid sample [s]; angle -> theta [rad]; rate -> omega [rad/s].
  /// NaN where the fault has no such number (a sensor never heard, the PLC, the loop).
  double fault_value = std::numeric_limits<double>::quiet_NaN();
  double fault_limit = std::numeric_limits<double>::quiet_NaN();  ///< same unit as fault_value
  Fault inhibit = Fault::kNotEnabled;   ///< why motion is not allowed this cycle (kNone when allowed)
  Fault enable_blocker = Fault::kNone;  ///< first present condition that would refuse an enable now
  int enable_blocker_joint = kNoJoint;
  double enable_blocker_value = std::numeric_limits<double>::quiet_NaN();  ///< as fault_value
  double enable_blocker_limit = std::numeric_limits<double>::quiet_NaN();  ///< as fault_limit
  bool enable_refused = false;   ///< this cycle's enable request was refused (see enable_blocker)
  bool abort_task = false;       ///< automation was requested but is stopped: cancel the task
  std::uint32_t conditions = 0;  ///< every fault condition present this cycle (fault_bit mask)
};

class Supervisor {
 public:
  /// c should pass validate(); an invalid config makes every update() report kConfigInvalid.
  explicit Supervisor(const SupervisorConfig& c = {}) noexcept;

  /// One control cycle. The estimate is the one computed this cycle (its time_ns is checked).
  [[nodiscard]] SupervisorOutput update(const core::EstimatedState& estimate,
                                        const SupervisorInputs& in) noexcept;

  /// Back to start-up state (disengaged, nothing latched).
  void reset() noexcept;

  [[nodiscard]] const SupervisorConfig& config() const noexcept { return config_; }
  [[nodiscard]] const SupervisorOutput& last() const noexcept { return out_; }

 private:
  struct Condition {
    Fault fault = Fault::kNone;
    int joint = kNoJoint;
    double value = std::numeric_limits<double>::quiet_NaN();
    double limit = std::numeric_limits<double>::quiet_NaN();
  };
  /// The conditions present this cycle: every one in the mask, the first added in `first`.
  struct Conditions {
    Condition first;
    std::uint32_t mask = 0;
    void add(Fault f, int joint, double value = std::numeric_limits<double>::quiet_NaN(),
             double limit = std::numeric_limits<double>::quiet_NaN()) noexcept;
  };
  /// This cycle's teleop sample as the rules judge it (rules 4, 8, 9).
  struct TeleopVerdict {
    bool present = false;          ///< a sample of this control epoch
    bool fresh = false;            ///< and younger than teleop_timeout_s
    bool neutral_command = false;  ///< fresh, deadman held, every axis centred
  };
  struct ModeChoice {
    Mode want = Mode::kNeutral;
    Fault why = Fault::kNone;  ///< what stands in its way (kNone: nothing)
    bool automation_requested = false;
  };
  /// Fault conditions present now, highest priority first in `first`; fills out_.conditions.
  Condition evaluate_conditions(const core::EstimatedState& e, const SupervisorInputs& in) noexcept;
  void link_conditions(const SupervisorInputs& in, Conditions& c) const noexcept;
  bool sensor_conditions(const core::EstimatedState& e, std::int64_t now, Conditions& c) const noexcept;
  void plausibility_conditions(const core::EstimatedState& e, std::int64_t now, bool sensors_ok,
                               Conditions& c) noexcept;
  // The steps of update(), in their order.
  void latch_engaged_faults(const Condition& cond, const SupervisorInputs& in) noexcept;
  void handle_enable_disable(const Condition& cond, const SupervisorInputs& in) noexcept;
  TeleopVerdict judge_teleop(const SupervisorInputs& in) noexcept;
  [[nodiscard]] Fault teleop_gate(const TeleopVerdict& v, const TeleopInput& t) const noexcept;
  ModeChoice select_mode(const SupervisorInputs& in, const TeleopVerdict& v) noexcept;
  void grant(const ModeChoice& c, const SupervisorInputs& in, const TeleopVerdict& v) noexcept;
  void require_centred(const TeleopInput& t, std::int64_t now) noexcept;
  void latch(const Condition& c, std::int64_t now_ns) noexcept;
  void disengage() noexcept;

  SupervisorConfig config_;
  bool config_ok_ = false;
  SupervisorOutput out_;
  bool engaged_ = false;
  std::int64_t engaged_since_ns_ = 0;
  bool plc_seen_enabled_ = false;       ///< the PLC reported enabled since we engaged
  bool sticks_centred_needed_ = false;  ///< rule 9: no motion before a neutral sample
  std::int64_t centred_after_ns_ = 0;   ///< rule 9: only a sample received after this counts
  std::uint32_t engaged_epoch_ = 0;     ///< control_epoch of the enable that engaged
  bool deadman_rearm_needed_ = false;   ///< a teleop timeout happened: wait for deadman release
  bool automation_blocked_ = false;     ///< a stopped automation request must go to kNeutral first
  bool have_time_ = false;
  std::int64_t last_now_ns_ = 0;
  /// Rule 10: since when joint j's angle / rate has been implausible without a break (0 = it is not).
  std::array<std::int64_t, 3> angle_bad_since_ns_{};
  std::array<std::int64_t, 3> rate_bad_since_ns_{};
};

}  // namespace exc::control
