#include "exc/control/cartesian_teleop.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "exc/control/reversal_guard.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

double smoothstep(double x) noexcept {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double deadbanded(double a, double db) noexcept {
  if (!std::isfinite(a)) return 0.0;
  a = std::clamp(a, -1.0, 1.0);
  if (std::abs(a) <= db) return 0.0;
  return std::copysign((std::abs(a) - db) / (1.0 - db), a);
}

}  // namespace

CartesianTeleopSettings cartesian_teleop_settings_from(const core::MachineConfig& m) noexcept {
  CartesianTeleopSettings s;
  s.joints = m.limits.joints;
  s.position = m.gains.cartesian;
  return s;
}

BucketLockSettings bucket_lock_settings_from(const core::MachineConfig& m) noexcept {
  BucketLockSettings s;
  s.pid = m.gains.bucket_lock;
  return s;
}

const char* validate(const CartesianTeleopSettings& s) noexcept {
  if (!s.max_task_velocity.allFinite() || !(s.max_task_velocity.array() > 0.0).all()) {
    return "cartesian teleop: max_task_velocity must be > 0";
  }
  if (!(s.axis_deadband >= 0.0 && s.axis_deadband < 1.0)) return "cartesian teleop: axis_deadband in [0, 1)";
  if (!(std::isfinite(s.reanchor_period_s) && s.reanchor_period_s > 0.0)) {
    return "cartesian teleop: reanchor_period_s must be > 0";
  }
  if (!s.reanchor_keep.allFinite() || !(s.reanchor_keep.array() >= 0.0).all()) {
    return "cartesian teleop: reanchor_keep must be >= 0";
  }
  if (!(s.singular_threshold > 0.0 && s.singular_threshold <= 1.0)) {
    return "cartesian teleop: singular_threshold in (0, 1]";
  }
  if (!(std::isfinite(s.damping_max_m) && s.damping_max_m >= 0.0))
    return "cartesian teleop: damping_max_m >= 0";
  if (!(std::isfinite(s.limit_band_rad) && s.limit_band_rad > 0.0))
    return "cartesian teleop: limit_band_rad > 0";
  if (!(s.limit_floor > 0.0 && s.limit_floor <= 1.0)) return "cartesian teleop: limit_floor in (0, 1]";
  if (!(std::isfinite(s.reversal_wait_s) && s.reversal_wait_s >= 0.0 && s.reversal_wait_s <= 10.0)) {
    return "cartesian teleop: reversal_wait_s in [0, 10]";
  }
  for (const core::PidGains& g : s.position) {
    if (core::validate(g) != nullptr) return "cartesian teleop: position pid gains invalid";
  }
  return nullptr;
}

Eigen::Vector3d damped_joint_velocity(const core::ArmParameters& arm, const core::JointVector& theta,
                                      const Eigen::Vector3d& task_velocity, double singular_threshold,
                                      double damping_max_m) noexcept {
  const Eigen::Matrix3d j = core::jacobian(arm, theta);  // Eq. (3)
  const double s = core::singularity_measure(theta);
  const double r = s / singular_threshold;
  const double lambda2 = r < 1.0 ? damping_max_m * damping_max_m * (1.0 - r * r) : 0.0;
  // Damped least squares (Nakamura & Hanafusa; Chiaverini's variable damping): exact inverse away
  // from the singularity, bounded joint speeds at it. Fixed 3x3: closed-form inverse, no allocation.
  const Eigen::Matrix3d a = j * j.transpose() + lambda2 * Eigen::Matrix3d::Identity();
  if (!(std::abs(a.determinant()) > 1e-12)) return Eigen::Vector3d::Zero();
  return j.transpose() * (a.inverse() * task_velocity);
}

CartesianTeleopController::CartesianTeleopController(const core::ArmParameters& arm,
                                                     const CartesianTeleopSettings& s) noexcept
    : arm_(arm), s_(s), ok_(validate(s) == nullptr) {
  for (std::size_t j = 0; j < 3; ++j) {
    if (ok_) (void)pid_[j].set_gains(s_.position[j]);
  }
}

namespace {

// The task vector of Eq. (4): stick end (x, z) [m], bucket angle Theta [rad].
Eigen::Vector3d task_vector(const core::ArmParameters& arm, const core::JointVector& theta) noexcept {
  const Eigen::Vector2d g = core::stick_end_position(arm, theta);
  return {g.x(), g.y(), core::bucket_angle(theta)};
}

}  // namespace

void CartesianTeleopController::anchor(const core::JointVector& theta, std::int64_t time_ns,
                                       bool keep) noexcept {
  const Eigen::Vector3d x = task_vector(arm_, theta);
  theta_ref_ = theta;  // j = t
  anchor_ns_ = time_ns;
  if (!keep) {
    task_ref_ = x;
    for (core::Pid& p : pid_) p.reset();
    return;
  }
  // Keep the tracking error, bounded (the reference never runs further than reanchor_keep ahead
  // of the tip), as a joint offset through the same damped inverse as the command. The PIDs keep
  // their state: the error they act on is continuous across the re-anchoring (up to the drift).
  const Eigen::Vector3d e = (task_ref_ - x).cwiseMax(-s_.reanchor_keep).cwiseMin(s_.reanchor_keep);
  task_ref_ = x + e;
  const Eigen::Vector3d dtheta =
      damped_joint_velocity(arm_, theta, e, s_.singular_threshold, s_.damping_max_m);
  if (dtheta.allFinite()) theta_ref_ += dtheta;
}

