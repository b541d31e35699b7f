#include "exc/control/joint_trajectory_controller.hpp"

#include <algorithm>
#include <cmath>

#include "exc/control/reversal_guard.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

const char* const kPathViolated[3] = {"path tolerance violated: boom", "path tolerance violated: stick",
                                      "path tolerance violated: bucket"};

bool finite_pos(const Eigen::Vector3d& v) noexcept {
  return v.allFinite() && (v.array() > 0.0).all();
}

// Cubic Hermite on (theta, omega) or, with accelerations, the quintic matching all three at both
// ends: position, velocity (and acceleration) are continuous across points.
void interpolate(const TrajectoryPoint& a, const TrajectoryPoint& b, bool quintic, double t,
                 core::JointVector& theta, Eigen::Vector3d& omega) noexcept {
  const double h = b.time_s - a.time_s;
  const double tau = std::clamp(t - a.time_s, 0.0, h);
  if (!quintic) {
    const double s = tau / h;
    const double s2 = s * s;
    const double s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
    theta = h00 * a.theta + h10 * h * a.omega + h01 * b.theta + h11 * h * b.omega;
    omega = (d00 * a.theta + d10 * h * a.omega + d01 * b.theta + d11 * h * b.omega) / h;
    return;
  }
  for (int j = 0; j < 3; ++j) {
    const double d = b.theta[j] - a.theta[j];
    const double w0 = a.omega[j], w1 = b.omega[j], a0 = a.accel[j], a1 = b.accel[j];
    const double c3 = (20 * d - (8 * w1 + 12 * w0) * h - (3 * a0 - a1) * h * h) / (2 * h * h * h);
    const double c4 = (-30 * d + (14 * w1 + 16 * w0) * h + (3 * a0 - 2 * a1) * h * h) / (2 * h * h * h * h);
    const double c5 = (12 * d - 6 * (w1 + w0) * h - (a0 - a1) * h * h) / (2 * h * h * h * h * h);
    const double x = tau;
    theta[j] = a.theta[j] + x * (w0 + x * (a0 / 2 + x * (c3 + x * (c4 + x * c5))));
    omega[j] = w0 + x * (a0 + x * (3 * c3 + x * (4 * c4 + x * 5 * c5)));
  }
}

}  // namespace

bool JointTrajectory::push(const TrajectoryPoint& p) noexcept {
  if (count >= kCapacity) return false;
  points[static_cast<std::size_t>(count++)] = p;
  return true;
}

void JointTrajectory::sample(double t_s, core::JointVector& theta, Eigen::Vector3d& omega) const noexcept {
  if (count <= 0) {
    theta.setZero();
    omega.setZero();
    return;
  }
  if (t_s <= points[0].time_s || count == 1) {
    theta = points[0].theta;
    omega = t_s < points[0].time_s ? Eigen::Vector3d::Zero() : points[0].omega;
    if (count == 1) omega.setZero();
    return;
  }
  const auto last = static_cast<std::size_t>(count - 1);
  if (t_s >= points[last].time_s) {
    theta = points[last].theta;
    omega.setZero();  // after the end the reference stands still
    return;
  }
  // First point later than t (times are strictly increasing: validate()).
  const auto* it = std::upper_bound(points.begin() + 1, points.begin() + count, t_s,
                                    [](double t, const TrajectoryPoint& p) { return t < p.time_s; });
  const auto i = static_cast<std::size_t>(it - points.begin());
  interpolate(points[i - 1], points[i], has_accel, t_s, theta, omega);
}

const char* validate(const JointTrajectory& t) noexcept {
  if (t.count < 1 || t.count > JointTrajectory::kCapacity) return "trajectory: no points or too many";
  for (int i = 0; i < t.count; ++i) {
    const TrajectoryPoint& p = t.points[static_cast<std::size_t>(i)];
    if (!std::isfinite(p.time_s) || !p.theta.allFinite() || !p.omega.allFinite() ||
        (t.has_accel && !p.accel.allFinite())) {
      return "trajectory: a non-finite time or value";
    }
    if (p.time_s < 0.0) return "trajectory: a negative point time";
    if (i > 0 && !(p.time_s > t.points[static_cast<std::size_t>(i - 1)].time_s)) {
      return "trajectory: point times must increase strictly";
    }
  }
  return nullptr;
}

