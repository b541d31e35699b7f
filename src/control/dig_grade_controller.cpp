#include "exc/control/dig_grade_controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

// A reference joint speed below this is a joint standing on its path [rad/s].
constexpr double kStandingRadS = 1e-3;
// The warp stops the reference this many times faster than the operator's pause ramp: the arm is
// already behind it, so a slow stop would only let the error grow [-].
constexpr double kWarpBrakeRamps = 4.0;
// Plan time a stall-watched phase runs before the watch starts: the valves' dead time and lag make
// every start slow against its demand, which is not the soil holding the bucket [s].
constexpr double kStallGraceS = 0.3;
// A rate below this counts as the reference standing, for the stuck timer [-].
constexpr double kStuckRate = 0.05;
// The bridge's first leg moves the bucket joint alone (the curl where the bucket stalled) at this
// multiple of the bridge's speed and acceleration limits, so that the cut closes quickly [-].
constexpr double kBridgeCurlSpeedup = 2.0;
// A bridge leg shorter than this (the largest joint travel) is skipped: nothing to move [rad].
constexpr double kMinBridgeTravelRad = 1e-6;

// A straight joint-space line from `from` to `to` with one trapezoidal speed profile for all
// joints (the slowest joint sets the time, so the others keep the line): the stall's bridge.
void append_line(JointTrajectory& t, double& t0, const core::JointVector& from, const core::JointVector& to,
                 double vmax, double amax) noexcept {
  const double d = (to - from).cwiseAbs().maxCoeff();
  if (!(d > kMinBridgeTravelRad)) return;
  // Trapezoid (or triangle) on the largest joint travel d.
  const double ta = std::min(vmax / amax, std::sqrt(d / amax));
  const double v = amax * ta;
  const double tc = std::max(0.0, (d - v * ta) / v);
  const double total = 2.0 * ta + tc;
  constexpr int kPoints = 24;
  for (int k = 1; k <= kPoints; ++k) {
    const double tt = total * static_cast<double>(k) / kPoints;
    double s = 0.0;
    double sd = 0.0;
    if (tt < ta) {
      s = 0.5 * amax * tt * tt;
      sd = amax * tt;
    } else if (tt < ta + tc) {
      s = 0.5 * v * ta + v * (tt - ta);
      sd = v;
    } else {
      const double tr = std::max(total - tt, 0.0);
      s = d - 0.5 * amax * tr * tr;
      sd = amax * tr;
    }
    TrajectoryPoint p;
    p.time_s = t0 + tt;
    p.theta = from + (to - from) * (s / d);
    p.omega = (to - from) * (sd / d);
    (void)t.push(p);
  }
  t0 += total;
}

// Static texts for EXC_TASK_STATUS (no formatting on the loop thread).
const char* settling_reason(TaskPhase p) noexcept {
  switch (p) {
    case TaskPhase::kLower:
      return "lower: settling on the lead-in";
    default:
      return "settling";
  }
}

const char* unsettled_reason(TaskPhase p) noexcept {
  switch (p) {
    case TaskPhase::kGrade:
      return "grade (entry not settled in time)";
    default:
      return "not settled in time, going on";
  }
}

}  // namespace

const char* to_string(TaskPhase p) noexcept {
  switch (p) {
    case TaskPhase::kNone:
      return "none";
    case TaskPhase::kApproach:
      return "approach";
    case TaskPhase::kPenetrate:
      return "penetrate";
    case TaskPhase::kDrag:
      return "drag";
    case TaskPhase::kCurl:
      return "curl";
    case TaskPhase::kLiftOut:
      return "lift out";
    case TaskPhase::kDump:
      return "dump";
    case TaskPhase::kLower:
      return "lower";
    case TaskPhase::kGrade:
      return "grade";
    case TaskPhase::kLiftOff:
      return "lift off";
    case TaskPhase::kEarlyExit:
      return "early exit (stalled)";
    case TaskPhase::kCount:
      break;
  }
  return "unknown";
}

