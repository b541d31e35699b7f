// Cartesian-space teleoperation of Section IV-B, Eq. (14):
//   omega'(t) = omega_d(t) + pid(theta_j + sum_{i=j+1..t} omega_d(i-1) (t_i - t_(i-1)), theta_t)
// The operator commands the stick-end velocity (xdot, zdot [m/s], S0) and the bucket angle rate
// Thetadot [rad/s] (Eq. 4's task vector); omega_d is that through a damped least-squares inverse of
// Eq. (3)'s Jacobian, the joint reference integrates omega_d and is re-anchored to the measured
// pose (j = t) every reanchor_period_s, as the paper does to drop the accumulated error.
//
// Near singular poses (|sin theta_2| < singular_threshold: arm stretched or folded) the inverse is
// damped, omega_d = J^T (J J^T + lambda^2 I)^-1 v with lambda^2 = lambda_max^2 (1 - (s / s0)^2), so
// the joint speeds stay bounded and the tip slows smoothly in the direction that cannot be reached,
// instead of stopping dead (the undamped inverse of exc/core/arm_model.hpp refuses there).
// Near a soft joint limit (within limit_band_rad, moving towards it) the whole omega_d is scaled by
// one factor, smoothly from 1 down to limit_floor, so the tip keeps its direction while it slows;
// the limits stage of the mode manager then stops that joint at its limit.
//
// Statuses: kIdle "no tip velocity commanded" (reference anchored every cycle, zero demand);
// kOk "tracking", "slowed near a singular pose", "slowed near a joint limit".
//
// activate() / update() allocation-, lock- and exception-free; fixed-size state; not thread-safe.
#pragma once

#include <array>

#include "exc/control/controller.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/core/pid.hpp"

namespace exc::core {
struct MachineConfig;
}

namespace exc::control {

struct CartesianTeleopSettings {
  /// Full-scale task velocity for axes = +/-1: xdot, zdot [m/s], Thetadot [rad/s].
  Eigen::Vector3d max_task_velocity{0.5, 0.5, 0.8};
  bool from_axes = true;           ///< command from ControllerCommand::axes (else task_velocity)
  double axis_deadband = 0.02;     ///< |axis| below this is zero; the rest rescaled to [0, 1]
  double reanchor_period_s = 1.0;  ///< j = t every this long [s]
  /// What a re-anchoring keeps of the tip's error against the integrated command [m, m, rad]
  /// (x, z of the stick end, Theta); 0 = the paper's j = t, which drops it all (see above).
  Eigen::Vector3d reanchor_keep{0.05, 0.05, 0.05};
  double singular_threshold = 0.25;  ///< s0: |sin theta_2| below which damping starts [1]
  double damping_max_m = 0.5;        ///< lambda_max: damping at the singular pose [m]
  core::JointLimits joints;          ///< soft joint limits the slow-down looks at [rad]
  double limit_band_rad = 0.15;      ///< slow-down band before a soft joint limit [rad]
  double limit_floor = 0.3;          ///< slowest scale at a limit [1], > 0: never dead stop
  /// Hold instead of reversing [s], in [0, 10] (reversal_guard.hpp): a joint ahead of its moving
  /// reference stops and waits for it while the reference reaches it within this time. 0 = off,
  /// the default: on the rectangle (exc-bench teleop, four commissioned plants) 0.5 s gave a mean
  /// tip error of 0.0185 / 0.0167 / 0.0175 / 0.0157 m against 0.0158 / 0.0164 / 0.0178 / 0.0172
  /// without: no better overall (the operator's reference, re-anchored every second, rarely leaves
  /// a joint ahead of it for long, unlike a planned trajectory's).
  double reversal_wait_s = 0.0;
  /// Eq. (14)'s position PID per joint: error [rad] -> velocity correction [rad/s]; kp [1/s],
  /// ki [1/s^2], kd [1], output clamp [rad/s].
  std::array<core::PidGains, 3> position{
      {{2.5, 0.0, 0.0, -0.3, 0.3, core::AntiWindup::kConditionalIntegration, 0.0},
       {2.5, 0.0, 0.0, -0.3, 0.3, core::AntiWindup::kConditionalIntegration, 0.0},
       {2.5, 0.0, 0.0, -0.4, 0.4, core::AntiWindup::kConditionalIntegration, 0.0}}};
};

[[nodiscard]] const char* validate(const CartesianTeleopSettings& s) noexcept;

/// Cartesian teleop's settings from a loaded machine file: gains.cartesian (Eq. 14's position
/// feedback) and the soft joint limits its slow-down looks at. Start-up only.
[[nodiscard]] CartesianTeleopSettings cartesian_teleop_settings_from(const core::MachineConfig& m) noexcept;

/// omega = J^T (J J^T + lambda^2 I)^-1 v with the variable damping above (Eq. 3 Jacobian).
[[nodiscard]] Eigen::Vector3d damped_joint_velocity(const core::ArmParameters& arm,
                                                    const core::JointVector& theta,
                                                    const Eigen::Vector3d& task_velocity,
                                                    double singular_threshold, double damping_max_m) noexcept;

class CartesianTeleopController final : public Controller {
 public:
  CartesianTeleopController(const core::ArmParameters& arm, const CartesianTeleopSettings& s = {}) noexcept;