void derive_velocities(JointTrajectory& t) noexcept {
  const int n = t.count;
  for (int i = 0; i < n; ++i) {
    TrajectoryPoint& p = t.points[static_cast<std::size_t>(i)];
    p.omega.setZero();
    if (i == 0 || i == n - 1) continue;  // at rest at both ends
    const TrajectoryPoint& a = t.points[static_cast<std::size_t>(i - 1)];
    const TrajectoryPoint& b = t.points[static_cast<std::size_t>(i + 1)];
    const double h0 = p.time_s - a.time_s, h1 = b.time_s - p.time_s;
    for (int j = 0; j < 3; ++j) {
      const double d0 = (p.theta[j] - a.theta[j]) / h0, d1 = (b.theta[j] - p.theta[j]) / h1;
      if (d0 * d1 <= 0.0) continue;  // a reversal or a stop: zero, no overshoot
      // Fritsch-Carlson's weighted harmonic mean: |omega| <= 3 min(|d0|, |d1|), monotone segments.
      p.omega[j] = 3.0 * (h0 + h1) / ((2.0 * h1 + h0) / d0 + (h1 + 2.0 * h0) / d1);
    }
  }
}

Eigen::Vector3d peak_speed(const JointTrajectory& t) noexcept {
  Eigen::Vector3d peak = Eigen::Vector3d::Zero();
  for (int i = 0; i < t.count; ++i) {
    peak = peak.cwiseMax(t.points[static_cast<std::size_t>(i)].omega.cwiseAbs());
  }
  for (int i = 1; i < t.count; ++i) {
    const TrajectoryPoint& a = t.points[static_cast<std::size_t>(i - 1)];
    const TrajectoryPoint& b = t.points[static_cast<std::size_t>(i)];
    if (t.has_accel) {
      core::JointVector th;
      Eigen::Vector3d w;
      for (int k = 1; k < 8; ++k) {
        interpolate(a, b, true, a.time_s + (b.time_s - a.time_s) * k / 8.0, th, w);
        peak = peak.cwiseMax(w.cwiseAbs());
      }
      continue;
    }
    // The cubic Hermite's velocity in s = tau / h is the quadratic q2 s^2 + q1 s + va, D the mean slope.
    const double h = b.time_s - a.time_s;
    for (int j = 0; j < 3; ++j) {
      const double D = (b.theta[j] - a.theta[j]) / h, va = a.omega[j], vb = b.omega[j];
      const double q2 = -6.0 * D + 3.0 * va + 3.0 * vb, q1 = 6.0 * D - 4.0 * va - 2.0 * vb;
      if (q2 == 0.0) continue;
      const double s = -q1 / (2.0 * q2);
      if (s > 0.0 && s < 1.0) peak[j] = std::max(peak[j], std::abs(va + s * (q1 + s * q2)));
    }
  }
  return peak;
}

TrajectorySettings trajectory_settings_from(const core::MachineConfig& m) noexcept {
  TrajectorySettings s;
  s.position = m.gains.trajectory;
  s.joints = m.limits.joints;
  s.max_speed_rad_s = m.limits.max_speed_rad_s;
  return s;
}

const char* validate(const TrajectorySettings& s) noexcept {
  for (const core::PidGains& g : s.position) {
    if (core::validate(g) != nullptr) return "trajectory: position pid gains invalid";
  }
  const TrajectoryTolerances& t = s.tolerances;
  if (!finite_pos(t.path_rad) || !finite_pos(t.goal_rad)) return "trajectory: tolerances must be > 0";
  if (!(std::isfinite(t.goal_time_s) && t.goal_time_s >= 0.0)) return "trajectory: goal_time_s must be >= 0";
  if (!finite_pos(s.max_decel_rad_s2)) return "trajectory: max_decel_rad_s2 must be > 0";
  if (!finite_pos(s.max_speed_rad_s)) return "trajectory: max_speed_rad_s must be > 0";
  if (!(std::isfinite(s.feedforward_lead_s) && s.feedforward_lead_s >= 0.0 && s.feedforward_lead_s <= 1.0)) {
    return "trajectory: feedforward_lead_s in [0, 1]";
  }
  if (!(std::isfinite(s.feedback_delay_s) && s.feedback_delay_s >= 0.0 && s.feedback_delay_s <= 1.0)) {
    return "trajectory: feedback_delay_s in [0, 1]";
  }
  if (!(std::isfinite(s.reversal_wait_s) && s.reversal_wait_s >= 0.0 && s.reversal_wait_s <= 10.0)) {
    return "trajectory: reversal_wait_s in [0, 10]";
  }
  return nullptr;
}

