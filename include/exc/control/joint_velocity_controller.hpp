// Joint velocity controller of Section IV-A: feedforward (Eq. 10) plus an incremental PID on the
// normalised velocity (Eq. 11), summed (Eq. 12). It is the stage every velocity-producing
// controller ends in: the mode manager hands it the limited joint velocity demands and sends its
// duties to the valves.
//
// Per joint j, demand omega_d [rad/s], estimate theta [rad] and omega [rad/s]:
//   p_f   = v_n^-1(omega_d / (k_s omega_m(theta)))           Eq. (10); k_s = 1 unless adapting
//   e_n   = (omega_d - omega) / |omega_m(theta)|              the normalised error of Eq. (11)
//   u     = sum_t delta_pid(e_n)                              Eq. (11), core::IncrementalPid
//   FF-PID: p' = v_n^-1((omega_d / k_s + u |omega_m|) / omega_m(theta))   Eq. (12), see below
//   PID:    p' = clamp(u, -1, 1);  FF: p' = p_f
// omega_m(theta) is the joint model's speed at p_ref in the direction of the demand, so e_n is
// dimensionless ("unit normalised velocity" = the speed of the reference duty at this angle) and
// the gains' units say so: kp [1 / unit normalised velocity], ki [1 / (unit n.v. * s)],
// kd [s / unit n.v.], the output u being a normalised velocity (FF-PID) or a duty (PID alone).
// Eq. (12) as printed sums duties, p' = p_f + p_pid; here the PID corrects the normalised demand
// and the sum goes through the same inverse valve curve as the feedforward, so the loop gain is kp
// in (rad/s) / (rad/s) at every angle and duty. With a commissioned joint model the slope dv_n/dp
// is 4-5 at high duty, and the duty sum made the stick limit-cycle at 5 Hz (exc-bench velocity on
// ze205e: FF-PID stick steps 0.081 rad/s against FF's 0.042; through v_n^-1, 0.041).
// JointVelocityResult::feedback is p' - p_f, the duty the PID added (Eq. 12's p_pid), lead the
// duty the spool-lag compensation added on top (below).
//
// Deliberate behaviours (each a test in test/control/joint_velocity_controller_test.cpp)
//   - mode: kFeedforward (p_pid = 0), kPid (p_f = 0), kFfPid (both): the paper's comparison;
//   - |omega_d| < zero_demand_rad_s is a stop: exactly zero duty (the closed valve holds the
//     cylinder) and the integrator is cleared; with the spool-lag compensation, after the brake
//     that shuts the modelled spool (a few cycles); a non-finite input is zero duty at once;
//   - a demanded sign change (or a start from a stop) clears the integrator: what it had learnt
//     belongs to the other direction's valve side, dead zone and hysteresis (3-5 %); the
//     feedforward jumps straight across the dead zone to the new direction's opening;
//   - anti-windup: the PID's output range is narrowed each cycle to what the valve has left: in
//     FF-PID from a corrected demand of zero (a closed valve, never a push the other way across
//     the dead zone) to the model's speed at full duty, within the gains' own clamp; alone,
//     [-1, 1]; with the gains' strategy (conditional integration by default), so a saturated valve
//     does not wind the integrator;
//   - beyond the paper, selectable (adapt.enabled): online adaptation of the velocity gain k_s of
//     each joint and direction, omega = k_s omega_m(theta) v_n(p), by recursive least squares with
//     forgetting on (omega_measured, omega_predicted(delayed by the valve chain)) while the joint
//     moves, bounded to [k_min, k_max]. It corrects the feedforward for a machine whose speed
//     differs from its calibration (oil temperature, load, gravity on one side).
//   - beyond the paper, FF-PID only (lead.lag_s > lead.target_s): spool-lag compensation
//     (SpoolLead): the feedforward's valve opening is overdriven through a first-order model of
//     the spool so that the spool follows it with target_s instead of lag_s: a full-duty burst at
//     a start, a brake past the centre at a stop or reversal, never more than lands the modelled
//     spool on its demand; the PID's correction is added unamplified;
//   - beyond the paper, FF-PID only (edge.gain_per_s > 0, edge.hysteresis > 0): the learnt
//     dead-zone edge and the hysteresis inverse (DeadZoneEdge) for slow demands;
//   - beyond the paper, FF-PID only (dither.margin > 0): slow demands are met by pulsing the valve
//     between closed (exactly zero duty) and a fixed opening a margin beyond the fitted dead zone
//     (EdgeDither), the pulse density set by the corrected demand: bounded amplitude, no learnt
//     state, a stop is exactly zero duty at once, a reversal sends only the new side's levels;
//   - PID alone uses its own gains (pid_only) when set: the paper's plain PID tuned as one;
//   - bumpless(): initialises the integrator so the first duty equals the outgoing controller's
//     (and the modelled spool so the compensation adds nothing at the switch, and the model pilot
//     so the hysteresis inverse adds nothing either).
//
// update() is allocation-, lock- and exception-free; fixed-size state; not thread-safe.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "exc/core/arm_model.hpp"
#include "exc/core/joint_model.hpp"
#include "exc/core/pid.hpp"

