#include "exc/control/mode_manager.hpp"

#include <algorithm>
#include <cmath>

namespace exc::control {
namespace {

TaskControllerSettings task_settings(const ModeManagerSettings& s) noexcept {
  TaskControllerSettings t = s.task;
  t.joints = s.limits.joints;  // one set of soft limits: the machine file's
  return t;
}

// As JointTeleop: where the model predicts no motion for a non-zero duty (dead-zone edge), a token
// rate of the duty's sign lets the limits still stop a duty pointing into a limit.
double judged_rate(const core::JointModel& m, double theta, double duty) noexcept {
  if (duty == 0.0) return 0.0;
  const double w = m.velocity(theta, duty);
  if (w * duty > 0.0) return w;
  return std::copysign(1e-6, duty);
}

// The models with v_n^-1 tabulated (core::JointModel::prepare_inverse): every controller the
// manager owns gets this copy, so the loop's feedforward and linearisation are a table search.
core::JointModels prepared(core::JointModels models) noexcept {
  for (core::JointModel& m : models) m.prepare_inverse();
  return models;
}

}  // namespace

const char* to_string(ControllerStatus s) noexcept {
  switch (s) {
    case ControllerStatus::kOk:
      return "ok";
    case ControllerStatus::kFinished:
      return "finished";
    case ControllerStatus::kToleranceViolated:
      return "tolerance violated";
    case ControllerStatus::kRefused:
      return "refused";
    case ControllerStatus::kIdle:
      return "idle";
  }
  return "unknown";
}

const char* to_string(Lifecycle l) noexcept {
  switch (l) {
    case Lifecycle::kUnconfigured:
      return "unconfigured";
    case Lifecycle::kInactive:
      return "inactive";
    case Lifecycle::kActive:
      return "active";
  }
  return "unknown";
}

const char* to_string(ControlChain c) noexcept {
  switch (c) {
    case ControlChain::kVelocityStage:
      return "limits -> velocity stage -> PWM";
    case ControlChain::kDutyOrVelocity:
      return "limits -> (velocity stage or open-loop duty) -> PWM";
  }
  return "unknown";
}

namespace {
constexpr bool registry_in_kind_order() noexcept {
  for (std::size_t i = 0; i < kControllers.size(); ++i) {
    if (static_cast<std::size_t>(kControllers[i].kind) != i) return false;
  }
  return true;
}
static_assert(registry_in_kind_order(), "kControllers: one row per ControllerKind, in its order");
}  // namespace

const char* to_string(ControllerKind k) noexcept {
  const auto i = static_cast<std::size_t>(k);
  return i < kControllers.size() ? kControllers[i].name : "unknown";
}

ControllerKind controller_for(Mode m) noexcept {
  if (m == Mode::kNeutral) return ControllerKind::kNone;
  for (const ControllerEntry& e : kControllers) {
    if (e.mode == m) return e.kind;
  }
  return ControllerKind::kNone;
}

std::uint32_t drivable_modes() noexcept {
  std::uint32_t mask = 0;
  for (const ControllerEntry& e : kControllers) {
    if (e.mode != Mode::kNeutral) mask |= 1u << static_cast<unsigned>(e.mode);
  }
  return mask;
}

const char* validate(const ModeManagerSettings& s) noexcept {
  if (const char* e = validate(s.limits)) return e;
  if (const char* e = validate(s.velocity)) return e;
  if (const char* e = validate(s.cartesian)) return e;
  if (const char* e = validate(s.trajectory)) return e;
  if (const char* e = validate(s.task)) return e;
  if (core::validate(s.bucket_lock.pid) != nullptr) return "bucket lock: pid gains invalid";
  if (const char* e = validate(s.sweep)) return e;
  if (!(s.joint_teleop.axis_deadband >= 0.0 && s.joint_teleop.axis_deadband < 1.0)) {
    return "joint teleop: axis_deadband in [0, 1)";
  }
  return nullptr;
}

ModeManager::ModeManager(const core::JointModels& models, const core::ArmParameters& arm,
                         const ModeManagerSettings& settings) noexcept
    : models_(prepared(models)),
      arm_(arm),
      s_(settings),
      config_error_(validate(settings)),
      joint_teleop_(models_, settings.joint_teleop, settings.joint_teleop_closed_loop),
      cartesian_(arm, settings.cartesian),
      trajectory_(settings.trajectory),
      sweep_(models_, settings.limits, settings.sweep),
      dig_grade_(arm, task_settings(settings)),
      bucket_lock_(settings.bucket_lock),
      velocity_(models_, settings.velocity) {
  // Configure every registered controller once; a refusal is the manager's configuration error
  // (every cycle neutral, kRefused), as an invalid setting is.
  for (const ControllerEntry& e : kControllers) {
    Controller* c = controller(e.kind);
    if (c == nullptr) continue;
    const char* err = c->configure();
    lifecycle_[static_cast<std::size_t>(e.kind)] =
        err == nullptr ? Lifecycle::kInactive : Lifecycle::kUnconfigured;
    if (err != nullptr && config_error_ == nullptr) config_error_ = err;
  }
}

Lifecycle ModeManager::lifecycle(ControllerKind k) const noexcept {
  const auto i = static_cast<std::size_t>(k);
  return i < lifecycle_.size() ? lifecycle_[i] : Lifecycle::kUnconfigured;
}

void ModeManager::switch_to(ControllerKind k, const core::EstimatedState* est,
                            std::int64_t time_ns) noexcept {
  if (active_ != ControllerKind::kNone) {
    if (Controller* out = controller(active_)) out->deactivate();
    lifecycle_[static_cast<std::size_t>(active_)] = Lifecycle::kInactive;
  }
  active_ = ControllerKind::kNone;
  Controller* in = controller(k);
  if (in == nullptr || est == nullptr || lifecycle(k) == Lifecycle::kUnconfigured) return;
  in->activate(*est, time_ns);
  active_ = k;
  lifecycle_[static_cast<std::size_t>(k)] = Lifecycle::kActive;
}

void ModeManager::set_velocity_mode(VelocityControlMode mode) noexcept {
  s_.velocity.mode = mode;
  velocity_ = JointVelocityController(models_, s_.velocity);
}

void ModeManager::set_velocity_adaptation(bool on) noexcept {
  for (JointVelocityGains& g : s_.velocity.joint) g.adapt.enabled = on;
  velocity_ = JointVelocityController(models_, s_.velocity);
}

const char* ModeManager::load_trajectory(const JointTrajectory& t, const core::JointVector* pose) noexcept {
  const char* err = trajectory_.set_trajectory(t, pose);
  // A new trajectory while one runs: re-activate next cycle (a bumpless take-over).
  if (err == nullptr && active_ == ControllerKind::kTrajectory) switch_to(ControllerKind::kNone, nullptr, 0);
  return err;
}

const char* ModeManager::load_sweep(const CalibrationSweep& s, double theta_now_rad) noexcept {
  const char* err = sweep_.set_sweep(s, theta_now_rad);
  // A new run while one is active: re-activate next cycle, anchoring it at the pose of then.
  if (err == nullptr && active_ == ControllerKind::kCalibrationSweep)
    switch_to(ControllerKind::kNone, nullptr, 0);
  return err;
}

const char* ModeManager::load_task_plan(const TaskPlan& p) noexcept {
  const char* err = dig_grade_.load(p);
  if (err == nullptr && (active_ == ControllerKind::kDig || active_ == ControllerKind::kGrade)) {
    switch_to(ControllerKind::kNone, nullptr, 0);
  }
  return err;
}

const Controller* ModeManager::controller(ControllerKind k) const noexcept {
  return const_cast<ModeManager*>(this)->controller(k);
}

Controller* ModeManager::controller(ControllerKind k) noexcept {
  switch (k) {
    case ControllerKind::kJointTeleop:
      return &joint_teleop_;
    case ControllerKind::kJointVelocity:
      return &joint_velocity_;
    case ControllerKind::kCartesianTeleop:
      return &cartesian_;
    case ControllerKind::kTrajectory:
      return &trajectory_;
    case ControllerKind::kCalibrationSweep:
      return &sweep_;
    case ControllerKind::kDig:
    case ControllerKind::kGrade:
      return &dig_grade_;
    default:
      return nullptr;
  }
}

void ModeManager::neutral(ModeManagerOutput& out, const char* reason) noexcept {
  switch_to(ControllerKind::kNone, nullptr, 0);
  bucket_lock_.unlock();
  velocity_.reset();
  prev_duty_ = {0.0, 0.0, 0.0};
  prev_kind_ = {DemandKind::kDuty, DemandKind::kDuty, DemandKind::kDuty};
  limit_stopped_ = {};
  out.reason = reason;
}

// Step 1 of update(): every reason not to drive (each neutral with its reason), the switch of the
// active controller, its demand and the check of its declared chain. False: neutral, `out` says why.
bool ModeManager::run_active_controller(const ModeManagerInput& in, bool lock_wanted, ModeManagerOutput& out,
                                        ControlOutput& co) noexcept {
  if (config_error_ != nullptr) {
    neutral(out, config_error_);
    out.status = ControllerStatus::kRefused;
    return false;
  }
  if (!in.motion_allowed || in.kind == ControllerKind::kNone) {
    neutral(out, "neutral");
    return false;
  }
  const ControlInput& c = in.control;
  const core::EstimatedState* est = c.estimate;
  if (est == nullptr || !est->valid || !est->theta.allFinite() || !est->omega.allFinite() ||
      !(c.dt_s > 0.0) || !std::isfinite(c.dt_s)) {
    neutral(out, "no valid estimate or period");
    out.status = ControllerStatus::kRefused;
    return false;
  }
  Controller* ctl = controller(in.kind);
  if (ctl == nullptr) {
    neutral(out, "no controller for this kind");
    out.status = ControllerStatus::kRefused;
    return false;
  }
  if (in.kind != active_) {
    switch_to(in.kind, est, c.time_ns);
    if (active_ != in.kind) {
      neutral(out, "controller not configured");
      out.status = ControllerStatus::kRefused;
      return false;
    }
    out.switched = true;
  }
  // A controller whose bucket the lock takes over judges no tolerance on it (a trajectory with the
  // lock on still tracks boom and stick and ends on their goal).
  ControlInput ci = c;
  ci.command.bucket_locked = lock_wanted;
  co = ctl->update(ci);
  // The chain is the controller's declaration: a duty from a controller that declared only the
  // velocity stage would bypass the stage it said it feeds.
  if (ctl->output_chain() == ControlChain::kVelocityStage) {
    for (DemandKind k : co.kind) {
      if (k != DemandKind::kVelocity) {
        neutral(out, "a duty from a controller whose chain is the velocity stage");
        out.status = ControllerStatus::kRefused;
        return false;
      }
    }
  }
  return true;
}

// Step 2: the velocity each joint is asked for, with the bucket lock's overlay (Eq. 15), which
// turns the bucket's demand into a velocity (co.kind[2]).
Eigen::Vector3d ModeManager::velocity_demand(ControlOutput& co, const core::EstimatedState& est,
                                             bool lock_wanted, bool lock_rising, double dt_s) noexcept {
  const core::JointVector& theta = est.theta;
  // Bucket lock overlay, Eq. (15). A rising edge (or the first allowed cycle with the switch on)
  // locks at the current bucket angle.
  if (!lock_wanted) {
    bucket_lock_.unlock();
  } else if (lock_rising || !bucket_lock_.locked()) {
    bucket_lock_.lock(theta);
  }
  // The velocity each joint is asked for (a duty counts with its Eq. (9) velocity).
  Eigen::Vector3d omega;
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    omega[j] = co.kind[k] == DemandKind::kDuty ? judged_rate(models_[k], theta[j], co.duty[k]) : co.omega[j];
  }
  const bool task_stopped =
      co.status == ControllerStatus::kToleranceViolated || co.status == ControllerStatus::kRefused;
  if (bucket_lock_.locked() && !task_stopped) {
    // The boom and stick demands are the feedforward omega_bar_bo, omega_bar_st. A joint driven
    // by a duty (open-loop joint teleop) has no velocity demand: its estimated velocity is the
    // motion the bucket must counter (Eq. (9) at that duty is only as good as the joint model, and
    // a nominal one can be off by a factor of four).
    const double w_bo = co.kind[0] == DemandKind::kDuty ? est.omega[0] : co.omega[0];
    const double w_st = co.kind[1] == DemandKind::kDuty ? est.omega[1] : co.omega[1];
    co.kind[2] = DemandKind::kVelocity;
    omega[2] = bucket_lock_.update(theta, w_bo, w_st, dt_s);
  }
  return omega;
}