bool TaskPlan::push(TaskPhase phase, bool stall_watch, const JointTrajectory& t) noexcept {
  if (count >= kMaxSegments || t.count < 2) return false;
  TaskSegment& s = segments[static_cast<std::size_t>(count++)];
  s.phase = phase;
  s.stall_watch = stall_watch;
  s.trajectory = t;
  return true;
}

double TaskPlan::duration_s() const noexcept {
  double d = 0.0;
  for (int i = 0; i < count; ++i) d += segments[static_cast<std::size_t>(i)].trajectory.duration_s();
  return d;
}

const char* validate(const TaskPlan& p) noexcept {
  if (p.count < 1 || p.count > TaskPlan::kMaxSegments) return "task plan: no segments";
  for (int i = 0; i < p.count; ++i) {
    const JointTrajectory& t = p.segments[static_cast<std::size_t>(i)].trajectory;
    if (t.count < 2) return "task plan: a segment has fewer than two points";
    if (const char* e = validate(t)) return e;
    if (t.points[0].time_s != 0.0) return "task plan: a segment does not start at t = 0";
    const TaskSegment& g = p.segments[static_cast<std::size_t>(i)];
    if (!(g.settle_tip_m >= 0.0 && std::isfinite(g.settle_tip_m)) ||
        !(g.settle_time_s >= 0.0 && std::isfinite(g.settle_time_s)) ||
        (g.settle_tip_m > 0.0 && !(g.settle_time_s > 0.0))) {
      return "task plan: a settle needs settle_tip_m >= 0 and, when set, settle_time_s > 0";
    }
  }
  if (p.resume_segment >= p.count) return "task plan: resume segment out of range";
  if (p.resume_segment >= 0 && (!p.early_exit_theta.allFinite() || !std::isfinite(p.curl_bucket_angle_rad))) {
    return "task plan: early exit pose not finite";
  }
  return nullptr;
}

TaskControllerSettings task_settings_from(const core::MachineConfig& m) noexcept {
  TaskControllerSettings s;
  for (std::size_t j = 0; j < 3; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    s.kp_per_s[i] = m.gains.task[j].kp_per_s;
    s.ki_per_s2[i] = m.gains.task[j].ki_per_s2;
  }
  return s;
}

const char* validate(const TaskControllerSettings& s) noexcept {
  if (!(s.kp_per_s.array() >= 0.0).all() || !s.kp_per_s.allFinite()) return "task controller: kp >= 0";
  if (!(s.ki_per_s2.array() >= 0.0).all() || !s.ki_per_s2.allFinite() ||
      !(s.integral_rad_s.array() >= 0.0).all()) {
    return "task controller: ki and its clamp >= 0";
  }
  if (!(s.correction_rad_s.array() >= 0.0).all() || !s.correction_rad_s.allFinite()) {
    return "task controller: correction clamp >= 0";
  }
  if (!(s.path_tolerance_rad.array() > 0.0).all() || !(s.goal_tolerance_rad.array() > 0.0).all() ||
      !(s.tip_tolerance_m > 0.0)) {
    return "task controller: tolerances > 0";
  }
  if (!(s.hold_band_rad.array() >= 0.0).all() || !s.hold_band_rad.allFinite())
    return "task controller: hold band >= 0";
  if (!(s.warp_start >= 0.0 && s.warp_stop > s.warp_start))
    return "task controller: 0 <= warp_start < warp_stop";
  if (!(s.rate_ramp_per_s > 0.0) || !(s.stall_time_s > 0.0) || !(s.stuck_time_s > 0.0) ||
      !(s.goal_time_s > 0.0) || !(s.bridge_speed_rad_s > 0.0) || !(s.bridge_accel_rad_s2 > 0.0)) {
    return "task controller: times, ramps and bridge limits > 0";
  }
  return nullptr;
}

DigGradeController::DigGradeController(const core::ArmParameters& arm,
                                       const TaskControllerSettings& s) noexcept
    : arm_(arm), s_(s), settings_ok_(validate(s) == nullptr) {}

const char* DigGradeController::load(const TaskPlan& plan) noexcept {
  if (!settings_ok_) return "task controller: settings invalid";
  if (const char* e = validate(plan)) {
    state_ = State::kEmpty;
    return e;
  }
  plan_ = plan;
  state_ = State::kLoaded;
  return nullptr;
}