JointTrajectoryController::JointTrajectoryController(const TrajectorySettings& s) noexcept
    : s_(s), settings_ok_(validate(s) == nullptr) {
  for (std::size_t j = 0; j < 3; ++j) {
    if (settings_ok_) (void)pid_[j].set_gains(s_.position[j]);
  }
}

const char* JointTrajectoryController::set_trajectory(const JointTrajectory& t,
                                                      const core::JointVector* pose) noexcept {
  if (!settings_ok_) return "trajectory: settings invalid";
  if (const char* err = validate(t)) return err;
  for (int i = 0; i < t.count; ++i) {
    const TrajectoryPoint& p = t.points[static_cast<std::size_t>(i)];
    if (!core::within_limits(s_.joints, p.theta)) return "trajectory: a point outside the soft joint limits";
    if (!t.derive_velocities && (p.omega.cwiseAbs().array() > s_.max_speed_rad_s.array()).any()) {
      return "trajectory: a point faster than the joint speed limits";
    }
  }
  // Checked on a scratch copy: a refused trajectory leaves a running or loaded one as it was.
  if (pose != nullptr) {
    if (const char* err = prepare_run(t, *pose, scratch_)) return err;
  }
  loaded_ = t;
  phase_ = Phase::kLoaded;
  return nullptr;
}

const char* JointTrajectoryController::prepare_run(const JointTrajectory& in, const core::JointVector& pose,
                                                   JointTrajectory& run) const noexcept {
  run = in;
  if (run.points[0].time_s > 0.0) {
    // Start from where the arm is, at rest (ros2's joint_trajectory_controller does the same).
    if (run.count >= JointTrajectory::kCapacity) return "trajectory: full, no room for the start pose";
    for (int i = run.count; i > 0; --i) {
      run.points[static_cast<std::size_t>(i)] = run.points[static_cast<std::size_t>(i - 1)];
    }
    TrajectoryPoint start;
    start.theta = pose;
    run.points[0] = start;
    ++run.count;
  } else if (((run.points[0].theta - pose).cwiseAbs().array() > s_.tolerances.path_rad.array()).any()) {
    return "trajectory does not start at the current pose";
  }
  if (run.derive_velocities) derive_velocities(run);
  // Reachable: the interpolated speed (between the points too, and from the pose to the first
  // point) within what the joints may do; the limits stage would otherwise slow the arm off the
  // path and the path tolerance would abort it halfway.
  if ((peak_speed(run).array() > s_.max_speed_rad_s.array() * (1.0 + 1e-9)).any()) {
    return "trajectory: not reachable: faster than the joint speed limits";
  }
  return nullptr;
}

void JointTrajectoryController::activate(const core::EstimatedState& estimate,
                                         std::int64_t time_ns) noexcept {
  for (core::Pid& p : pid_) p.reset();
  t0_ns_ = time_ns;
  last_omega_.setZero();
  theta_d_ = estimate.theta;
  if (phase_ != Phase::kLoaded) {
    // Nothing (new) to run: a re-activation after a finished or aborted run must not replay it.
    hold_status_ = ControllerStatus::kRefused;
    hold_reason_ = "no trajectory";
    phase_ = Phase::kRefused;
    return;
  }
  if (const char* err = prepare_run(loaded_, estimate.theta, run_)) {
    hold_status_ = ControllerStatus::kRefused;
    hold_reason_ = err;
    phase_ = Phase::kRefused;
    return;
  }
  phase_ = Phase::kRunning;
}

ControlOutput JointTrajectoryController::hold(ControllerStatus s, const char* reason) noexcept {
  phase_ = s == ControllerStatus::kRefused ? Phase::kRefused : Phase::kHolding;
  hold_status_ = s;
  hold_reason_ = reason;
  last_omega_.setZero();
  ControlOutput out;
  out.status = s;
  out.reason = reason;
  out.progress = 1.0;
  return out;  // zero velocity demand: the closed valves hold
}