namespace exc::core {
struct MachineConfig;
}

namespace exc::control {

enum class VelocityControlMode : std::uint8_t {
  kFeedforward = 0,  ///< Eq. (10) only
  kPid = 1,          ///< Eq. (11) only
  kFfPid = 2,        ///< Eq. (12): both (the paper's controller)
};

[[nodiscard]] const char* to_string(VelocityControlMode m) noexcept;

/// Online adaptation of the joint's velocity gain (beyond the paper).
struct VelocityAdaptation {
  bool enabled = false;
  double time_constant_s = 1.5;   ///< forgetting time of the least-squares fit [s]
  double delay_s = 0.12;          ///< valve dead time + lag: duty -> measured motion [s]
  double min_speed_rad_s = 0.05;  ///< adapt only while the predicted speed exceeds this [rad/s]
  double k_min = 0.6;             ///< bounds of the gain [1]
  double k_max = 1.6;
};

/// Spool-lag compensation (beyond the paper; FF-PID only). The main spool follows its pilot's
/// demand with a first-order lag of lag_s (60-120 ms on these valves); the duty overdrives the
/// pilot so that the spool, as a first-order model driven by the duties actually sent predicts it,
/// follows the FF-PID's opening with target_s instead:
///   o   = opening of the FF-PID duty beyond its dead zone, signed    [fraction of the spool stroke]
///   u   = clamp(x + (lag_s / target_s) (o - x), -1, 1)                 the opening sent
///   x  += (u - x) (1 - exp(-dt / lag_s))                               the modelled spool
/// At a start u is a full-duty burst until x nears o; at a stop or a reversal the pilot is driven
/// past the centre for the few cycles x needs to reach zero (a brake, not a push: x itself never
/// crosses zero on the model), then the duty is exactly zero once |x| < release. Off (the paper's
/// FF-PID) unless 0 < target_s < lag_s.
struct SpoolLead {
  double lag_s = 0.0;      ///< the spool's first-order time constant (machine file) [s]; 0 = off
  double target_s = 0.03;  ///< time constant the compensated spool follows its demand with [s]
  double release = 0.01;   ///< |modelled opening| below which a stop is exactly zero duty [1]
};

/// Learnt dead-zone edge (beyond the paper; FF-PID only). The fitted dead zone of Eq. (9) is
/// where the sweep saw motion start, a few per cent of duty off the valve's true edge (the pilot's
/// hysteresis alone moves it by +-h/2, oil temperature and load by more): at the fitted edge the
/// boom already runs at 0.02 rad/s on ze205e, so demands of 0.005-0.02 rad/s (line tracking at
/// 0.15 m/s) could only be met by switching the valve on and off. Per joint and direction an
/// offset delta of the edge is learnt while the joint is demanded slowly, and kept across stops
/// and starts (the PID's integrator is cleared at each; delta is what the valve is):
///   |p| += delta * taper(|p|),  taper = 1 at the edge, falling linearly to 0 at p_ref
///   d delta / dt = -gain_per_s * (s omega - |omega_d|) / |omega_m(theta)|   clamped to +-band
/// learnt only while |omega_d| <= max_fraction |omega_m|, settle_s after a start or reversal (the
/// valve's dead time and lag are not the edge) and with a finite estimate. Off when gain_per_s = 0.
/// Hysteresis (the pilot stage's play of width h: the pilot follows the duty only once the duty
/// leaves a band of h around it) is inverted on the duty sent: a model pilot x of the duties
/// sent; a desired duty d != x is sent as d + sign(d - x) h/2, so the pilot lands on d; a stop is
/// still exactly zero duty. Without it, each turn of the duty's change (the PID slowing a slow
/// joint, then speeding it again) crossed h of duty doing nothing: the boom stuck for 0.4 s, broke
/// away, overshot (line tracking on ze205e). Off when hysteresis = 0.
struct DeadZoneEdge {
  double gain_per_s = 0.0;     ///< learning rate [duty / (unit normalised velocity s)]; 0 = off
  double band = 0.05;          ///< |delta| at most [duty fraction]
  double max_fraction = 0.25;  ///< learn while |omega_d| <= this fraction of |omega_m| [1]
  double settle_s = 0.3;       ///< not within this long of a start or reversal [s]
  double hysteresis = 0.0;     ///< the pilot's play width h the duty is corrected for [duty]; 0 = off
};

/// Low-speed dither at the dead-zone edge (beyond the paper; FF-PID only; docs/CONTROL.md has the
/// rule from the valve model and the measured figures). The fitted dead zone
/// of Eq. (9) is where the sweep saw motion start, and v_n rises from zero there; the valve's true
/// edge is a few per cent of duty off it (the pilot's play h moves it by h/2, the fit by more), so
/// at the fitted edge a boom already runs at 0.02-0.05 rad/s and no continuous duty the FF-PID can
/// send gives the 0.005-0.02 rad/s a line or a grade asks for: the duty can only be 0 or >= the
/// edge. Instead, a corrected demand w_cmd slower than the on-level's speed w_on is sent as a
/// pulse train (PWM on the PWM frame) between an off-level inside the dead zone and an on-level
/// beyond it:
///   p_on  = dead zone + margin (plus DeadZoneEdge's offset)       the on-level, signed [duty]
///   p_off = max(dead zone - off_margin, 0), same side              the off-level [duty]
///   w_on  = |Eq. (9) at p_on, theta|                               the model's speed there [rad/s]
///   f     = |w_cmd| / w_on in (0, 1)                               the pulse density [1]
///   each cycle acc += f (acc <= n); an on-pulse of n = max(1, round(min_on_s / dt)) cycles at
///   p_on starts when acc >= n (acc -= n), else the duty is p_off
/// The spool's lag averages the pulses: the mean opening, hence the mean speed, rises continuously
/// with f from the off-level's (zero: it is inside the dead zone) to w_on at f = 1, where the
/// continuous v_n^-1 takes over at the same duty p_on. Why the off-level is not zero: where the
/// spool's overlap (the dead zone) lies behind its lag, as on a real spool, a pulse from zero is
/// spent crossing the overlap; from just inside it the pulses cross the edge and the mean spool
/// position moves through it (classic dither of an overlapped valve). Where the dead zone lies
/// before the lag (a pilot preload), each pulse opens the valve at once and any off-level inside
/// the dead zone is closed. The off-level must stay closed through the play and the fit's error,
/// hence off_margin about twice the play. The FF-PID's loop closes around the pulse density (its
/// integrator corrects the model's speed at p_on as it corrects everything else): nothing is
/// learnt, whatever the PID asks the valve is never driven beyond p_on while the demand is slow,
/// and a demand of zero (a stop) is exactly zero duty in the same cycle, a reversal starts from
/// the other side's levels. A start or a reversal fires its first pulse after half a pulse period
/// (the accumulator starts half full: a position loop flipping a tiny demand's sign about zero
/// fires nothing), a demand falling from the continuous range below w_on at once (full). The spool-lag
/// compensation and the hysteresis inverse are bypassed while pulsing (their models still see
/// the duties sent). Off when margin = 0.
struct EdgeDither {
  double margin = 0.0;      ///< on-level beyond the fitted dead zone [duty fraction]; 0 = off
  double off_margin = 1.0;  ///< off-level this far inside the dead zone [duty fraction]; >= it: 0
  double min_on_s = 0.0;    ///< shortest on-pulse [s]; 0 = one control period
};

/// Settings of one joint.
struct JointVelocityGains {
  /// Eq. (11) on the normalised error: kp [1 / unit normalised velocity], ki [1 / (unit n.v. s)],
  /// kd [s / unit n.v.]; output clamp of u [unit normalised velocity in FF-PID, duty alone].
  core::PidGains pid{1.0, 10.0, 0.0, -0.5, 0.5, core::AntiWindup::kConditionalIntegration, 0.0};
  double zero_demand_rad_s = 1e-3;  ///< smaller |omega_d| is a stop: zero duty [rad/s]
  bool reset_on_reversal = true;    ///< clear the integrator on a demanded sign change
  SpoolLead lead;                   ///< FF-PID's spool-lag compensation (off by default)
  DeadZoneEdge edge;                ///< FF-PID's learnt dead-zone edge (off by default)
  EdgeDither dither;                ///< FF-PID's low-speed dither at the edge (off by default)
  /// PID alone's own gains (the paper's plain PID: the normalised error to the duty, no
  /// feedforward): kp [duty / unit n.v.], ki [duty / (unit n.v. s)], kd [duty s / unit n.v.],
  /// clamp in duty. Unset (all gains 0) = the FF-PID's `pid` (how earlier files behaved).
  core::PidGains pid_only{0.0, 0.0, 0.0, -1.0, 1.0, core::AntiWindup::kConditionalIntegration, 0.0};
  VelocityAdaptation adapt;
};

struct JointVelocitySettings {
  VelocityControlMode mode = VelocityControlMode::kFfPid;
  std::array<JointVelocityGains, 3> joint{};
};

/// nullptr when s is usable, otherwise a static message naming the bad field.
[[nodiscard]] const char* validate(const JointVelocitySettings& s) noexcept;

/// The FF-PID stage's settings from a loaded machine file: gains.velocity (the FF-PID's PID, in
/// duty per unit normalised velocity), velocity_lead (its lag from velocity_estimate.valve unless
/// the file gives one), velocity_edge, velocity_dither and velocity_pid. Start-up only.
[[nodiscard]] JointVelocitySettings velocity_settings_from(const core::MachineConfig& m) noexcept;

/// What one update() did, per joint (for logs, tests and exc-bench).
struct JointVelocityResult {
  std::array<double, 3> duty{};               ///< p' of Eq. (12) [fraction]
  std::array<double, 3> feedforward{};        ///< p_f of Eq. (10)
  std::array<double, 3> feedback{};           ///< p_pid of Eq. (11)
  std::array<double, 3> lead{};               ///< duty the spool-lag compensation added
  std::array<double, 3> gain{1.0, 1.0, 1.0};  ///< k_s used by the feedforward this cycle
  std::array<double, 3> dither{};             ///< EdgeDither's pulse density f this cycle, 0 = not pulsing
};

class JointVelocityController {
 public:
  /// Settings that fail validate() give a controller whose update() returns zero duty.
  JointVelocityController(const core::JointModels& models, const JointVelocitySettings& settings) noexcept;