const JointTrajectory& DigGradeController::current() const noexcept {
  return state_ == State::kBridge ? bridge_ : plan_.segments[static_cast<std::size_t>(seg_)].trajectory;
}

TaskPhase DigGradeController::phase() const noexcept {
  if (state_ == State::kBridge) return TaskPhase::kEarlyExit;
  if (state_ == State::kEmpty || plan_.count == 0) return TaskPhase::kNone;
  return plan_.segments[static_cast<std::size_t>(std::clamp(seg_, 0, plan_.count - 1))].phase;
}

void DigGradeController::activate(const core::EstimatedState& estimate, std::int64_t /*time_ns*/) noexcept {
  theta_d_ = estimate.theta;
  integral_.setZero();
  paused_ = false;
  cancelled_ = false;
  stalls_ = 0;
  stall_phase_ = TaskPhase::kNone;
  stall_s_ = stuck_s_ = converge_s_ = settle_s_ = 0.0;
  settle_timeouts_ = 0;
  unsettled_ = false;
  seg_ = 0;
  tau_s_ = 0.0;
  rate_ = 0.0;  // ramps up: a start from rest
  if (!settings_ok_) {
    state_ = State::kFailed;
    hold_status_ = ControllerStatus::kRefused;
    hold_reason_ = "task controller: settings invalid";
    return;
  }
  if (state_ != State::kLoaded) {
    state_ = State::kFailed;
    hold_status_ = ControllerStatus::kRefused;
    hold_reason_ = "no task plan";
    return;
  }
  const core::JointVector& start = plan_.segments[0].trajectory.points[0].theta;
  if (((start - estimate.theta).cwiseAbs().array() > s_.path_tolerance_rad.array()).any()) {
    state_ = State::kFailed;
    hold_status_ = ControllerStatus::kRefused;
    hold_reason_ = "task plan does not start at the current pose";
    return;
  }
  state_ = State::kRunning;
}

ControlOutput DigGradeController::hold(ControllerStatus s, const char* reason) noexcept {
  ControlOutput out;  // zero velocity demand: the closed valves hold the arm
  out.status = s;
  out.reason = reason;
  out.progress = hold_status_ == ControllerStatus::kFinished ? 1.0 : 0.0;
  return out;
}

bool DigGradeController::build_bridge(const core::JointVector& theta) noexcept {
  bridge_.count = 0;
  bridge_.has_accel = false;
  TrajectoryPoint p0;
  p0.theta = theta;
  (void)bridge_.push(p0);
  // Curl first where the bucket is (theta_3 such that Theta = the curl angle), then go.
  core::JointVector curled = theta;
  curled[2] = std::clamp(plan_.curl_bucket_angle_rad + theta[0] + theta[1] - M_PI,
                         s_.joints.lower[2] + s_.limit_margin_rad, s_.joints.upper[2] - s_.limit_margin_rad);
  double t0 = 0.0;
  append_line(bridge_, t0, theta, curled, s_.bridge_speed_rad_s * kBridgeCurlSpeedup,
              s_.bridge_accel_rad_s2 * kBridgeCurlSpeedup);
  append_line(bridge_, t0, curled, plan_.early_exit_theta, s_.bridge_speed_rad_s, s_.bridge_accel_rad_s2);
  return bridge_.count >= 2 && validate(bridge_) == nullptr;
}