// Step 3: the joint, velocity and workspace limits, once, on whichever controller's demand, with
// the soft-limit stop held while the demand still points into the limit.
LimitResult ModeManager::limit_demand(const core::JointVector& theta, const Eigen::Vector3d& omega,
                                      const Eigen::Vector3d& omega_est) noexcept {
  // Limits, once, on the velocity demand of whichever controller is active.
  // The e-fence judges the approach by the estimated velocity too: the demand is not what a joint
  // with an imperfect model obtains, and the valves carry the arm on after the demand drops.
  LimitResult lim = limit_joint_velocity(arm_, s_.limits, theta, omega, omega_est);
  // A joint the soft limit has stopped towards it stays stopped while its demand still points that
  // way: the next approach starts when the operator (or task) lets go or turns away. Without this a
  // joint whose model is off at small duties rings back from the stop, is let in again at the speed
  // the band allows at rest, obtains two or three times that, and runs over (measured on the
  // commissioned ze205e's boom: test/daemon/soft_limit_test.cpp).
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    for (std::size_t side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      if (!(omega[j] * sign > 0.0)) {
        limit_stopped_[k][side] = false;  // released or turned away
        continue;
      }
      if (limit_stopped_[k][side]) {
        lim.omega[j] = 0.0;
        lim.active |= side == 0 ? limit_bit::joint_lower(j) : limit_bit::joint_upper(j);
      } else if (lim.omega[j] == 0.0 &&
                 (lim.active & (side == 0 ? limit_bit::joint_lower(j) : limit_bit::joint_upper(j))) != 0u) {
        limit_stopped_[k][side] = true;
      }
    }
  }
  return lim;
}

