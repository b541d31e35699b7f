// The mode manager: owns every controller of the seam (exc/control/controller.hpp), the bucket-lock
// overlay (Eq. 15) and the joint velocity stage (Eq. 10-12), and turns one cycle's estimate and
// command into the three valve duties.
//
// One cycle (update):
//   1. not motion_allowed, ControllerKind::kNone, or an unusable estimate / dt: zero duty, the
//      active controller is dropped and the bucket lock released (a resumed lock takes the angle
//      of that moment: the arm may have been moved from the cab meanwhile);
//   2. a new kind: the incoming controller is activated (its references anchored at the pose);
//   3. the active controller's per-joint demands (velocity or duty);
//   4. bucket lock requested (never during a calibration sweep, whose bucket runs must be open loop): the
//   bucket joint's demand becomes Eq. (15)'s velocity, fed forward
//      from the boom and stick demands (a duty demand counts with its Eq. (9) velocity);
//   5. limits, ONCE, for every controller: the joint velocity vector (velocity demands, and Eq. (9)
//      for duty demands) through limit_joint_velocity (exc/control/limits.hpp); a duty joint the
//      limits slowed gets the duty of the reduced cylinder speed, zero duty when stopped. A joint a
//      soft limit has stopped stays stopped towards it until its demand is zero or turns away;
//   6. velocity demands -> duties by the FF-PID stage (JointVelocityController); a joint whose
//      demand changes kind or controller this cycle is taken over bumplessly: the stage's
//      integrator starts so that its first duty is the duty sent the cycle before.
//
// Controllers are registered in kControllers (name, mode, bucket-lock rule) and owned here as
// members (controller()); the manager runs their lifecycle (controller.hpp: configured at
// construction, activated / deactivated by switch_to, the only writer of the active controller)
// and the stages each one's output_chain() declares.
//
// The manager knows neither CAN nor LCM nor the supervisor's rules: the daemon passes
// SupervisorOutput::motion_allowed and maps the supervisor's Mode to a ControllerKind
// (controller_for). Trajectories are loaded with load_trajectory() before the mode is entered.
//
// Real time: every member is fixed-size; update() neither allocates, locks nor throws. The
// construction copies the settings (configure time). Not thread-safe.
#pragma once

#include <array>
#include <cstdint>

#include "exc/control/calibration_sweep.hpp"
#include "exc/control/cartesian_teleop.hpp"
#include "exc/control/controller.hpp"
#include "exc/control/dig_grade_controller.hpp"
#include "exc/control/joint_space_controllers.hpp"
#include "exc/control/joint_trajectory_controller.hpp"
#include "exc/control/joint_velocity_controller.hpp"
#include "exc/control/limits.hpp"
#include "exc/control/modes.hpp"