ControlOutput JointTrajectoryController::update(const ControlInput& in) noexcept {
  ControlOutput out;
  if (!settings_ok_) return hold(ControllerStatus::kRefused, "trajectory: settings invalid");
  if (in.estimate == nullptr || !(in.dt_s > 0.0)) return hold(ControllerStatus::kRefused, "no estimate");
  const core::JointVector& theta = in.estimate->theta;
  const double t = static_cast<double>(in.time_ns - t0_ns_) * 1e-9;
  const double t_end = run_.duration_s();
  switch (phase_) {
    case Phase::kEmpty:
    case Phase::kLoaded:
      return hold(ControllerStatus::kRefused, "no trajectory");
    case Phase::kRefused:
    case Phase::kHolding:
      out.status = hold_status_;
      out.reason = hold_reason_;
      out.progress = 1.0;
      return out;
    case Phase::kCancelling: {
      const double tc = t - cancel_t0_s_;
      if (tc >= cancel_T_s_) return hold(ControllerStatus::kFinished, "cancelled: at rest");
      out.omega = cancel_v0_ * (1.0 - tc / cancel_T_s_);
      last_omega_ = out.omega;
      out.status = ControllerStatus::kOk;
      out.reason = "cancelling: decelerating";
      out.progress = t_end > 0.0 ? std::clamp(t / t_end, 0.0, 1.0) : 1.0;
      return out;
    }
    case Phase::kRunning:
      break;
  }
  if (in.command.cancel) {
    // One common ramp: the joint needing longest sets the time, so the arm stops on its path.
    cancel_v0_ = last_omega_;
    cancel_t0_s_ = t;
    cancel_T_s_ = (cancel_v0_.cwiseAbs().array() / s_.max_decel_rad_s2.array()).maxCoeff();
    if (!(cancel_T_s_ > in.dt_s)) return hold(ControllerStatus::kFinished, "cancelled: at rest");
    phase_ = Phase::kCancelling;
    out.omega = cancel_v0_ * (1.0 - in.dt_s / cancel_T_s_);
    last_omega_ = out.omega;
    out.status = ControllerStatus::kOk;
    out.reason = "cancelling: decelerating";
    return out;
  }
  Eigen::Vector3d omega_d;
  run_.sample(t, theta_d_, omega_d);
  const Eigen::Vector3d err = theta_d_ - theta;
  // The feedforward of Eq. (13), read ahead by the velocity stage's delay, and the feedback's
  // reference, read back by the angle estimate's age (both 0: Eq. (13) as printed). The tolerances
  // stay judged against theta_d(t).
  core::JointVector theta_unused;
  Eigen::Vector3d omega_ff = omega_d;
  if (s_.feedforward_lead_s > 0.0) run_.sample(t + s_.feedforward_lead_s, theta_unused, omega_ff);
  core::JointVector theta_fb = theta_d_;
  if (s_.feedback_delay_s > 0.0) run_.sample(t - s_.feedback_delay_s, theta_fb, omega_unused_);
  const Eigen::Vector3d err_fb = theta_fb - theta;
  // Joints judged: all three, or boom and stick while the bucket lock drives the bucket.
  const int judged = in.command.bucket_locked ? 2 : 3;
  if (t <= t_end) {
    for (int j = 0; j < judged; ++j) {
      if (std::abs(err[j]) > s_.tolerances.path_rad[j]) {
        return hold(ControllerStatus::kToleranceViolated, kPathViolated[j]);
      }
    }
  } else {
    if ((err.head(judged).cwiseAbs().array() <= s_.tolerances.goal_rad.head(judged).array()).all()) {
      return hold(ControllerStatus::kFinished, "goal reached");
    }
    if (t > t_end + s_.tolerances.goal_time_s) {
      return hold(ControllerStatus::kToleranceViolated,
                  "goal tolerance not reached within the goal time tolerance");
    }
  }
  for (int j = 0; j < 3; ++j) {
    const auto js = static_cast<std::size_t>(j);
    // A joint ahead of its moving reference waits for it instead of reversing (reversal_guard.hpp).
    (void)pid_[js].set_gains(hold_not_reverse(s_.position[js], omega_ff[j], err_fb[j], s_.reversal_wait_s));
    // Eq. (13): the planned velocity plus position feedback on the tracking error.
    out.omega[j] = omega_ff[j] + pid_[js].update(err_fb[j], in.dt_s);
  }
  last_omega_ = out.omega;
  out.status = ControllerStatus::kOk;
  out.reason = t <= t_end ? "tracking" : "within goal time: converging";
  out.progress = t_end > 0.0 ? std::clamp(t / t_end, 0.0, 1.0) : 1.0;
  return out;
}

}  // namespace exc::control
