// Joint trajectory controller of Section IV-B, Eq. (13): omega'(t) = omega_d(t) + pid(theta_d(t), theta),
// sampled from a fixed-capacity joint trajectory, with path and goal tolerances (as ros2_control's
// joint_trajectory_controller: a violation aborts and holds; a cancel decelerates to rest).
//
// Trajectory: up to JointTrajectory::kCapacity points (time from start [s], theta [rad], omega
// [rad/s], optionally accelerations [rad/s^2]); between points cubic Hermite interpolation on
// (theta, omega), quintic when every point carries accelerations. A trajectory whose first point
// is later than t = 0 starts from the pose at activation (with zero velocity), as ros2's does;
// one whose first point is at t = 0 must start within the path tolerance of the current pose.
//
// Statuses (ControlOutput::status / reason):
//   kOk                "tracking" / "within goal time: converging" / "cancelling: decelerating"
//   kFinished          "goal reached" / "cancelled: at rest" — then holding
//   kToleranceViolated "path tolerance violated: <joint>" / "goal tolerance not reached within the
//                      goal time tolerance" — aborted, holding
//   kRefused           "no trajectory" / "trajectory does not start at the current pose" / ...
// Hold = zero velocity demand: the velocity stage gives zero duty, and the closed valves hold the
// cylinders where they are (a hydraulic arm needs no position servo to stand still).
// Cancel: the last demand is ramped to zero with every joint's deceleration limit, all joints on
// one common ramp (so the arm stops on its path), without position feedback.
//
// set_trajectory() copies into fixed storage (no allocation) and validates; update() is allocation-,
// lock- and exception-free. Not thread-safe.
#pragma once

#include <array>
#include <cstdint>

#include "exc/control/controller.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/core/pid.hpp"

namespace exc::core {
struct MachineConfig;
}

namespace exc::control {

struct TrajectoryPoint {
  double time_s = 0.0;                                  ///< from the trajectory's start [s]
  core::JointVector theta = core::JointVector::Zero();  ///< [rad]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();      ///< [rad/s]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();      ///< [rad/s^2], used when has_accel
};

/// A fixed-capacity joint trajectory (a plain value: copy it freely outside the loop).
struct JointTrajectory {
  static constexpr int kCapacity = 128;
  std::array<TrajectoryPoint, kCapacity> points{};
  int count = 0;
  bool has_accel = false;  ///< every point carries accelerations: quintic interpolation
  /// Positions only (the wire's waypoints): the points' omega are ignored and derived when the run
  /// is prepared (activation pose included), monotone cubic (Fritsch-Carlson): zero at the ends and
  /// where a joint reverses, else a weighted harmonic mean of the two segments' slopes, so the
  /// interpolant never overshoots a waypoint (waypoints within the limits keep the path within them).
  bool derive_velocities = false;