namespace exc::control {

enum class ControllerKind : std::uint8_t {
  kNone = 0,              ///< valves neutral
  kJointTeleop = 1,       ///< JointTeleopController
  kJointVelocity = 2,     ///< VelocityCommandController (bench, tasks)
  kCartesianTeleop = 3,   ///< CartesianTeleopController
  kTrajectory = 4,        ///< JointTrajectoryController
  kCalibrationSweep = 5,  ///< CalibrationSweepController (constant duty on one joint, no bucket lock)
  kDig = 6,               ///< DigGradeController playing a dig plan
  kGrade = 7,             ///< DigGradeController playing a grade plan
  kCount = 8,
};

/// The registration of one controller: what the mode manager needs to know about it. One row
/// per ControllerKind (kControllers), in ControllerKind order; everything about a kind that is not
/// in its controller (its name, the mode that selects it, whether the bucket-lock overlay may
/// take its bucket over) is read from here.
struct ControllerEntry {
  ControllerKind kind;
  const char* name;
  Mode mode;         ///< the supervisor's mode it drives (kNeutral: none selects it directly)
  bool bucket_lock;  ///< the operator's bucket lock (Eq. 15) may override its bucket demand
};

inline constexpr std::array<ControllerEntry, static_cast<std::size_t>(ControllerKind::kCount)> kControllers{{
    {ControllerKind::kNone, "none", Mode::kNeutral, false},
    {ControllerKind::kJointTeleop, "joint teleop", Mode::kJointTeleop, true},
    // The bench's and tests' joint velocity demands, under joint teleop's rules (no mode of its own).
    {ControllerKind::kJointVelocity, "joint velocity", Mode::kNeutral, true},
    {ControllerKind::kCartesianTeleop, "cartesian teleop", Mode::kCartesianTeleop, true},
    {ControllerKind::kTrajectory, "trajectory", Mode::kTrajectory, true},
    // A sweep's bucket runs are open loop at constant duty: no lock.
    {ControllerKind::kCalibrationSweep, "calibration sweep", Mode::kCalibrationSweep, false},
    // A dig or grade plans its bucket (the curl, the grade's locked rake): no lock.
    {ControllerKind::kDig, "dig", Mode::kDig, false},
    {ControllerKind::kGrade, "grade", Mode::kGrade, false},
}};

[[nodiscard]] const char* to_string(ControllerKind k) noexcept;

/// The controller that drives the supervisor's mode m (kNone for modes without one yet).
[[nodiscard]] ControllerKind controller_for(Mode m) noexcept;

/// The modes some registered controller drives, as a bit mask of 1u << Mode (the supervisor's
/// SupervisorConfig::drivable_modes: a mode without a controller is refused, not granted).
[[nodiscard]] std::uint32_t drivable_modes() noexcept;

struct ModeManagerSettings {
  LimitSettings limits;
  JointVelocitySettings velocity;
  JointTeleopSettings joint_teleop;
  bool joint_teleop_closed_loop = false;  ///< joint teleop through the FF-PID stage
  CartesianTeleopSettings cartesian;
  TrajectorySettings trajectory;
  BucketLockSettings bucket_lock;
  CalibrationSweepSettings sweep;
  TaskControllerSettings task;  ///< dig and grade
};

/// nullptr when s is usable, otherwise the first static message naming the bad part.
[[nodiscard]] const char* validate(const ModeManagerSettings& s) noexcept;

struct ModeManagerInput {
  ControllerKind kind = ControllerKind::kNone;
  bool motion_allowed = false;  ///< SupervisorOutput::motion_allowed of this cycle
  bool bucket_lock = false;     ///< the operator's lock switch (level); a rising edge locks
  ControlInput control;         ///< estimate, command, time, dt
};

struct ModeManagerOutput {
  std::array<double, 3> duty{};                               ///< to the valves [fraction]
  Eigen::Vector3d omega_demand = Eigen::Vector3d::Zero();     ///< after the limits [rad/s]
  Eigen::Vector3d omega_unlimited = Eigen::Vector3d::Zero();  ///< before them [rad/s]
  std::uint32_t limits = 0;                                   ///< limit_bit mask that acted
  ControllerKind active = ControllerKind::kNone;
  ControllerStatus status = ControllerStatus::kIdle;
  const char* reason = "neutral";
  double progress = 0.0;
  bool bucket_locked = false;
  bool switched = false;         ///< a controller was activated this cycle
  JointVelocityResult velocity;  ///< what the FF-PID stage did (velocity joints)
};

class ModeManager {
 public:
  /// Settings failing validate() make every update() return zero duty, kRefused.
  ModeManager(const core::JointModels& models, const core::ArmParameters& arm,
              const ModeManagerSettings& settings) noexcept;

  /// Hands the trajectory controller its next trajectory (copied; allocation-free). nullptr when
  /// accepted, else the static reason it was refused. With `pose`, also refused when it is not
  /// reachable from there (JointTrajectoryController::set_trajectory).
  const char* load_trajectory(const JointTrajectory& t, const core::JointVector* pose = nullptr) noexcept;
  /// Hands the calibration sweep controller its next run, validated against the soft limits and
  /// the joint model (CalibrationSweepController::set_sweep; theta_now_rad: the joint's angle now).
  /// nullptr when accepted, else the static reason. Allocation-free.
  const char* load_sweep(const CalibrationSweep& s, double theta_now_rad) noexcept;

  /// Hands the dig/grade controller its plan (copied; allocation-free); a load while a dig or grade
  /// runs re-activates next cycle (the next dig cycle continues from the pose). nullptr when accepted.
  const char* load_task_plan(const TaskPlan& p) noexcept;
  /// Pauses (true) or resumes (false) a running dig or grade on its path.
  void set_task_paused(bool paused) noexcept { dig_grade_.set_paused(paused); }

