// Every controller gain from the machine's identified model (docs/CONTROL.md, "How every gain
// follows from the model"): the valve chain's dead time and spool lag, the joint model of Eq. (9)
// (its slope dv_n/dp, its speeds, its fit error), the sensors' noise and the loop's own timing in,
// the FF-PID stage, PID alone, the spool lead, the position loops of Eq. (13) and (14), the bucket
// lock of Eq. (15), the dig/grade controller's joint feedback, the Kalman estimate's noise and the
// limits' stop model out.
//
// The rule ("simc/4") is Skogestad's SIMC (S. Skogestad, "Simple analytic rules for model
// reduction and PID controller tuning", J. Process Control 13 (2003) 291-309) with the improved
// integral time of Grimholt & Skogestad (2018), tau_I = min(tau + theta/3, 4 (tau_c + theta)):
//   - velocity loop (first order plus dead time, gain k): ti = theta_v + tau (the chain's response
//     time, which the timing fit determines better than its split) and kc the largest gain with
//     the margins (SIMC's kc = tau / (k (tau_c + theta_v)), ti = min(tau + theta_v / 3,
//     4 (tau_c + theta_v)) with GainRule::velocity_tightest off);
//   - position loops (an integrator behind the closed velocity loop, seen as a delay
//     T_v = theta_v + tau_eff): tau_c = T_v, kc = 1 / (tau_c + T_v), no integral (the velocity
//     loop's integral takes the load);
//   - the bucket lock, a regulator: the tightest P loop with PM >= 45 deg;
//   - the dig/grade loop, PI ti = 4 (tau_c + T_v): the smallest tau_c with PM >= 50 deg, designed and
//     reported (DerivedGains::task_pi), not applied: gains.task stays the file's;
//   - the Kalman estimate's process noise (accel_noise): the filter whose rate lags one sensor period;
//   - the limits' stop deceleration of a joint with a mode w_r: w_top w_r / 2 (its oil column's
//     coast); w_top the joint's top speed, min(the soft limits' cap, the joint model's full-duty
//     speed); a joint without one keeps the file's.
// Each designed loop's phase and gain margin are computed on the model (loop_margins); where SIMC's
// tight tau_c misses the rule's targets (PM >= 60 deg, GM >= 2; the lock's and the task's above)
// tau_c is raised until they hold, and a loop that cannot reach them is refused, not written.
//
// Units: SI (s, rad, rad/s); duty as a fraction of full. Pure functions: they allocate and throw
// (std::invalid_argument naming the bad input); tool-side only, never in the 100 Hz loop.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "exc/core/machine_config.hpp"
#include "exc/core/pid.hpp"

