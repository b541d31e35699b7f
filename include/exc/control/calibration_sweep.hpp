// The calibration sweep of exc-fit-joints (Section III-B, Fig. 3(a)): one joint driven at a
// constant valve duty through its range, the other two neutral, until its angle passes a stop
// angle. The equivalent joint model of Eq. (9) is fitted afterwards from the EXC_STATE samples of
// such runs (calib/include/exc/calib/joint_fit.hpp); the sweep itself is open loop on purpose:
// stage 1 needs omega at one duty, not at one speed.
//
// A sweep (CalibrationSweep): joint (0 boom, 1 stick, 2 bucket), duty (signed fraction,
// 0 < |duty| <= 1, positive moves theta up, docs/FRAMES.md) and theta_stop_rad (the run ends
// when theta passes it). It is accepted (set_sweep) only if
//   - theta_stop lies inside the soft joint limits by the reversing margin of that duty:
//       margin = min_margin_rad + speed_factor * max|omega_model(theta, duty)| * stop_time_s
//     where omega_model is Eq. (9) of the machine file's joint model over the joint's soft range,
//     speed_factor allows for an uncalibrated model being slow, and stop_time_s (the limiter's
//     joint_stop_time_s, 0.3 s) covers the valve chain's dead time and spool lag and the sensing
//     delay. With this margin the limiter's slow-down band (speed <= distance / stop_time_s) never
//     reaches the run before theta_stop, so the data stays at constant duty, and the joint coasts
//     to rest well before the soft limit (and so never near an end stop beyond it);
//   - the predicted speed at that duty stays below the joint's max_speed_rad_s (else the limiter
//     would scale the duty and the run would not be constant-duty);
//   - the current angle lies on the near side of theta_stop (a positive duty starts below it);
//   - |duty| is at least kMinSweepDutyOfDeadzone (a third) of the machine file's dead zone of
//     that direction, and at least kMinSweepDuty: a duty far inside the dead zone cannot move the
//     joint, so it would only wait out stall_s and measure nothing. Not the whole dead zone:
//     exc-fit-joints collect probes below the file's dead zone on purpose, to measure where
//     motion starts (its levels start at 0.1; the nominal file says 0.2, a commissioned one up to
//     0.28, test/daemon/data/ze205e.commissioned.yaml): a third keeps every level it sends.
//   - a profile (step_s > 0): 0 < step_s <= kMaxSweepStepS, 0 <= steps <= kMaxSweepSteps,
//     step_duty >= 0 (> 0 when steps > 0), its peak |duty| <= 1, its length (2 steps + 1) step_s
//     within max_duration_s; the margin and the speed check above use its peak duty.
//
// Statuses (ControlOutput::status / reason, all static strings):
//   kOk                "sweeping"
//   kFinished          "theta_stop passed: valves neutral" / "cancelled: valves neutral" /
//                      "profile done: valves neutral"
//   kToleranceViolated "stopped short of the soft limit: faster than the margin allows" (at any
//                      cycle, theta + |omega| * stop_time_s beyond the soft limit less
//                      min_margin_rad: the measured speed, not the model's, is judged) /
//                      "stopped: joint still for stall_s (dead zone, load, end stop)" (not for a
//                      profile: it probes the dead zone on purpose and its length is bounded) /
//                      "stopped: the sweep took longer than max_duration_s"
//   kRefused           "no sweep" / "sweep starts past theta_stop" / "estimate not valid"
// Every status but kOk gives zero duty on all three joints from that cycle on (finished, refused
// and stopped sweeps hold neutral until a new sweep is set and the controller re-activated).
//
// Output: DemandKind::kDuty on all three joints: the swept joint's duty, 0 on the others. The
// ModeManager still applies the limits to it (a slowed duty is a limit that acted; the daemon
// ends the run then, see src/daemon/control_loop.cpp).
//
// set_sweep() validates and copies (no allocation); activate() and update() neither allocate,
// lock nor throw. Not thread-safe.
#pragma once

#include <array>
#include <cstdint>

#include "exc/control/controller.hpp"
#include "exc/control/limits.hpp"
#include "exc/core/joint_model.hpp"