  void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept override;
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  [[nodiscard]] const char* name() const noexcept override { return "cartesian teleop"; }

  [[nodiscard]] const core::JointVector& reference() const noexcept { return theta_ref_; }
  /// The integrated commanded task vector: stick end x, z [m], Theta [rad].
  [[nodiscard]] const Eigen::Vector3d& task_reference() const noexcept { return task_ref_; }
  [[nodiscard]] int reanchor_count() const noexcept { return reanchors_; }
  /// The last omega_d before feedback [rad/s].
  [[nodiscard]] const Eigen::Vector3d& omega_desired() const noexcept { return omega_d_; }

 private:
  /// j = t at the pose; with keep, the task error (bounded by reanchor_keep) is kept.
  void anchor(const core::JointVector& theta, std::int64_t time_ns, bool keep) noexcept;

  core::ArmParameters arm_;
  CartesianTeleopSettings s_;
  bool ok_ = false;
  std::array<core::Pid, 3> pid_;
  core::JointVector theta_ref_ = core::JointVector::Zero();
  Eigen::Vector3d task_ref_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d task_v_ = Eigen::Vector3d::Zero();   // J omega_d of the last cycle (Eq. 4)
  Eigen::Vector3d omega_d_ = Eigen::Vector3d::Zero();  // omega_d(i - 1) of Eq. (14)
  std::int64_t anchor_ns_ = 0;
  int reanchors_ = 0;
};

/// Bucket locking of Section IV-C, Eq. (15), as an overlay on the bucket joint under joint
/// teleop, Cartesian teleop and tasks:
///   omega'_bu = omega_bar_bo + omega_bar_st + pid(theta_bu(i) + dtheta_bo + dtheta_st, theta_bu)
/// The paper prints minus signs: they belong to its own theta_3 convention (its Eq. (1), third
/// line). In ours (docs/FRAMES.md), Eq. (3)'s third row Thetadot = -omega_1 - omega_2 + omega_3
/// gives plus: keeping Theta fixed needs omega_3 = omega_1 + omega_2, and theta_3 has to follow the
/// boom and stick changes since the lock. omega_bar_bo, omega_bar_st are the boom and stick
/// velocity demands of this cycle (the feedforward that answers the operator at once); the PID on
/// the angle removes what has accumulated.
/// lock() takes the current bucket angle to the horizontal; a re-lock takes the new current one.
struct BucketLockSettings {
  /// error [rad] -> bucket velocity correction [rad/s]; kp [1/s], ki [1/s^2], kd [1], clamp [rad/s].
  core::PidGains pid{3.0, 0.3, 0.0, -0.8, 0.8, core::AntiWindup::kConditionalIntegration, 0.0};
  bool feedforward = true;  ///< use omega_bar_bo + omega_bar_st (false: position feedback only)
};

/// The bucket lock's settings from a loaded machine file: gains.bucket_lock (Eq. 15). Start-up only.
[[nodiscard]] BucketLockSettings bucket_lock_settings_from(const core::MachineConfig& m) noexcept;

class BucketLock {
 public:
  explicit BucketLock(const BucketLockSettings& s = {}) noexcept;

  void lock(const core::JointVector& theta) noexcept;
  void unlock() noexcept { locked_ = false; }
  [[nodiscard]] bool locked() const noexcept { return locked_; }
  /// Theta held [rad] (valid while locked).
  [[nodiscard]] double locked_bucket_angle() const noexcept { return core::bucket_angle(theta_i_); }
  /// Eq. (15)'s bucket joint target for the current boom and stick angles [rad].
  [[nodiscard]] double target(const core::JointVector& theta) const noexcept;
  /// Bucket joint velocity demand [rad/s]; 0 when unlocked.
  [[nodiscard]] double update(const core::JointVector& theta, double omega_boom, double omega_stick,
                              double dt_s) noexcept;

 private:
  BucketLockSettings s_;
  core::Pid pid_;
  bool locked_ = false;
  core::JointVector theta_i_ = core::JointVector::Zero();  // the pose at the lock, time i
};

}  // namespace exc::control