// The reference and what counts of the error for the warp: every state plays it the same way.
DigGradeController::Tracking DigGradeController::track(const JointTrajectory& traj,
                                                       const core::EstimatedState& est) const noexcept {
  Tracking t;
  traj.sample(tau_s_, t.theta_d, t.omega_d);
  t.err = t.theta_d - est.theta;
  // The warp waits for an arm that lags its reference, not for one that is ahead of it: a joint
  // past the reference in the direction its segment travels (the valves' delay carries the arm
  // beyond a decelerating reference, e.g. at the end of the drag) does not count, else the
  // reference would stand while the feedback pulls the arm back against the soil it just cut.
  const Eigen::Vector3d travel =
      traj.points[static_cast<std::size_t>(traj.count - 1)].theta - traj.points[0].theta;
  Eigen::Vector3d lag = t.err;
  // The curl closes the cut with the stick end standing in the soil: the soil's reaction to the
  // curling bucket pushes boom and stick off their standing references, and their feedback cannot
  // always bring them back (a stiff clay member's stick at its 30.6 MPa relief). Only the bucket's
  // lag warps the curl; the boom and stick keep their feedback. Waiting for them stood the curl:
  // 5.5 s against the 2 s planned, the bucket already full.
  const bool curl = state_ == State::kRunning && phase() == TaskPhase::kCurl;
  const bool dig = plan_.resume_segment >= 0;
  for (int j = 0; j < 3; ++j) {
    if (std::abs(travel[j]) > s_.path_tolerance_rad[j] && t.err[j] * travel[j] < 0.0) lag[j] = 0.0;
    if (curl && j < 2) lag[j] = 0.0;
    // In a dig (the plan with an early exit) the warp waits only for the part of a joint's lag
    // beyond its hold band: an error the controller would hold at with closed valves is one its
    // feedback, across the dead zone, hardly closes, and waiting for it stood the reference (a
    // 38 t member's approach 2 s at rate 0 with the boom 0.03 rad past it, its drag 1.5 s with the
    // stick 0.02 rad behind: the tip's lever turns those into more than tip_tolerance_m). The
    // grade keeps the whole error: there the tip's accuracy is the point.
    if (dig) lag[j] = std::copysign(std::max(0.0, std::abs(lag[j]) - s_.hold_band_rad[j]), lag[j]);
    // A joint whose reference stands here, with its error inside the hold band, is held: closed
    // valves, no feedback, no integration, and no say in the warp.
    // Standing is judged on the reference as played (rate * omega_d), not as planned: while the
    // warp holds the reference for a joint that lags (the boom pressing through soil in a grade's
    // lower), the others' references stand too, and their feedback across the dead zone would
    // hunt (stick and bucket duties alternating +-0.3 in .ci/demo's grade, 2026-12-15).
    // A settle is the exception: its point is to close the error the band would leave.
    t.holding[static_cast<std::size_t>(j)] = state_ != State::kSettling &&
                                             std::abs(rate_ * t.omega_d[j]) < kStandingRadS &&
                                             std::abs(t.err[j]) < s_.hold_band_rad[j];
    if (t.holding[static_cast<std::size_t>(j)]) lag[j] = 0.0;
  }
  const double tip_err = (core::forward_kinematics(arm_, t.theta_d).bucket_tip_m -
                          core::forward_kinematics(arm_, t.theta_d - lag).bucket_tip_m)
                             .norm();
  t.warp_error = std::max((lag.cwiseAbs().array() / s_.path_tolerance_rad.array()).maxCoeff(),
                          tip_err / s_.tip_tolerance_m);
  return t;
}

// The rate r of Eq. (13): the warp of the tracking error and the operator's pause / cancel, ramped.
void DigGradeController::ramp_rate(double warp_error, double dt) noexcept {
  double target = std::clamp((s_.warp_stop - warp_error) / (s_.warp_stop - s_.warp_start), 0.0, 1.0);
  if (paused_ || cancelled_ || state_ == State::kConverging || state_ == State::kSettling) target = 0.0;
  const double ramp = s_.rate_ramp_per_s * dt;
  // The warp may stop the reference faster than the operator's ramp (the arm is already behind it).
  rate_ = target < rate_ ? std::max(target, rate_ - (paused_ || cancelled_ ? ramp : kWarpBrakeRamps * ramp))
                         : std::min(target, rate_ + ramp);
}