  /// One cycle: demands omega_d, estimate theta and omega, dt [s] > 0.
  [[nodiscard]] JointVelocityResult update(const Eigen::Vector3d& omega_desired,
                                           const core::JointVector& theta, const Eigen::Vector3d& omega,
                                           double dt_s) noexcept;

  /// Bumpless take-over of joint j: the next update with demand omega_desired at theta gives
  /// duty_now (as far as the PID's output clamp allows).
  void bumpless(int joint, double duty_now, double theta, double omega_desired) noexcept;

  /// Integrators and direction memory cleared (adapted gains are kept: they describe the machine).
  void reset() noexcept;
  /// Adapted gains back to 1 as well.
  void reset_adaptation() noexcept;

  /// The play inverse of gains.velocity_edge.<joint>.hysteresis on (default) or off. Off, the duty is
  /// sent as the stage computed it and the model pilot still follows the play (so the inverse picks up
  /// from the valve's true state when it is switched on again). ModeManager turns it off in Cartesian
  /// teleop: the operator's tip-speed loop (Eq. 14) closes around the play itself there, and the
  /// inverse's h/2 step at every boom reversal doubled the rectangle's tip error on a commissioned
  /// family plant (docs/CONTROL.md).
  void set_play_inverse(bool on) noexcept { play_inverse_ = on; }
  [[nodiscard]] const JointVelocitySettings& settings() const noexcept { return settings_; }
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  /// Adapted gain of joint j in the direction of sign (> 0 positive).
  [[nodiscard]] double adapted_gain(int joint, double sign) const noexcept;
  /// Learnt dead-zone edge offset of joint j in the direction of sign [duty fraction] (DeadZoneEdge).
  [[nodiscard]] double edge_offset(int joint, double sign) const noexcept;