  /// Appends a point; false when full.
  bool push(const TrajectoryPoint& p) noexcept;
  [[nodiscard]] double duration_s() const noexcept { return count > 0 ? points[count - 1].time_s : 0.0; }
  /// theta_d(t), omega_d(t): held at the first / last point outside [t_0, t_end].
  void sample(double t_s, core::JointVector& theta, Eigen::Vector3d& omega) const noexcept;
};

/// nullptr when t is a usable trajectory, otherwise a static reason (count, times strictly
/// increasing and >= 0, values finite).
[[nodiscard]] const char* validate(const JointTrajectory& t) noexcept;

/// Fills omega of every point from the positions (see JointTrajectory::derive_velocities) [rad/s].
void derive_velocities(JointTrajectory& t) noexcept;

/// The largest |omega_d(t)| of each joint over the whole trajectory, exact for the cubic Hermite
/// segments (the extremum of each segment's quadratic velocity), the points' own for quintic ones
/// plus their segment peaks sampled at 8 points [rad/s].
[[nodiscard]] Eigen::Vector3d peak_speed(const JointTrajectory& t) noexcept;

struct TrajectoryTolerances {
  Eigen::Vector3d path_rad{0.08, 0.08, 0.12};  ///< |theta_d - theta| allowed while tracking [rad]
  Eigen::Vector3d goal_rad{0.02, 0.02, 0.03};  ///< at the end [rad]
  double goal_time_s = 1.0;                    ///< after the end, time allowed to reach the goal [s]
};

struct TrajectorySettings {
  /// Eq. (13)'s position PID per joint: error [rad] -> velocity correction [rad/s]; kp [1/s],
  /// ki [1/s^2], kd [1], output clamp [rad/s].
  std::array<core::PidGains, 3> position{
      {{2.0, 0.2, 0.0, -0.4, 0.4, core::AntiWindup::kConditionalIntegration, 0.0},
       {2.0, 0.2, 0.0, -0.4, 0.4, core::AntiWindup::kConditionalIntegration, 0.0},
       {2.0, 0.2, 0.0, -0.5, 0.5, core::AntiWindup::kConditionalIntegration, 0.0}}};
  TrajectoryTolerances tolerances;
  Eigen::Vector3d max_decel_rad_s2{1.0, 1.5, 2.0};  ///< cancel ramp limit per joint [rad/s^2]
  core::JointLimits joints;                         ///< a trajectory outside these is refused [rad]
  Eigen::Vector3d max_speed_rad_s{0.8, 1.0, 2.0};   ///< a trajectory faster than this is refused [rad/s]
  /// Eq. (13)'s omega_d is read this far ahead of the position reference [s], in [0, 1]: the
  /// velocity stage's demand reaches the joint after the valve's dead time and spool lag, so the
  /// planned velocity of t + lead is what the joint must be asked for now to move at omega_d(t)
  /// at t. Default 0: measured on the plant (exc-bench trajectory, 0.05-0.15 s) it did not help
  /// (docs/CONTROL.md), because the stage's low-speed error, not its delay, dominates.
  double feedforward_lead_s = 0.0;
  /// The position feedback compares the estimate with theta_d(t - delay) [s], in [0, 1]: the angle
  /// estimate is that old (sensor filter, transport: 20-70 ms measured on the shipped plants), and
  /// feedback on a lag it cannot remove only pushes the arm past the path. 0.05 s measured best
  /// (0.03 / 0.05 tried, lines and letters on ze205e, xe75d, family:7 and :11).
  double feedback_delay_s = 0.05;
  /// Hold instead of reversing [s], in [0, 10] (reversal_guard.hpp): while the plan moves a joint,
  /// a joint that has run ahead of its reference stops and waits for it, rather than being driven
  /// back across its valve's dead zone, as long as the reference reaches it within this time
  /// (|error| < |omega_d| * wait). 0 = off (Eq. (13) as printed). 0.5 s with kp 4 (the shipped
  /// machine files): the sum of the twelve line and letter figures (four commissioned plants) went
  /// from 0.655 to 0.561 m at seed 42, 0.624 to 0.553 at seed 7, 0.596 to 0.547 at seed 99; kp 4
  /// without it 0.624 (seed 42), kp 2 with it 0.656 (docs/CONTROL.md).
  double reversal_wait_s = 0.5;
};

[[nodiscard]] const char* validate(const TrajectorySettings& s) noexcept;

/// The trajectory controller's settings from a loaded machine file: gains.trajectory (Eq. 13's
/// position PID), the soft joint limits and limits.max_speed_rad_s. Start-up only.
[[nodiscard]] TrajectorySettings trajectory_settings_from(const core::MachineConfig& m) noexcept;

class JointTrajectoryController final : public Controller {
 public:
  explicit JointTrajectoryController(const TrajectorySettings& s = {}) noexcept;

  /// Loads the trajectory to run at the next activation (allocation-free; on the wire path it runs
  /// in the loop: O(points)). nullptr when accepted, otherwise the static reason it was refused.
  /// With `pose` (the estimate now), the run is prepared from it as activation will (start pose
  /// prepended, velocities derived) and refused if it is not reachable: it does not start at the
  /// pose (first point at t = 0), or some segment is faster than max_speed_rad_s. Activation checks
  /// the same again from the pose it then sees (refused there = kRefused).
  const char* set_trajectory(const JointTrajectory& t, const core::JointVector* pose = nullptr) noexcept;

  void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept override;
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  [[nodiscard]] const char* name() const noexcept override { return "joint trajectory"; }

  /// The reference of the last update [rad] (theta_d(t)).
  [[nodiscard]] const core::JointVector& reference() const noexcept { return theta_d_; }

 private:
  enum class Phase : std::uint8_t { kEmpty, kLoaded, kRunning, kCancelling, kHolding, kRefused };
  ControlOutput hold(ControllerStatus s, const char* reason) noexcept;
  /// `run` from `in` and the pose: nullptr or the reason it is not reachable.
  const char* prepare_run(const JointTrajectory& in, const core::JointVector& pose,
                          JointTrajectory& run) const noexcept;

  TrajectorySettings s_;
  bool settings_ok_ = false;
  JointTrajectory loaded_;   // as given by set_trajectory
  JointTrajectory run_;      // as run: possibly with the activation pose prepended
  JointTrajectory scratch_;  // set_trajectory's reachability check from a given pose
  Phase phase_ = Phase::kEmpty;
  std::int64_t t0_ns_ = 0;
  std::array<core::Pid, 3> pid_;
  core::JointVector theta_d_ = core::JointVector::Zero();
  Eigen::Vector3d last_omega_ = Eigen::Vector3d::Zero();  // the last demand, for the cancel ramp
  Eigen::Vector3d omega_unused_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d cancel_v0_ = Eigen::Vector3d::Zero();
  double cancel_t0_s_ = 0.0;
  double cancel_T_s_ = 0.0;
  ControllerStatus hold_status_ = ControllerStatus::kIdle;
  const char* hold_reason_ = "no trajectory";
};

}  // namespace exc::control