// Eq. (13) per joint, and the status every running state starts from.
ControlOutput DigGradeController::feedback(const Tracking& t, double dt) noexcept {
  ControlOutput out;
  for (int j = 0; j < 3; ++j) {
    // Conditional integration: the integral is clamped on its own and frozen while the arm stands
    // for a pause or cancel (the valves are closed; nothing to integrate against).
    if (t.holding[static_cast<std::size_t>(j)]) {
      out.omega[j] = 0.0;
      continue;
    }
    if (!(paused_ || cancelled_)) {
      integral_[j] = std::clamp(integral_[j] + s_.ki_per_s2[j] * t.err[j] * dt, -s_.integral_rad_s[j],
                                s_.integral_rad_s[j]);
    }
    const double c =
        std::clamp(s_.kp_per_s[j] * t.err[j] + integral_[j], -s_.correction_rad_s[j], s_.correction_rad_s[j]);
    out.omega[j] =
        (state_ == State::kConverging || state_ == State::kSettling ? 0.0 : rate_ * t.omega_d[j]) + c;
  }
  out.status = ControllerStatus::kOk;
  out.reason = unsettled_ ? unsettled_reason(phase()) : to_string(phase());
  double done = 0.0;
  for (int i = 0; i < std::min(seg_, plan_.count); ++i) {
    done += plan_.segments[static_cast<std::size_t>(i)].trajectory.duration_s();
  }
  const double total = plan_.duration_s();
  out.progress =
      total > 0.0 ? std::clamp((done + (state_ == State::kBridge ? 0.0 : tau_s_)) / total, 0.0, 1.0) : 0.0;
  return out;
}

// The two end states share one way in: the hold's status and reason are kept for later cycles.
ControlOutput DigGradeController::finish(ControllerStatus s, const char* reason, State end) noexcept {
  state_ = end;
  hold_status_ = s;
  hold_reason_ = reason;
  return hold(hold_status_, hold_reason_);
}

// A pause or cancel decelerates on the path before any state's own transition.
ControlOutput DigGradeController::stop_for_operator(ControlOutput out,
                                                    const core::EstimatedState& est) noexcept {
  const bool at_rest = rate_ == 0.0 && est.omega.cwiseAbs().maxCoeff() < s_.rest_speed_rad_s;
  if (cancelled_ && at_rest) return finish(ControllerStatus::kFinished, "cancelled: at rest", State::kDone);
  out.reason = cancelled_ ? "cancelling: decelerating" : (rate_ == 0.0 ? "paused" : "pausing: decelerating");
  if (rate_ == 0.0) {
    // Standing on the path: hold the valves closed rather than servo on the soil.
    out.omega.setZero();
  }
  return out;
}

// kConverging: the reference stands at the plan's end while the arm closes on it.
ControlOutput DigGradeController::converge(ControlOutput out, const Tracking& t, double dt) noexcept {
  converge_s_ += dt;
  const bool in_goal = (t.err.cwiseAbs().array() <= s_.goal_tolerance_rad.array()).all();
  if (in_goal || converge_s_ >= s_.goal_time_s) {
    return finish(ControllerStatus::kFinished,
                  in_goal ? "task done" : "task done (goal tolerance not reached)", State::kDone);
  }
  out.reason = "task done: converging";
  return out;
}

// kSettling: the reference stands at a segment's end until the tip is on it.
ControlOutput DigGradeController::settle(ControlOutput out, const Tracking& t,
                                         const core::EstimatedState& est, double dt) noexcept {
  // The settle at a segment's end: the reference stands, the PI pulls the arm onto it.
  settle_s_ += dt;
  const double tip_off = (core::forward_kinematics(arm_, t.theta_d).bucket_tip_m -
                          core::forward_kinematics(arm_, est.theta).bucket_tip_m)
                             .norm();
  const TaskSegment& g = plan_.segments[static_cast<std::size_t>(seg_)];
  const bool at_rest = est.omega.cwiseAbs().maxCoeff() < s_.rest_speed_rad_s;
  const bool settled = tip_off <= g.settle_tip_m && at_rest;
  if (settled || settle_s_ >= g.settle_time_s) {
    // kSettling -> kRunning on the next segment, flagged when the settle ran out of time.
    if (!settled) ++settle_timeouts_;
    unsettled_ = !settled;
    state_ = State::kRunning;
    ++seg_;
    tau_s_ = 0.0;
    stuck_s_ = 0.0;
    out.reason = unsettled_ ? unsettled_reason(phase()) : to_string(phase());
    return out;
  }
  out.reason = settling_reason(phase());
  return out;
}