// Step 4: the velocity stage (JointVelocityController) on the joints whose demand is a velocity,
// taken over bumplessly from a duty.
void ModeManager::run_velocity_stage(const ControlOutput& co, const LimitResult& lim,
                                     const core::EstimatedState& est, double dt_s,
                                     ModeManagerOutput& out) noexcept {
  const core::JointVector& theta = est.theta;
  Eigen::Vector3d stage_demand = Eigen::Vector3d::Zero();
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (co.kind[k] == DemandKind::kVelocity) {
      stage_demand[j] = lim.omega[j];
      // Bumpless take-over of a joint that was moving under another controller or open loop.
      if ((out.switched || prev_kind_[k] == DemandKind::kDuty) && prev_duty_[k] != 0.0) {
        velocity_.bumpless(j, prev_duty_[k], theta[j], lim.omega[j]);
      }
    }
  }
  // The boom's play inverse serves the slow level passes (grade, lines); in Cartesian teleop it
  // costs tip accuracy (JointVelocityController::set_play_inverse).
  velocity_.set_play_inverse(active_ != ControllerKind::kCartesianTeleop);
  out.velocity = velocity_.update(stage_demand, theta, est.omega, dt_s);
}

// Step 5: the PWM duty per joint: the velocity stage's, or the controller's own duty slowed (never
// reversed) by the limits.
void ModeManager::write_duties(const ControlOutput& co, const LimitResult& lim, const Eigen::Vector3d& omega,
                               ModeManagerOutput& out) noexcept {
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    double duty = 0.0;
    if (co.kind[k] == DemandKind::kVelocity) {
      duty = out.velocity.duty[k];
    } else if (co.duty[k] != 0.0 && lim.omega[j] != 0.0) {
      duty = co.duty[k];
      if (lim.omega[j] != omega[j]) {
        // Limits only slow (never reverse): at fixed theta omega is proportional to v_n (Eq. 9).
        const double ratio = std::clamp(lim.omega[j] / omega[j], 0.0, 1.0);
        const core::JointModel& m = models_[k];
        const double v = (duty > 0.0 ? m.positive : m.negative).v_n(std::abs(duty));
        duty = ratio > 0.0 && v > 0.0 ? m.duty_for_normalised_speed(std::copysign(ratio * v, duty)) : 0.0;
      }
    }
    out.duty[k] = std::isfinite(duty) ? std::clamp(duty, -1.0, 1.0) : 0.0;
    prev_duty_[k] = out.duty[k];
    prev_kind_[k] = co.kind[k];
  }
}

