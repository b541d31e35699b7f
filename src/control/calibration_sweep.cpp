#include "exc/control/calibration_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace exc::control {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

bool valid_joint(int j) noexcept {
  return j >= 0 && j < 3;
}

}  // namespace

double sweep_duty_at(const CalibrationSweep& s, double elapsed_s) noexcept {
  if (!(s.step_s > 0.0)) return s.duty;
  if (!(elapsed_s >= 0.0)) return 0.0;
  const double k = std::floor(elapsed_s / s.step_s);
  if (k > 2.0 * s.steps) return 0.0;
  const double level = std::min(k, 2.0 * s.steps - k);
  return (s.duty > 0.0 ? 1.0 : -1.0) * (std::abs(s.duty) + level * s.step_duty);
}

double sweep_peak_duty(const CalibrationSweep& s) noexcept {
  return s.step_s > 0.0 ? std::abs(s.duty) + s.steps * s.step_duty : std::abs(s.duty);
}

const char* validate(const CalibrationSweepSettings& s) noexcept {
  if (!(s.min_margin_rad > 0.0 && std::isfinite(s.min_margin_rad)))
    return "sweep: min_margin_rad must be > 0";
  if (!(s.speed_factor >= 1.0 && std::isfinite(s.speed_factor))) return "sweep: speed_factor must be >= 1";
  if (!(s.stall_rad > 0.0 && std::isfinite(s.stall_rad))) return "sweep: stall_rad must be > 0";
  if (!(s.stall_s > 0.0 && std::isfinite(s.stall_s))) return "sweep: stall_s must be > 0";
  if (!(s.max_duration_s > s.stall_s && std::isfinite(s.max_duration_s))) {
    return "sweep: max_duration_s must exceed stall_s";
  }
  return nullptr;
}

CalibrationSweepController::CalibrationSweepController(const core::JointModels& models,
                                                       const LimitSettings& limits,
                                                       const CalibrationSweepSettings& settings) noexcept
    : models_(models), limits_(limits), s_(settings) {}

double CalibrationSweepController::margin_rad(int joint, double duty) const noexcept {
  if (!valid_joint(joint) || !std::isfinite(duty) || duty == 0.0)
    return std::numeric_limits<double>::infinity();
  const auto j = static_cast<std::size_t>(joint);
  const double lo = limits_.joints.lower[joint], hi = limits_.joints.upper[joint];
  // The fastest Eq. (9) predicts anywhere in the soft range: the run may be at any angle when it
  // has to stop, and omega_m(theta) varies several-fold over a boom's range.
  double w_max = 0.0;
  for (int k = 0; k <= 32; ++k) {
    const double w = std::abs(models_[j].velocity(lo + (hi - lo) * k / 32.0, duty));
    if (std::isfinite(w)) w_max = std::max(w_max, w);
  }
  return s_.min_margin_rad + s_.speed_factor * w_max * limits_.joint_stop_time_s;
}

const char* CalibrationSweepController::set_sweep(const CalibrationSweep& s, double theta_now_rad) noexcept {
  have_sweep_ = false;
  done_ = false;
  if (validate(s_) != nullptr) return "rejected: sweep settings invalid";
  if (!valid_joint(s.joint)) return "rejected: joint must be 0 (boom), 1 (stick) or 2 (bucket)";
  if (!std::isfinite(s.duty) || s.duty == 0.0 || std::abs(s.duty) > 1.0) {
    return "rejected: duty must be a fraction with 0 < |duty| <= 1";
  }
  if (!std::isfinite(s.theta_stop_rad)) return "rejected: theta_stop_rad must be finite";
  const bool profile = s.step_s != 0.0 || s.steps != 0 || s.step_duty != 0.0;
  if (profile) {
    if (!(s.step_s > 0.0 && s.step_s <= kMaxSweepStepS))
      return "rejected: profile step_s must be within (0, 10] s";
    if (s.steps < 0 || s.steps > kMaxSweepSteps) return "rejected: profile steps must be within 0..40";
    if (!(std::isfinite(s.step_duty) && s.step_duty >= 0.0 && (s.steps == 0 || s.step_duty > 0.0)))
      return "rejected: profile step_duty must be > 0 (>= 0 with no steps)";
    if (!(sweep_peak_duty(s) <= 1.0)) return "rejected: profile peak |duty| exceeds 1";
    if (!((2.0 * s.steps + 1.0) * s.step_s <= s_.max_duration_s))
      return "rejected: profile longer than max_duration_s";
  }
  const double peak = profile ? (s.duty > 0.0 ? 1.0 : -1.0) * sweep_peak_duty(s) : s.duty;
  const int j = s.joint;
  const core::JointModel& model = models_[static_cast<std::size_t>(j)];
  const double deadzone = s.duty > 0.0 ? model.positive.deadzone : model.negative.deadzone;
  const double min_duty = std::max(kMinSweepDuty, kMinSweepDutyOfDeadzone * deadzone);
  if (std::abs(s.duty) < min_duty) {
    // Named with the numbers: the operator sees which dead zone the machine file holds.
    constexpr const char* kJoint[] = {"boom", "stick", "bucket"};
    std::snprintf(refusal_.data(), refusal_.size(), "rejected: |duty| %.2g < %.2g (%s dead zone %.2f)",
                  std::abs(s.duty), min_duty, kJoint[j], deadzone);
    return refusal_.data();
  }
  const double lo = limits_.joints.lower[j], hi = limits_.joints.upper[j];
  const double margin = margin_rad(j, peak);
  if (s.duty > 0.0 ? s.theta_stop_rad > hi - margin : s.theta_stop_rad < lo + margin) {
    return "rejected: theta_stop inside the reversing margin of this duty";
  }
  if (s.theta_stop_rad < lo || s.theta_stop_rad > hi) return "rejected: theta_stop outside the soft limits";
  // The predicted speed must stay below the joint's speed limit, or the limiter scales the duty.
  const double w_max = (margin - s_.min_margin_rad) / (s_.speed_factor * limits_.joint_stop_time_s);
  if (w_max > limits_.max_speed_rad_s[j]) {
    return "rejected: predicted speed at this duty exceeds max_speed";
  }
  if (std::isfinite(theta_now_rad) &&
      (s.duty > 0.0 ? theta_now_rad >= s.theta_stop_rad : theta_now_rad <= s.theta_stop_rad)) {
    return "rejected: the joint is already past theta_stop";
  }
  sweep_ = s;
  have_sweep_ = true;
  started_ = false;
  return nullptr;
}