void CartesianTeleopController::activate(const core::EstimatedState& estimate,
                                         std::int64_t time_ns) noexcept {
  anchor(estimate.theta, time_ns, false);
  omega_d_.setZero();
  task_v_.setZero();
  reanchors_ = 0;
}

ControlOutput CartesianTeleopController::update(const ControlInput& in) noexcept {
  ControlOutput out;
  if (!ok_) {
    out.status = ControllerStatus::kRefused;
    out.reason = "cartesian teleop: settings invalid";
    return out;
  }
  if (in.estimate == nullptr || !(in.dt_s > 0.0)) {
    out.status = ControllerStatus::kRefused;
    out.reason = "no estimate";
    return out;
  }
  const core::JointVector& theta = in.estimate->theta;
  Eigen::Vector3d v = in.command.task_velocity;
  if (s_.from_axes) {
    for (int i = 0; i < 3; ++i) {
      v[i] = deadbanded(in.command.axes[static_cast<std::size_t>(i)], s_.axis_deadband) *
             s_.max_task_velocity[i];
    }
  }
  if (!v.allFinite()) v.setZero();
  // Eq. (14)'s reference integrates the previous cycle's omega_d over this cycle's period; the
  // task reference the task velocity that omega_d stood for (Eq. 4 at the pose it was made at).
  task_ref_ += task_v_ * in.dt_s;
  theta_ref_ += omega_d_ * in.dt_s;
  if (v.isZero(0.0)) {
    // The operator let go: stand still where the arm is (no pull back to an old reference).
    anchor(theta, in.time_ns, false);
    omega_d_.setZero();
    task_v_.setZero();
    out.status = ControllerStatus::kIdle;
    out.reason = "no tip velocity commanded";
    return out;
  }
  if (static_cast<double>(in.time_ns - anchor_ns_) * 1e-9 >= s_.reanchor_period_s) {
    anchor(theta, in.time_ns, true);
    ++reanchors_;
  }
  Eigen::Vector3d w = damped_joint_velocity(arm_, theta, v, s_.singular_threshold, s_.damping_max_m);
  const char* reason =
      core::singularity_measure(theta) < s_.singular_threshold ? "slowed near a singular pose" : "tracking";
  // One common factor for the joints heading into a soft limit: the tip keeps its direction.
  double f = 1.0;
  for (int j = 0; j < 3; ++j) {
    const double d =
        w[j] > 0.0 ? s_.joints.upper[j] - theta[j] : (w[j] < 0.0 ? theta[j] - s_.joints.lower[j] : 1e9);
    const double fj = s_.limit_floor + (1.0 - s_.limit_floor) * smoothstep(d / s_.limit_band_rad);
    f = std::min(f, fj);
  }
  if (f < 1.0) {
    w *= f;
    reason = "slowed near a joint limit";
  }
  omega_d_ = w;
  task_v_ = core::task_velocity(arm_, theta, w);
  for (int j = 0; j < 3; ++j) {
    const auto js = static_cast<std::size_t>(j);
    const double e = theta_ref_[j] - theta[j];
    // A joint ahead of its moving reference waits for it instead of reversing (reversal_guard.hpp).
    (void)pid_[js].set_gains(hold_not_reverse(s_.position[js], w[j], e, s_.reversal_wait_s));
    out.omega[j] = w[j] + pid_[js].update(e, in.dt_s);  // Eq. (14)
  }
  out.status = ControllerStatus::kOk;
  out.reason = reason;
  return out;
}

// ---- bucket lock, Eq. (15) --------------------------------------------------------------------

BucketLock::BucketLock(const BucketLockSettings& s) noexcept : s_(s), pid_(s.pid) {}

void BucketLock::lock(const core::JointVector& theta) noexcept {
  theta_i_ = theta;
  pid_.reset();
  locked_ = true;
}

double BucketLock::target(const core::JointVector& theta) const noexcept {
  // Eq. (15) in our theta_3 convention: theta_bu(i) + dtheta_bo(t) + dtheta_st(t).
  return theta_i_[2] + (theta[0] - theta_i_[0]) + (theta[1] - theta_i_[1]);
}

double BucketLock::update(const core::JointVector& theta, double omega_boom, double omega_stick,
                          double dt_s) noexcept {
  if (!locked_ || !theta.allFinite()) return 0.0;
  const double ff = s_.feedforward && std::isfinite(omega_boom) && std::isfinite(omega_stick)
                        ? omega_boom + omega_stick
                        : 0.0;
  return ff + pid_.update(target(theta) - theta[2], dt_s);  // Eq. (15)
}

}  // namespace exc::control
