// The controller seam of exc_control (in the spirit of ros2_control's update(time, period)).
//
// Every controller of Section IV implements Controller: plain structs in (the estimate, the
// operator's or task's command, the period), a plain struct out (per-joint velocity demands or
// duties, and a status with a static reason). The ModeManager (exc/control/mode_manager.hpp)
// owns the controllers, switches between them bumplessly, applies the soft joint / speed /
// workspace limits once on the velocity demand, and turns velocity demands into duties through
// the joint velocity controller of Eq. (10)-(12).
//
// Lifecycle (ros2_control's): unconfigured --configure--> inactive --activate--> active
// --deactivate--> inactive. The ModeManager is the only caller: configure() once at its
// construction (a refusal makes it refuse every cycle, neutral), activate() when the controller
// takes over, deactivate() when another one (or none: neutral) does. update() is called only on
// the active controller. What it drives is declared by output_chain(): the stages between its
// demands and the valves (ControlChain), which the ModeManager runs for it.
//
// Contract for every implementation
//   - configure-time allocation only: objects hold fixed-size state; activate() and update()
//     neither allocate, lock nor throw (100 Hz loop safe; test/control/controller_alloc_test.cpp);
//   - deterministic: a function of the inputs (time is injected), no clocks, no I/O;
//   - not thread-safe: one instance belongs to the control thread;
//   - no CAN, no LCM: the daemon translates wire messages into ControllerCommand.
//
// Units: rad, rad/s, m, m/s, s; duty fractions in [-1, 1] with the sign of exc/core/joint_model.hpp
// (positive moves theta up). Frames as exc/core/arm_model.hpp.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "exc/core/estimator.hpp"

namespace exc::control {

/// What a controller reports each cycle. Values are stable (publishable as integers).
enum class ControllerStatus : std::uint8_t {
  kOk = 0,                 ///< running normally
  kFinished = 1,           ///< a finite task reached its goal (or a cancel came to rest): holding
  kToleranceViolated = 2,  ///< a path / goal tolerance was violated: aborted, holding position
  kRefused = 3,            ///< the command or configuration cannot be executed: no motion
  kIdle = 4,               ///< nothing to do (no command, zero demand): no motion
};

[[nodiscard]] const char* to_string(ControllerStatus s) noexcept;

/// How the output of one joint is meant.
enum class DemandKind : std::uint8_t {
  kVelocity = 0,  ///< omega is a joint velocity demand [rad/s]; the velocity stage makes the duty
  kDuty = 1,      ///< duty is the valve duty (open-loop, e.g. linearised joint teleop)
};

/// The operator's or the task's command of this cycle (the daemon fills what the mode uses).
struct ControllerCommand {
  std::array<double, 3> axes{};                             ///< teleop axes boom, stick, bucket in [-1, 1]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();          ///< joint velocity demand [rad/s] (velocity mode)
  Eigen::Vector3d task_velocity = Eigen::Vector3d::Zero();  ///< Cartesian: xdot, zdot [m/s], Thetadot
                                                            ///< (bucket angle rate) [rad/s]
  bool cancel = false;                                      ///< finite tasks: decelerate to rest and finish
  /// The bucket-lock overlay (Eq. 15) drives the bucket this cycle (the ModeManager sets it): the
  /// controller's bucket demand is replaced, so it must judge no path or goal tolerance on the
  /// bucket joint — the operator has taken the bucket over.
  bool bucket_locked = false;
};

/// Inputs of one cycle.
struct ControlInput {
  const core::EstimatedState* estimate = nullptr;  ///< this cycle's estimate (must be valid)
  ControllerCommand command;
  std::int64_t time_ns = 0;  ///< this cycle's time [ns], monotonic
  double dt_s = 0.01;        ///< time since the previous cycle [s], > 0
};

/// Output of one cycle, per joint.
struct ControlOutput {
  std::array<DemandKind, 3> kind{DemandKind::kVelocity, DemandKind::kVelocity, DemandKind::kVelocity};
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  ///< velocity demands [rad/s] (kVelocity joints)
  std::array<double, 3> duty{};                     ///< duties (kDuty joints) [fraction]
  ControllerStatus status = ControllerStatus::kIdle;
  const char* reason = "idle";  ///< static, human-readable: why this status
  double progress = 0.0;        ///< finite tasks: fraction of the trajectory time done, in [0, 1]
};

/// The lifecycle state of a controller (ModeManager::lifecycle).
enum class Lifecycle : std::uint8_t {
  kUnconfigured = 0,  ///< configure() not called, or refused
  kInactive = 1,      ///< configured, not driving
  kActive = 2,        ///< driving: update() is called each cycle
};

[[nodiscard]] const char* to_string(Lifecycle l) noexcept;

/// The stages between a controller's demands and the valves, declared by the controller (its
/// output interface) and chained by the ModeManager: the limits always, then
enum class ControlChain : std::uint8_t {
  /// joint velocity demands [rad/s] -> velocity stage (FF-PID, Eq. 10-12) -> PWM duty. A position
  /// loop of its own (trajectory, Eq. 13; dig / grade) feeds its velocity demands.
  kVelocityStage = 0,
  /// per joint, a velocity demand (as kVelocityStage) or a duty straight to the PWM stage (open
  /// loop: linearised joint teleop, a calibration sweep's constant duty).
  kDutyOrVelocity = 1,
};

[[nodiscard]] const char* to_string(ControlChain c) noexcept;

/// The one interface every controller implements.
class Controller {
 public:
  Controller() = default;
  Controller(const Controller&) = default;
  Controller& operator=(const Controller&) = default;
  Controller(Controller&&) = default;
  Controller& operator=(Controller&&) = default;
  virtual ~Controller() = default;

  /// Once, before the first activate (the mode manager's construction): nullptr when the
  /// controller's settings let it run, else the static reason (it never becomes active). A
  /// controller whose settings its constructor already checked has nothing to add.
  [[nodiscard]] virtual const char* configure() noexcept { return nullptr; }
  /// Called by the mode manager when this controller takes over, with the estimate of that cycle:
  /// references are anchored at the current pose so the switch starts with zero position error.
  virtual void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept = 0;
  /// Called by the mode manager when another controller (or neutral) takes over from this one.
  /// The next activate() starts afresh; a controller with nothing to release keeps the default.
  virtual void deactivate() noexcept {}
  /// What its demands go through (see ControlChain).
  [[nodiscard]] virtual ControlChain output_chain() const noexcept { return ControlChain::kVelocityStage; }
  /// One control cycle. Never called with an invalid estimate or dt_s <= 0.
  [[nodiscard]] virtual ControlOutput update(const ControlInput& in) noexcept = 0;
  [[nodiscard]] virtual const char* name() const noexcept = 0;
};

}  // namespace exc::control