// The output chain in five steps, each a function of its own above so that this one reads as the
// chain: the active controller's demand, the bucket lock's overlay, the limits, the velocity stage,
// the duties.
ModeManagerOutput ModeManager::update(const ModeManagerInput& in) noexcept {
  ModeManagerOutput out;
  const ControlInput& c = in.control;
  // The lock switch does not apply where the task owns the bucket: a sweep's bucket runs are open
  // loop at constant duty, and a dig or grade plans its bucket (the curl, the grade's own locked
  // rake); overriding the plan would leave the cut to the operator's switch.
  const auto kind_index = static_cast<std::size_t>(in.kind);
  const bool lock_wanted =
      in.bucket_lock && kind_index < kControllers.size() && kControllers[kind_index].bucket_lock;
  const bool lock_rising = lock_wanted && !lock_request_prev_;
  lock_request_prev_ = lock_wanted;
  ControlOutput co;
  if (!run_active_controller(in, lock_wanted, out, co)) return out;
  const core::EstimatedState& est = *c.estimate;
  const Eigen::Vector3d omega = velocity_demand(co, est, lock_wanted, lock_rising, c.dt_s);
  out.omega_unlimited = omega;
  const LimitResult lim = limit_demand(est.theta, omega, est.omega);
  out.limits = lim.active;
  out.omega_demand = lim.omega;
  run_velocity_stage(co, lim, est, c.dt_s, out);
  write_duties(co, lim, omega, out);
  out.active = active_;
  out.status = co.status;
  out.reason = co.reason;
  out.progress = co.progress;
  out.bucket_locked = bucket_lock_.locked();
  return out;
}

}  // namespace exc::control