namespace exc::control {

/// One run: the three parameters of task_cmd_t KIND_CALIBRATION_SWEEP (constant duty until
/// theta_stop), or its six (a timed duty profile: the valve-timing excitations of exc-fit-joints
/// collect-timing). With step_s > 0 the duty is held step_s at each level of a staircase that
/// climbs `steps` levels of step_duty away from zero and comes back down the same levels:
///   level i (i = floor(t / step_s), t from the run's start): |duty| + min(i, 2 steps - i) step_duty
/// in the sign of duty, and the run ends (finished) after (2 steps + 1) step_s. steps = 0 is one
/// step of step_s from rest (a duty step of known length). theta_stop still ends it early.
struct CalibrationSweep {
  int joint = 0;              ///< 0 boom, 1 stick, 2 bucket
  double duty = 0.0;          ///< signed fraction, 0 < |duty| <= 1; positive moves theta up
  double theta_stop_rad = 0;  ///< the run ends when theta passes it [rad]
  double step_duty = 0.0;     ///< profile: |duty| change per level, >= 0 [fraction]
  double step_s = 0.0;        ///< profile: time at each level [s]; 0 = constant duty (no profile)
  int steps = 0;              ///< profile: levels climbed (and as many descended), 0..kMaxSweepSteps
};

/// The most levels a profile climbs, and its longest step [s] (the whole profile also stays
/// within CalibrationSweepSettings::max_duration_s).
inline constexpr int kMaxSweepSteps = 40;
inline constexpr double kMaxSweepStepS = 10.0;

/// The duty of a profile at `elapsed_s` since its start, 0 once it is over (and always `duty` for a
/// sweep without a profile). Pure; the collect procedure and the fit use it too.
[[nodiscard]] double sweep_duty_at(const CalibrationSweep& s, double elapsed_s) noexcept;
/// The largest |duty| the run commands.
[[nodiscard]] double sweep_peak_duty(const CalibrationSweep& s) noexcept;

/// The smallest |duty| of a sweep: this fraction of the joint model's dead zone [1] ...
inline constexpr double kMinSweepDutyOfDeadzone = 1.0 / 3.0;
/// ... and never below this (ten steps of the PLC frame's 0.1 % duty resolution) [fraction].
inline constexpr double kMinSweepDuty = 0.01;

struct CalibrationSweepSettings {
  double min_margin_rad = 0.03;   ///< margin to the soft limit at zero speed [rad]
  double speed_factor = 1.5;      ///< the model's speed times this is the speed the margin plans for
  double stall_rad = 0.01;        ///< the joint must move at least this far ...
  double stall_s = 4.0;           ///< ... within this time, else the run stops [s]
  double max_duration_s = 150.0;  ///< a run longer than this stops [s]
};

/// nullptr when s is usable, else a static reason.
[[nodiscard]] const char* validate(const CalibrationSweepSettings& s) noexcept;

class CalibrationSweepController final : public Controller {
 public:
  CalibrationSweepController(const core::JointModels& models, const LimitSettings& limits,
                             const CalibrationSweepSettings& settings) noexcept;

  /// The reversing margin [rad] a run of `duty` on `joint` needs before the soft limit it moves
  /// towards (see the file comment); +inf for a bad joint or duty.
  [[nodiscard]] double margin_rad(int joint, double duty) const noexcept;

  /// Validates s against the soft limits, the joint model and the current angle theta_now_rad of
  /// the joint (non-finite: not checked here, activate() checks it). nullptr when accepted (the
  /// controller then runs it from its next activation), else the reason (static, or this
  /// controller's buffer until the next set_sweep); a refused sweep leaves it without one.
  const char* set_sweep(const CalibrationSweep& s, double theta_now_rad) noexcept;

  void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept override;
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  [[nodiscard]] const char* name() const noexcept override { return "calibration sweep"; }
  /// A constant duty, open loop, straight to the PWM stage.
  [[nodiscard]] ControlChain output_chain() const noexcept override { return ControlChain::kDutyOrVelocity; }

  [[nodiscard]] bool has_sweep() const noexcept { return have_sweep_; }
  [[nodiscard]] const CalibrationSweep& sweep() const noexcept { return sweep_; }
  /// The duty the last update() commanded on the swept joint (the profile's current level).
  [[nodiscard]] double duty_now() const noexcept { return duty_now_; }

 private:
  ControlOutput stopped(ControllerStatus status, const char* reason) noexcept;

  core::JointModels models_;
  LimitSettings limits_;
  CalibrationSweepSettings s_;
  CalibrationSweep sweep_{};
  bool have_sweep_ = false;
  bool done_ = false;  // a final status was reported: neutral until the next sweep
  ControllerStatus final_status_ = ControllerStatus::kRefused;
  const char* final_reason_ = "no sweep";
  std::array<char, 64> refusal_{};  // a refusal that names numbers (set_sweep's return)
  double theta_start_ = 0.0;
  double stall_ref_theta_ = 0.0;
  std::int64_t stall_ref_ns_ = 0;
  std::int64_t start_ns_ = 0;
  std::int64_t profile_start_ns_ = 0;  // a profile's clock: from the first start, a pause included
  double duty_now_ = 0.0;
  bool started_ = false;
};

}  // namespace exc::control