// kRunning / kBridge: the stall and stuck watches, whose transitions end the cycle.
bool DigGradeController::stalled(ControlOutput& out, const core::EstimatedState& est, double dt) noexcept {
  // Stall: the soil holds the bucket (dig phases that cut).
  const bool watch = state_ == State::kRunning && plan_.segments[static_cast<std::size_t>(seg_)].stall_watch;
  const double demand = out.omega.head<2>().norm();
  const double speed = est.omega.head<2>().norm();
  const bool slow = demand > s_.stall_min_demand_rad_s && speed < s_.stall_speed_fraction * demand;
  if (watch && tau_s_ > kStallGraceS && (slow || rate_ < s_.stall_rate)) {
    stall_s_ += dt;
  } else {
    stall_s_ = 0.0;
  }
  stuck_s_ = rate_ < kStuckRate ? stuck_s_ + dt : 0.0;
  if (watch && stall_s_ >= s_.stall_time_s) {
    ++stalls_;
    stall_phase_ = phase();
    stall_s_ = 0.0;
    if (plan_.resume_segment < 0 || stalls_ > 1 || !build_bridge(est.theta)) {
      out =
          finish(ControllerStatus::kToleranceViolated, "stalled: the soil holds the bucket", State::kFailed);
      return true;
    }
    // kRunning -> kBridge: the rest of the cut is skipped.
    state_ = State::kBridge;
    tau_s_ = 0.0;
    rate_ = 0.0;
    out.reason = to_string(TaskPhase::kEarlyExit);
    return true;
  }
  if (stuck_s_ >= s_.stuck_time_s) {
    out = finish(ControllerStatus::kToleranceViolated, "stalled: the arm cannot follow the path",
                 State::kFailed);
    return true;
  }
  return false;
}

// kRunning / kBridge: the plan's clock, and the transitions at a segment's end.
void DigGradeController::advance(const JointTrajectory& traj, double dt) noexcept {
  // Advance the plan's clock; segments chain without a stop in the demand.
  tau_s_ += rate_ * dt;
  if (!(tau_s_ >= traj.duration_s())) return;
  const double over = tau_s_ - traj.duration_s();
  if (state_ == State::kBridge) {
    // kBridge -> kRunning at the resume segment (the dump).
    state_ = State::kRunning;
    seg_ = plan_.resume_segment;
    tau_s_ = over;
  } else if (seg_ + 1 < plan_.count && plan_.segments[static_cast<std::size_t>(seg_)].settle_tip_m > 0.0) {
    // kRunning -> kSettling: the reference stands at the segment's end until the arm is on it.
    tau_s_ = traj.duration_s();
    state_ = State::kSettling;
    settle_s_ = 0.0;
  } else if (seg_ + 1 < plan_.count) {
    // kRunning -> kRunning on the next segment.
    ++seg_;
    tau_s_ = over;
    unsettled_ = false;
  } else {
    // kRunning -> kConverging: the last segment's end.
    tau_s_ = traj.duration_s();
    state_ = State::kConverging;
    converge_s_ = 0.0;
  }
}

ControlOutput DigGradeController::update(const ControlInput& in) noexcept {
  switch (state_) {
    case State::kEmpty:
    case State::kLoaded:
      return hold(ControllerStatus::kRefused, "no task plan");
    case State::kFailed:
    case State::kDone:
      return hold(hold_status_, hold_reason_);
    default:
      break;
  }
  const core::EstimatedState& est = *in.estimate;
  const double dt = in.dt_s;
  if (in.command.cancel) cancelled_ = true;

  // Eq. (13) at the current reference, its rate warped by the tracking error.
  const JointTrajectory& traj = current();
  const Tracking t = track(traj, est);
  theta_d_ = t.theta_d;
  ramp_rate(t.warp_error, dt);
  ControlOutput out = feedback(t, dt);

  // Then what the state does with it: the operator's stop first, then the state's own end.
  if (cancelled_ || paused_) return stop_for_operator(out, est);
  if (state_ == State::kConverging) return converge(out, t, dt);
  if (state_ == State::kSettling) return settle(out, t, est, dt);
  if (stalled(out, est, dt)) return out;
  advance(traj, dt);
  return out;
}

}  // namespace exc::control