void CalibrationSweepController::activate(const core::EstimatedState& estimate,
                                          std::int64_t time_ns) noexcept {
  if (!have_sweep_ || done_) return;  // update() reports why
  // A re-activation (the supervisor paused the mode) starts the stall and duration clocks again
  // from here, but progress keeps the first start.
  const double th = estimate.theta[sweep_.joint];
  if (!started_) {
    theta_start_ = th;
    profile_start_ns_ = time_ns;
  }
  started_ = true;
  stall_ref_theta_ = th;
  stall_ref_ns_ = time_ns;
  start_ns_ = time_ns;
}

ControlOutput CalibrationSweepController::stopped(ControllerStatus status, const char* reason) noexcept {
  done_ = true;
  duty_now_ = 0.0;
  final_status_ = status;
  final_reason_ = reason;
  ControlOutput out;
  out.kind = {DemandKind::kDuty, DemandKind::kDuty, DemandKind::kDuty};
  out.status = status;
  out.reason = reason;
  return out;
}

ControlOutput CalibrationSweepController::update(const ControlInput& in) noexcept {
  ControlOutput out;
  out.kind = {DemandKind::kDuty, DemandKind::kDuty, DemandKind::kDuty};
  if (!have_sweep_) {
    out.status = ControllerStatus::kRefused;
    out.reason = "no sweep";
    return out;
  }
  if (done_) {
    out.status = final_status_;
    out.reason = final_reason_;
    return out;
  }
  const core::EstimatedState* est = in.estimate;
  if (est == nullptr || !est->valid || !std::isfinite(est->theta[sweep_.joint]) ||
      !std::isfinite(est->omega[sweep_.joint])) {
    return stopped(ControllerStatus::kRefused, "estimate not valid");
  }
  if (!started_) activate(*est, in.time_ns);
  const int j = sweep_.joint;
  const double th = est->theta[j];
  const double w = est->omega[j];
  const double dir = sweep_.duty > 0.0 ? 1.0 : -1.0;
  if (in.command.cancel) return stopped(ControllerStatus::kFinished, "cancelled: valves neutral");
  const double total = (sweep_.theta_stop_rad - theta_start_) * dir;
  if ((th - sweep_.theta_stop_rad) * dir >= 0.0) {
    ControlOutput o = stopped(ControllerStatus::kFinished, "theta_stop passed: valves neutral");
    o.progress = 1.0;
    return o;
  }
  if (total <= 0.0) return stopped(ControllerStatus::kRefused, "sweep starts past theta_stop");
  // The measured speed judges the stop: where the joint comes to rest if the valves close now.
  const double limit = dir > 0.0 ? limits_.joints.upper[j] : limits_.joints.lower[j];
  const double rest = th + dir * std::max(0.0, w * dir) * limits_.joint_stop_time_s;
  if ((rest - (limit - dir * s_.min_margin_rad)) * dir >= 0.0) {
    return stopped(ControllerStatus::kToleranceViolated,
                   "stopped short of the soft limit: faster than the margin allows");
  }
  const bool profile = sweep_.step_s > 0.0;
  const double elapsed_s = static_cast<double>(in.time_ns - profile_start_ns_) / kNsPerS;
  const double duty = sweep_duty_at(sweep_, elapsed_s);
  if (profile && duty == 0.0) {
    ControlOutput o = stopped(ControllerStatus::kFinished, "profile done: valves neutral");
    o.progress = 1.0;
    return o;
  }
  if (std::abs(th - stall_ref_theta_) >= s_.stall_rad) {
    stall_ref_theta_ = th;
    stall_ref_ns_ = in.time_ns;
  } else if (!profile && static_cast<double>(in.time_ns - stall_ref_ns_) >= s_.stall_s * kNsPerS) {
    return stopped(ControllerStatus::kToleranceViolated,
                   "stopped: joint still for stall_s (dead zone, load, end stop)");
  }
  if (static_cast<double>(in.time_ns - start_ns_) >= s_.max_duration_s * kNsPerS) {
    return stopped(ControllerStatus::kToleranceViolated,
                   "stopped: the sweep took longer than max_duration_s");
  }
  duty_now_ = duty;
  out.duty[static_cast<std::size_t>(j)] = duty;
  out.status = ControllerStatus::kOk;
  out.reason = "sweeping";
  out.progress = profile ? std::clamp(elapsed_s / ((2.0 * sweep_.steps + 1.0) * sweep_.step_s), 0.0, 1.0)
                         : std::clamp((th - theta_start_) * dir / total, 0.0, 1.0);
  return out;
}

}  // namespace exc::control