  [[nodiscard]] ModeManagerOutput update(const ModeManagerInput& in) noexcept;

  /// Selects FF, PID or FF-PID for the velocity stage (the paper's comparison; exc-bench and the
  /// tests). The stage restarts from rest (integrators cleared). Allocation-free.
  void set_velocity_mode(VelocityControlMode mode) noexcept;
  /// Online adaptation of the feedforward's velocity gain k_s (beyond the paper) on or off for
  /// every joint (JointVelocityGains::adapt.enabled); resets the stage. Not in the hot path.
  void set_velocity_adaptation(bool on) noexcept;

  [[nodiscard]] const ModeManagerSettings& settings() const noexcept { return s_; }
  [[nodiscard]] const char* config_error() const noexcept { return config_error_; }
  [[nodiscard]] const JointVelocityController& velocity_stage() const noexcept { return velocity_; }
  [[nodiscard]] const CartesianTeleopController& cartesian() const noexcept { return cartesian_; }
  [[nodiscard]] const JointTrajectoryController& trajectory() const noexcept { return trajectory_; }
  [[nodiscard]] const BucketLock& bucket_lock() const noexcept { return bucket_lock_; }
  [[nodiscard]] const CalibrationSweepController& sweep() const noexcept { return sweep_; }
  [[nodiscard]] const DigGradeController& task() const noexcept { return dig_grade_; }
  /// Where kind k's controller is in its lifecycle (controller.hpp). kDig and kGrade share one.
  [[nodiscard]] Lifecycle lifecycle(ControllerKind k) const noexcept;
  /// The active controller's kind (kNone: neutral). Only update() and the loads change it.
  [[nodiscard]] ControllerKind active() const noexcept { return active_; }

 private:
  Controller* controller(ControllerKind k) noexcept;
  [[nodiscard]] const Controller* controller(ControllerKind k) const noexcept;
  /// The one place the active controller changes: the outgoing one is deactivated, the incoming
  /// one (kNone: none) activated at `est`.
  void switch_to(ControllerKind k, const core::EstimatedState* est, std::int64_t time_ns) noexcept;
  void neutral(ModeManagerOutput& out, const char* reason) noexcept;
  // The steps of update() (mode_manager.cpp says why each stands alone).
  bool run_active_controller(const ModeManagerInput& in, bool lock_wanted, ModeManagerOutput& out,
                             ControlOutput& co) noexcept;
  Eigen::Vector3d velocity_demand(ControlOutput& co, const core::EstimatedState& est, bool lock_wanted,
                                  bool lock_rising, double dt_s) noexcept;
  LimitResult limit_demand(const core::JointVector& theta, const Eigen::Vector3d& omega,
                           const Eigen::Vector3d& omega_est) noexcept;
  void run_velocity_stage(const ControlOutput& co, const LimitResult& lim, const core::EstimatedState& est,
                          double dt_s, ModeManagerOutput& out) noexcept;
  void write_duties(const ControlOutput& co, const LimitResult& lim, const Eigen::Vector3d& omega,
                    ModeManagerOutput& out) noexcept;

  core::JointModels models_;
  core::ArmParameters arm_;
  ModeManagerSettings s_;
  const char* config_error_ = nullptr;
  JointTeleopController joint_teleop_;
  VelocityCommandController joint_velocity_;
  CartesianTeleopController cartesian_;
  JointTrajectoryController trajectory_;
  CalibrationSweepController sweep_;
  DigGradeController dig_grade_;
  BucketLock bucket_lock_;
  JointVelocityController velocity_;
  ControllerKind active_ = ControllerKind::kNone;
  std::array<Lifecycle, static_cast<std::size_t>(ControllerKind::kCount)> lifecycle_{};
  bool lock_request_prev_ = false;
  std::array<double, 3> prev_duty_{};
  std::array<DemandKind, 3> prev_kind_{DemandKind::kDuty, DemandKind::kDuty, DemandKind::kDuty};
  /// Per joint, lower / upper: the soft limit stopped it and its demand still points there.
  std::array<std::array<bool, 2>, 3> limit_stopped_{};
};

}  // namespace exc::control