namespace exc::calib {

/// One joint as the rule sees it.
struct JointPlant {
  double dead_time_s = 0.03;       ///< valve dead time: command frame -> spool moves [s]
  double lag_s = 0.08;             ///< spool first-order time constant [s]
  double hysteresis = 0.0;         ///< the pilot's play [duty]
  double deadzone_pos = 0.2;       ///< |duty| where motion starts, duty > 0 [duty]
  double deadzone_neg = 0.2;       ///< ... duty < 0 [duty]
  double omega_ref_rad_s = 0.5;    ///< |omega_m| at p_ref, the slower direction, mid-range [rad/s]
  double omega_max_rad_s = 1.0;    ///< |omega| at full duty, the faster direction, mid-range [rad/s]
  double vn_slope_per_duty = 2.5;  ///< dv_n/dp at p_ref, the steeper direction [1/duty]
  /// The soft limits' speed cap (limits.joints.<joint>.max_speed_rad_s) [rad/s]; 0 = none. The stop
  /// model is matched at the fastest the joint is let to move, min(this, omega_max_rad_s).
  double max_speed_rad_s = 0.0;
  double model_error = 0.01;         ///< the joint model's error, fraction of full duty (pwm_error_p95)
  double sensor_noise_rad = 2.5e-4;  ///< angle sample std dev of the joint's sensor(s) [rad]
  /// A lightly damped mode the joint rings at after a stop (the boom on its oil columns) [Hz];
  /// 0 = none below the loops. Not in the FOPDT model: the velocity loop is kept a factor
  /// GainRule::mode_bandwidth_factor below it.
  double mode_hz = 0.0;
  /// The dead-zone edge's spread over the postures and loads commissioning measured [duty]
  /// (velocity_estimate.valves.<joint>.<direction>.deadzone_span, the larger direction).
  double deadzone_span = 0.0;
};

/// The machine as the rule sees it: three joints and the loop's timing.
struct PlantModel {
  std::array<JointPlant, 3> joint{};  ///< boom, stick, bucket
  double command_period_s = 0.01;     ///< control period = command frame period [s]
  double sensor_period_s = 0.01;      ///< slowest inclinometer's period [s]
  double sensor_delay_s = 0.005;      ///< transport sensor -> daemon, not in the sample's stamp [s]
  std::array<bool, 3> lead_enabled{{false, true, true}};  ///< FF-PID's spool lead per joint
  /// The spool lag the lead's model uses per joint (gains.velocity_lead lag_s, else
  /// velocity_estimate.valves.<joint>.lag_s) [s]; 0 = the joint's lag_s.
  std::array<double, 3> lead_lag_s{{0.0, 0.0, 0.0}};
};

/// The rule's design targets (the defaults are the documented rule; tests vary them).
struct GainRule {
  double velocity_tau_c_per_theta = 1.0;  ///< SIMC's tight choice tau_c = theta for the velocity loop
  double position_tau_c_per_delay = 1.0;  ///< outer loops: SIMC's tight tau_c = T_v
  /// Outer loops with SIMC's integral ti = 4 (tau_c + T_v) (false: P, the inner loop's integral
  /// takes the load).
  bool position_integral = false;
  /// A joint with a mode at w_r: its velocity loop's closed-loop time constant tau_c + theta is at
  /// least this many times 1 / w_r (its bandwidth this factor below the mode).
  double mode_bandwidth_factor = 8.0;
  /// Every designed loop at least this [deg]: tau_c is raised from SIMC's tight value until met.
  double min_phase_margin_deg = 60.0;
  double min_gain_margin = 2.0;  ///< and at least this [1]
  /// The velocity loops (FF-PID and PID alone): ti = theta_v + tau and kc the largest gain whose
  /// modelled loop keeps the margins (bisection; a mode's bandwidth bound caps it); false: SIMC's
  /// kc = tau / (k (tau_c + theta_v)), ti = min(tau + theta_v / 3, 4 (tau_c + theta_v)).
  bool velocity_tightest = true;
  /// The bucket lock, a regulator (constant set-point, the boom and stick's motion its load): the
  /// tightest P loop with at least this phase margin [deg] and min_gain_margin.
  double regulator_min_phase_margin_deg = 45.0;
  /// The dig/grade loop (PI: a planned path to track and the soil's load to reject): at least this
  /// phase margin [deg], between the trackers' and the regulator's, and min_gain_margin.
  double task_min_phase_margin_deg = 50.0;
  /// The Kalman estimate's velocity lag the process noise is chosen for, in sensor periods: a lag of
  /// one period is the fastest the samples can support (a faster filter passes their noise, a slower
  /// one adds its lag to every loop that feeds the estimate back) [1].
  double estimate_lag_periods = 1.0;
};

/// Margins of one modelled loop L(s) = C(s) G(s), C = kp + ki/s + kd s,
/// G = k e^{-theta s} / (tau s + 1), times 1/s when `integrating`.
struct LoopMargins {
  double crossover_rad_s = 0.0;   ///< |L| = 1 [rad/s]
  double phase_margin_deg = 0.0;  ///< 180 deg + arg L at the crossover [deg]
  double gain_margin = 0.0;       ///< 1 / |L| where arg L = -180 deg [1] (inf when never)
};
[[nodiscard]] LoopMargins loop_margins(const core::PidGains& c, double k, double theta_s, double tau_s,
                                       bool integrating);

/// What the rule designed, and the figures that justify it.
struct DerivedGains {
  core::GainsConfig gains;  ///< every gain section (clamps: see below)
  /// The stop model's reaction time T of w T + w^2 / 2a per joint [s] (what limits.cpp computes from
  /// the valve timing: dead time + lag + a command period + the estimate's lag), for the report.
  std::array<double, 3> stop_reaction_s{};
  /// The stop model's deceleration a per joint (limits.joints.<joint>.deceleration_rad_s2)
  /// [rad/s^2]: for a joint with an identified mode w_r, w_top w_r / 2 (the oil column's coast
  /// w / w_r at full speed; w_top = min(max_speed_rad_s, omega_max_rad_s), the fastest the joint is
  /// let to move); NaN for a joint without one (it stops with its flow: the file's value stays).
  std::array<double, 3> stop_deceleration_rad_s2{};
  double angle_noise_rad = 0.0;  ///< velocity_estimate.noise.angle_noise_deg
  /// velocity_estimate.noise.accel_noise [rad/s^2 / sqrt(Hz)]: q = w_n^2 sigma sqrt(T_s) with
  /// w_n = sqrt(2) / (estimate_lag_periods T_s), the steady-state filter's velocity lag sqrt(2)/w_n.
  double accel_noise = 0.0;
  LoopMargins task{};  ///< the dig/grade loop's margins on the slowest joint
  /// The dig/grade loop's PI the rule designs per joint [1/s, 1/s^2], reported, not applied:
  /// gains.task stays the file's (the model lacks the soil's load, see gain_design.cpp).
  std::array<core::PidGains, 3> task_pi{};
  // Per joint: the velocity loop's effective dead time theta_v, the delay the outer loops see
  // T_v, and the margins of the designed velocity and position loops.
  std::array<double, 3> velocity_theta_s{};
  std::array<double, 3> velocity_tau_c_s{};  ///< SIMC's tau_c of the velocity loop's kc (>= 0) [s]
  std::array<double, 3> velocity_delay_s{};
  std::array<LoopMargins, 3> velocity{};
  std::array<LoopMargins, 3> position{};
  LoopMargins bucket_lock{};
  /// What the rule did not derive and left as the file had it, for provenance.gains.note.
  std::string not_derived;
};

/// The rule's name and version, written to provenance.gains.rule.
[[nodiscard]] const char* gain_rule_name() noexcept;

/// Designs every gain from `plant`. `base` supplies what the rule does not design (output clamps:
/// the technician's speed limits; the edge learner, which is the low-speed stage's; the lead's
/// release threshold). Throws std::invalid_argument naming the joint and field of a degenerate
/// model (a non-positive or non-finite time, gain or speed) or a design that misses the margins.
[[nodiscard]] DerivedGains derive_gains(const PlantModel& plant, const core::MachineConfig& base,
                                        const GainRule& rule = {});

/// The rule's input from a machine file: valve timing from velocity_estimate.valves.<joint>
/// {dead_time_s, lag_s} and gains.velocity_edge.<joint>.hysteresis, the joint model's slope and
/// speeds at mid-range, its fit error (provenance.joint_model.pwm_error_p95, 0.01 when none), the
/// loop's periods. The one place that knows where the identified valve model lives in the file.
[[nodiscard]] PlantModel valve_model_from(const core::MachineConfig& m);

/// Every key path the derivation writes (e.g. "gains.trajectory.boom.kp"), in file order.
[[nodiscard]] std::vector<std::string> derived_key_paths();

/// The override list of provenance.gains.overrides, split and trimmed. Throws
/// std::invalid_argument for a path the derivation does not write (a typo would silently keep
/// nothing).
[[nodiscard]] std::vector<std::string> parse_overrides(const std::string& text);

/// `m` with the derived gains written into it, except the keys its provenance.gains.overrides
/// names (kept as they are); provenance.gains says source "derived", the rule, the overrides
/// and what the rule left alone. Validated before it is returned.
[[nodiscard]] core::MachineConfig apply_derived_gains(const core::MachineConfig& m, const DerivedGains& d);

/// The derivation as a table for the operator: per joint theta_v, tau_c, the velocity and position
/// gains and the margins of the modelled loops.
[[nodiscard]] std::string format_derivation(const PlantModel& p, const DerivedGains& d);

/// valve_model_from + derive_gains + apply_derived_gains.
[[nodiscard]] core::MachineConfig rederive_gains(const core::MachineConfig& m, const GainRule& rule = {});

}  // namespace exc::calib