 private:
  static constexpr int kDelayCapacity = 64;
  struct Adapt {
    std::array<double, 2> sxy{};  // [positive, negative] direction sums of omega * omega_hat
    std::array<double, 2> sxx{};  // sums of omega_hat^2
    std::array<double, 2> k{1.0, 1.0};
    std::array<double, kDelayCapacity> pred{};   // predicted omega, newest at head-1
    std::array<double, kDelayCapacity> age_s{};  // time since each entry was pushed
    int head = 0;
    int count = 0;
  };
  struct Joint {
    core::IncrementalPid pid;
    int last_sign = 0;             // sign of the previous demand; 0 = stopped
    double spool = 0.0;            // modelled spool opening under the duties sent, signed [1] (SpoolLead)
    std::array<double, 2> edge{};  // learnt dead-zone edge offsets [positive, negative] (DeadZoneEdge)
    double since_start_s = 0.0;    // time moving in last_sign's direction [s]
    double pilot = 0.0;            // model pilot under the duties sent (DeadZoneEdge::hysteresis)
    double dither_acc = -1.0;      // EdgeDither's pulse accumulator [cycles of on-pulse]; < 0: closed start
    int dither_on_left = 0;        // cycles of the current on-pulse still to send
    Adapt adapt;
  };
  void reset_adapt(Adapt& a) const noexcept;
  double lead_step(int j, double duty, double p_f, double dt_s) noexcept;
  double hysteresis_step(int j, double duty) noexcept;
  double dither_step(int j, double density, double p_on, double p_off, double dt_s) noexcept;
  void dither_reset(int j, bool open) noexcept;
  void pulse_models_step(int j, double sent, double dt_s) noexcept;
  void adapt_step(int j, double theta, double omega, double duty, double dt_s) noexcept;
  /// The duty a joint's feedback stage asks for, and the pulse train when it dithers.
  struct Demand {
    double duty = 0.0;
    double density = 0.0;  // EdgeDither's pulse density, 0 = the continuous duty
    double p_on = 0.0;
    double p_off = 0.0;
  };
  /// One joint's cycle as the feedback stage sees it.
  struct JointCycle {
    double wd;        // demand [rad/s]
    double th;        // angle [rad]
    double w;         // estimated speed [rad/s]
    double wm;        // |omega_m(theta)| in the demand's direction [rad/s]
    double w_ff;      // what the model must deliver [rad/s]
    double delta;     // learnt dead-zone edge offset [duty]
    int sign;         // the demand's sign
    std::size_t dir;  // 0 positive, 1 negative
  };
  Demand ffpid_demand(int j, const JointCycle& c, double dt_s) noexcept;
  void update_joint(int j, double wd, double th, double w, double dt_s, JointVelocityResult& r) noexcept;

  core::JointModels models_;
  JointVelocitySettings settings_;
  bool ok_ = false;
  bool play_inverse_ = true;  // set_play_inverse
  std::array<Joint, 3> joints_;
};

}  // namespace exc::control
