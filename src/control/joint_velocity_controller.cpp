#include "exc/control/joint_velocity_controller.hpp"

#include <algorithm>
#include <cmath>

#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

int sign_of(double x) noexcept {
  return x > 0.0 ? 1 : (x < 0.0 ? -1 : 0);
}

bool finite_pos(double x) noexcept {
  return std::isfinite(x) && x > 0.0;
}

// A prior of one "pseudo-sample" at k = 1 so the fit starts at the calibrated model and moves
// away only as evidence accumulates ((rad/s)^2: a slow joint's squared speed).
constexpr double kPriorWeight = 0.0025;

// EdgeDither's accumulator when full: dither_step clamps it to one pulse.
constexpr double kDitherFull = 1e9;

// The valve's opening beyond the dead zone of the duty's side, signed like the duty [-1, 1]: the
// model's dead zone is where the joint starts to move, i.e. where the spool starts to open.
double opening_of(const core::JointModel& m, double duty) noexcept {
  if (duty == 0.0) return 0.0;
  const double dz = duty > 0.0 ? m.positive.deadzone : m.negative.deadzone;
  const double o = std::max(std::abs(duty) - dz, 0.0) / std::max(1.0 - dz, 1e-6);
  return duty > 0.0 ? o : -o;
}

// Inverse of opening_of for a non-zero opening; zero opening is a closed valve: duty 0.
double duty_of(const core::JointModel& m, double opening) noexcept {
  if (opening == 0.0) return 0.0;
  const double dz = opening > 0.0 ? m.positive.deadzone : m.negative.deadzone;
  const double d = dz + std::min(std::abs(opening), 1.0) * (1.0 - dz);
  return opening > 0.0 ? d : -d;
}

// DeadZoneEdge: the duty's magnitude moved by the learnt edge offset delta, fully at the fitted
// dead zone and not at all from p_ref up (the offset is the valve's edge, not its gain). Monotone
// in |duty| while |delta| < p_ref - dead zone (validate bounds delta well below that).
double edge_taper(const core::JointModel& m, double duty, double& dz, double& span) noexcept {
  dz = duty > 0.0 ? m.positive.deadzone : m.negative.deadzone;
  span = std::max(m.p_ref - dz, 1e-6);
  return std::clamp(1.0 - (std::abs(duty) - dz) / span, 0.0, 1.0);
}

double edge_shift(const core::JointModel& m, double duty, double delta) noexcept {
  if (duty == 0.0 || delta == 0.0) return duty;
  double dz = 0.0, span = 1.0;
  const double taper = edge_taper(m, duty, dz, span);
  const double mag = std::clamp(std::abs(duty) + delta * taper, 0.0, 1.0);
  return duty > 0.0 ? mag : -mag;
}

// Inverse of edge_shift (for the bumpless switch): the duty before the shift.
double edge_unshift(const core::JointModel& m, double shifted, double delta) noexcept {
  if (shifted == 0.0 || delta == 0.0) return shifted;
  const double dz = shifted > 0.0 ? m.positive.deadzone : m.negative.deadzone;
  const double span = std::max(m.p_ref - dz, 1e-6);
  const double a = std::abs(shifted);
  double mag = a;
  if (a < m.p_ref) mag = std::max((a - delta * (1.0 + dz / span)) / (1.0 - delta / span), dz);
  return shifted > 0.0 ? mag : -mag;
}

// The PID's gains in the controller's mode: PID alone has its own (the paper's plain PID, tuned as
// one), unless unset (all zero), then the FF-PID's as before.
const core::PidGains& mode_pid(const JointVelocityGains& g, VelocityControlMode mode) noexcept {
  const bool own = g.pid_only.kp > 0.0 || g.pid_only.ki > 0.0 || g.pid_only.kd > 0.0;
  return mode == VelocityControlMode::kPid && own ? g.pid_only : g.pid;
}

}  // namespace

const char* to_string(VelocityControlMode m) noexcept {
  switch (m) {
    case VelocityControlMode::kFeedforward:
      return "ff";
    case VelocityControlMode::kPid:
      return "pid";
    case VelocityControlMode::kFfPid:
      return "ffpid";
  }
  return "unknown";
}

const char* validate(const JointVelocitySettings& s) noexcept {
  if (s.mode != VelocityControlMode::kFeedforward && s.mode != VelocityControlMode::kPid &&
      s.mode != VelocityControlMode::kFfPid) {
    return "joint velocity: mode is not a known mode";
  }
  for (const JointVelocityGains& g : s.joint) {
    if (core::validate(g.pid) != nullptr)
      return "joint velocity: pid gains invalid (finite, >= 0, min < max)";
    if (!(g.pid.output_min <= 0.0 && g.pid.output_max >= 0.0)) {
      return "joint velocity: pid output clamp must contain 0";
    }
    if (core::validate(g.pid_only) != nullptr ||
        !(g.pid_only.output_min <= 0.0 && g.pid_only.output_max >= 0.0)) {
      return "joint velocity: pid_only gains invalid (finite, >= 0, min < max, clamp containing 0)";
    }
    const DeadZoneEdge& e = g.edge;
    if (!(std::isfinite(e.gain_per_s) && e.gain_per_s >= 0.0 && std::isfinite(e.band) && e.band >= 0.0 &&
          e.band < 0.5 && std::isfinite(e.max_fraction) && e.max_fraction > 0.0 && e.max_fraction <= 1.0 &&
          std::isfinite(e.settle_s) && e.settle_s >= 0.0 && std::isfinite(e.hysteresis) &&
          e.hysteresis >= 0.0 && e.hysteresis <= 0.2)) {
      return "joint velocity: edge needs gain_per_s >= 0, 0 <= band < 0.5, 0 < max_fraction <= 1, settle_s "
             ">= 0, "
             "0 <= hysteresis <= 0.2";
    }
    if (!(std::isfinite(g.dither.margin) && g.dither.margin >= 0.0 && g.dither.margin < 0.5 &&
          std::isfinite(g.dither.off_margin) && g.dither.off_margin >= 0.0 && g.dither.off_margin <= 1.0 &&
          std::isfinite(g.dither.min_on_s) && g.dither.min_on_s >= 0.0 && g.dither.min_on_s <= 0.5)) {
      return "joint velocity: dither needs 0 <= margin < 0.5, 0 <= off_margin <= 1, 0 <= min_on_s <= 0.5";
    }
    if (!(std::isfinite(g.zero_demand_rad_s) && g.zero_demand_rad_s >= 0.0)) {
      return "joint velocity: zero_demand_rad_s must be finite and >= 0";
    }
    if (!(std::isfinite(g.lead.lag_s) && g.lead.lag_s >= 0.0 && finite_pos(g.lead.target_s) &&
          std::isfinite(g.lead.release) && g.lead.release >= 0.0 && g.lead.release < 1.0)) {
      return "joint velocity: lead needs lag_s >= 0, target_s > 0, 0 <= release < 1";
    }
    const VelocityAdaptation& a = g.adapt;
    if (!finite_pos(a.time_constant_s)) return "joint velocity: adapt.time_constant_s must be > 0";
    if (!(std::isfinite(a.delay_s) && a.delay_s >= 0.0 && a.delay_s <= 0.5)) {
      return "joint velocity: adapt.delay_s must be in [0, 0.5] s";
    }
    if (!finite_pos(a.min_speed_rad_s)) return "joint velocity: adapt.min_speed_rad_s must be > 0";
    if (!(finite_pos(a.k_min) && std::isfinite(a.k_max) && a.k_min <= 1.0 && a.k_max >= 1.0)) {
      return "joint velocity: adapt bounds need 0 < k_min <= 1 <= k_max";
    }
  }
  return nullptr;
}

JointVelocitySettings velocity_settings_from(const core::MachineConfig& m) noexcept {
  JointVelocitySettings s;
  // Eq. (11) feeds back the normalised error (omega_d - omega) / |omega_m(theta)|: the machine
  // file's velocity gains are in those units (gains.velocity.*: duty per unit normalised velocity).
  for (std::size_t j = 0; j < 3; ++j) {
    s.joint[j].pid = m.gains.velocity[j];
    // The FF-PID's spool-lag compensation models the spool the velocity estimate models; not on
    // the boom, whose 1.6 Hz ringing the sharper start and brake excite (exc-bench velocity on four
    // commissioned plants: boom steps 0.036-0.057 rad/s without, 0.050-0.076 with).
    // Optional machine-file keys (gains.velocity_lead / velocity_edge / velocity_pid, docs/CONFIG.md).
    const core::GainsConfig::VelocityLead& lead = m.gains.velocity_lead[j];
    s.joint[j].lead.lag_s =
        !lead.enabled ? 0.0 : (lead.lag_s > 0.0 ? lead.lag_s : m.velocity_estimate.valve[j].lag_s);
    s.joint[j].lead.target_s = lead.target_s;
    s.joint[j].lead.release = lead.release;
    const core::GainsConfig::VelocityEdge& edge = m.gains.velocity_edge[j];
    s.joint[j].edge = {edge.gain_per_s, edge.band, edge.max_fraction, edge.settle_s, edge.hysteresis};
    const core::GainsConfig::VelocityDither& dither = m.gains.velocity_dither[j];
    s.joint[j].dither = {dither.margin, dither.off_margin, dither.min_on_s};
    s.joint[j].pid_only = m.gains.velocity_pid[j];
  }
  return s;
}

JointVelocityController::JointVelocityController(const core::JointModels& models,
                                                 const JointVelocitySettings& settings) noexcept
    : models_(models), settings_(settings), ok_(validate(settings) == nullptr) {
  for (std::size_t j = 0; j < 3; ++j) {
    if (ok_) (void)joints_[j].pid.set_gains(mode_pid(settings_.joint[j], settings_.mode));
    reset_adapt(joints_[j].adapt);
  }
}

void JointVelocityController::reset_adapt(Adapt& a) const noexcept {
  a = Adapt{};
  a.sxx = {kPriorWeight, kPriorWeight};
  a.sxy = {kPriorWeight, kPriorWeight};
}

void JointVelocityController::reset() noexcept {
  for (Joint& j : joints_) {
    j.pid.reset();
    j.last_sign = 0;
    j.spool = 0.0;
    j.since_start_s = 0.0;
    j.pilot = 0.0;
    j.dither_acc = -1.0;  // closed: dither_reset(j, false)
    j.dither_on_left = 0;
  }
}

void JointVelocityController::dither_reset(int j, bool open) noexcept {
  Joint& jt = joints_[static_cast<std::size_t>(j)];
  // From an open valve (a demand falling below the on-level's speed) full: dither_step clamps it
  // to one pulse and the first pulsing cycle fires at once, no gap in the flow. From a closed
  // valve (a start or a reversal) half a pulse: the first pulse comes after half a pulse period,
  // so a slow start does not wait a whole one, and a position loop dithering its demand's sign
  // about zero (a joint at rest on its path) fires no pulse on every sign change.
  jt.dither_acc = open ? kDitherFull : -1.0;
  jt.dither_on_left = 0;
}

double JointVelocityController::dither_step(int j, double f, double p_on, double p_off,
                                            double dt_s) noexcept {
  const auto k = static_cast<std::size_t>(j);
  Joint& jt = joints_[k];
  const double n = std::max(1.0, std::round(settings_.joint[k].dither.min_on_s / dt_s));
  // First-order sigma-delta: the on-cycles sent so far trail f times the cycles by less than one
  // pulse, so the pulse density is f over any window of a few pulses (no drift, no limit cycle
  // of its own); the accumulator holds less than one pulse beyond the one due (a full one is
  // clamped to it), so a density that falls does not leave a debt of pulses to pay out.
  if (jt.dither_acc < 0.0) jt.dither_acc = 0.5 * n;  // dither_reset from a closed valve
  jt.dither_acc = std::min(jt.dither_acc, n) + std::clamp(f, 0.0, 1.0);
  if (jt.dither_on_left > 0) {
    --jt.dither_on_left;
    return p_on;
  }
  if (jt.dither_acc >= n) {
    jt.dither_acc -= n;
    jt.dither_on_left = static_cast<int>(n) - 1;
    return p_on;
  }
  return p_off;
}

double JointVelocityController::hysteresis_step(int j, double duty) noexcept {
  const auto k = static_cast<std::size_t>(j);
  Joint& jt = joints_[k];
  const double h = settings_.mode == VelocityControlMode::kFfPid ? settings_.joint[k].edge.hysteresis : 0.0;
  if (!(h > 0.0)) return duty;
  const double half = 0.5 * h;
  if (!play_inverse_) {  // the model pilot keeps following the valve's play under the plain duty
    if (duty > jt.pilot + half) jt.pilot = duty - half;
    if (duty < jt.pilot - half) jt.pilot = duty + half;
    return duty;
  }
  // The inverse of the play: a duty away from the model pilot is sent h/2 beyond it, so the
  // pilot (which trails the duty by h/2 once it moves) lands on it; a stop stays exactly zero.
  double u = duty;
  if (duty != 0.0 && duty > jt.pilot) u = std::min(duty + half, 1.0);
  if (duty != 0.0 && duty < jt.pilot) u = std::max(duty - half, -1.0);
  if (u > jt.pilot + half) jt.pilot = u - half;  // the play operator, as the valve applies it
  if (u < jt.pilot - half) jt.pilot = u + half;
  return u;
}

void JointVelocityController::pulse_models_step(int j, double sent, double dt_s) noexcept {
  const auto k = static_cast<std::size_t>(j);
  Joint& jt = joints_[k];
  const JointVelocityGains& g = settings_.joint[k];
  const double half = 0.5 * g.edge.hysteresis;
  if (sent > jt.pilot + half) jt.pilot = sent - half;  // the play operator, as in hysteresis_step
  if (sent < jt.pilot - half) jt.pilot = sent + half;
  if (g.lead.lag_s > g.lead.target_s) {
    jt.spool += (opening_of(models_[k], sent) - jt.spool) * (1.0 - std::exp(-dt_s / g.lead.lag_s));
  }
}

double JointVelocityController::lead_step(int j, double duty, double p_f, double dt_s) noexcept {
  const auto k = static_cast<std::size_t>(j);
  const SpoolLead& l = settings_.joint[k].lead;
  Joint& jt = joints_[k];
  if (settings_.mode != VelocityControlMode::kFfPid || !(l.lag_s > l.target_s)) return duty;
  const core::JointModel& m = models_[k];
  // The lead acts on the feedforward's opening only: amplifying the PID's correction as well
  // (lag/target = 2-3 at high frequency) made the bucket limit-cycle at 5 Hz on ze205e.
  const double o_f = opening_of(m, p_f);
  const double a = 1.0 - std::exp(-dt_s / l.lag_s);  // the modelled spool's step response in one cycle
  // The gain lag/target, but never more than lands the modelled spool on o_f in one cycle (1/a):
  // the model's spool never overshoots its demand, so a brake never crosses the centre on it.
  double u_f = std::clamp(jt.spool + std::min(l.lag_s / l.target_s, 1.0 / a) * (o_f - jt.spool), -1.0, 1.0);
  // A brake ends where the modelled spool is closed: from then on a stop is a closed valve.
  if (o_f == 0.0 && std::abs(jt.spool) <= l.release) u_f = 0.0;
  jt.spool += (u_f - jt.spool) * a;
  if (o_f == 0.0 && u_f == 0.0) jt.spool = 0.0;
  const double o = opening_of(m, duty);
  if (o == 0.0 && u_f == 0.0) return 0.0;
  return duty_of(m, std::clamp(o + (u_f - o_f), -1.0, 1.0));
}

void JointVelocityController::reset_adaptation() noexcept {
  for (Joint& j : joints_) {
    reset_adapt(j.adapt);
    j.edge = {0.0, 0.0};
  }
}

double JointVelocityController::edge_offset(int joint, double sign) const noexcept {
  if (joint < 0 || joint > 2) return 0.0;
  return joints_[static_cast<std::size_t>(joint)].edge[sign >= 0.0 ? 0 : 1];
}

double JointVelocityController::adapted_gain(int joint, double sign) const noexcept {
  if (joint < 0 || joint > 2) return 1.0;
  return joints_[static_cast<std::size_t>(joint)].adapt.k[sign >= 0.0 ? 0 : 1];
}

void JointVelocityController::bumpless(int joint, double duty_now, double theta,
                                       double omega_desired) noexcept {
  if (!ok_ || joint < 0 || joint > 2 || !std::isfinite(duty_now)) return;
  const auto k = static_cast<std::size_t>(joint);
  Joint& jt = joints_[k];
  const int s = std::abs(omega_desired) < settings_.joint[k].zero_demand_rad_s ? 0 : sign_of(omega_desired);
  // The model pilot where the outgoing duty holds it: the next duty equal to duty_now is sent as is.
  jt.pilot = std::clamp(duty_now, -1.0, 1.0);
  // Pulsing continues from an open valve at once, from a closed one after half a pulse period.
  jt.dither_acc = duty_now != 0.0 ? kDitherFull : -1.0;
  jt.dither_on_left = 0;
  // The spool-lag compensation's modelled spool: where the outgoing duty holds it (long enough
  // ago) at a stop, else where the feedforward asks for, so the lead adds nothing at the switch.
  jt.spool = s == 0 ? opening_of(models_[k], std::clamp(duty_now, -1.0, 1.0))
                    : opening_of(models_[k], models_[k].feedforward_duty(
                                                 theta, omega_desired / jt.adapt.k[s > 0 ? 0 : 1]));
  if (s == 0) {
    jt.pid.reset();
    jt.last_sign = 0;
    return;
  }
  if (settings_.mode == VelocityControlMode::kPid) {
    jt.pid.reset_to(duty_now);
  } else if (settings_.mode == VelocityControlMode::kFfPid) {
    // u such that v_n^-1 of the corrected demand gives duty_now: the model's speed at duty_now
    // (before the learnt edge's shift, which the next update applies again).
    const double wm = std::abs(models_[k].omega_m(theta, s));
    const double w_ff = omega_desired / jt.adapt.k[s > 0 ? 0 : 1];
    const double unshifted = edge_unshift(models_[k], duty_now, jt.edge[s > 0 ? 0 : 1]);
    if (wm > 1e-6) jt.pid.reset_to((models_[k].velocity(theta, unshifted) - w_ff) / wm);
  }
  jt.last_sign = s;  // the next update must not clear what was just set
}

void JointVelocityController::adapt_step(int j, double theta, double omega, double duty,
                                         double dt_s) noexcept {
  const auto k = static_cast<std::size_t>(j);
  const VelocityAdaptation& cfg = settings_.joint[k].adapt;
  Adapt& a = joints_[k].adapt;
  for (int i = 0; i < a.count; ++i) a.age_s[static_cast<std::size_t>(i)] += dt_s;
  a.pred[static_cast<std::size_t>(a.head)] = models_[k].velocity(theta, duty);  // Eq. (9), k_s = 1
  a.age_s[static_cast<std::size_t>(a.head)] = 0.0;
  a.head = (a.head + 1) % kDelayCapacity;
  a.count = std::min(a.count + 1, kDelayCapacity);
  // The entry whose age is nearest the valve chain's delay: what the measurement now answers to.
  double best = -1.0;
  double pred = 0.0;
  for (int i = 0; i < a.count; ++i) {
    const double d = std::abs(a.age_s[static_cast<std::size_t>(i)] - cfg.delay_s);
    if (best < 0.0 || d < best) {
      best = d;
      pred = a.pred[static_cast<std::size_t>(i)];
    }
  }
  if (best < 0.0 || best > dt_s || std::abs(pred) < cfg.min_speed_rad_s || !std::isfinite(omega)) return;
  const std::size_t dir = pred > 0.0 ? 0 : 1;
  // Recursive least squares for omega = k omega_hat with exponential forgetting.
  const double lambda = std::min(1.0, dt_s / cfg.time_constant_s);
  a.sxy[dir] += lambda * (omega * pred - a.sxy[dir]);
  a.sxx[dir] += lambda * (pred * pred - a.sxx[dir]);
  if (a.sxx[dir] > 1e-9) a.k[dir] = std::clamp(a.sxy[dir] / a.sxx[dir], cfg.k_min, cfg.k_max);
}

// Eq. (11)-(12) in FF-PID: the feedback corrects the demand before the valve curve, and the
// dither and the dead-zone edge act on that corrected demand; the longest part of a joint's cycle.
JointVelocityController::Demand JointVelocityController::ffpid_demand(int j, const JointCycle& c,
                                                                      double dt_s) noexcept {
  const auto k = static_cast<std::size_t>(j);
  const JointVelocityGains& g = settings_.joint[k];
  const core::JointModel& m = models_[k];
  Joint& jt = joints_[k];
  const int s = c.sign;
  const double e_n = (c.wd - c.w) / c.wm;  // Eq. (11): normalised velocity error
  Demand d;
  // FF-PID: the PID's output u is a correction of the normalised demand and goes through
  // the same inverse valve curve as the feedforward, p' = v_n^-1((omega_d + u |omega_m|) /
  // omega_m) (Eq. 10 applied to Eq. 11's corrected demand). The loop gain is then kp in
  // rad/s per rad/s on every joint, angle and duty: summing duties instead (Eq. 12 as
  // printed) multiplies it by the local slope dv_n/dp, 1 near p_ref and 4-5 at high duty
  // on a commissioned fit, which made the stick limit-cycle at 5 Hz (exc-bench velocity).
  // Anti-windup: u may reduce the demand to zero (a closed valve, never a reversal across
  // the dead zone) and raise it to what a fully open valve gives here.
  core::PidGains pg = g.pid;
  const double v_full = m.velocity(c.th, s > 0 ? 1.0 : -1.0);
  const double lo = s > 0 ? -c.w_ff / c.wm : (v_full - c.w_ff) / c.wm;
  const double hi = s > 0 ? (v_full - c.w_ff) / c.wm : -c.w_ff / c.wm;
  pg.output_min = std::max(g.pid.output_min, std::min(lo, 0.0));
  pg.output_max = std::min(g.pid.output_max, std::max(hi, 0.0));
  if (pg.output_min < pg.output_max) (void)jt.pid.set_gains(pg);
  const double u = jt.pid.update(e_n, dt_s);
  const double w_cmd = c.w_ff + u * c.wm;
  // A corrected demand at (or within rounding of) zero is a closed valve, not the edge of
  // the dead zone that any positive demand opens to.
  d.duty = w_cmd * s > g.zero_demand_rad_s ? edge_shift(m, m.feedforward_duty(c.th, w_cmd), c.delta) : 0.0;
  // EdgeDither: a corrected demand slower than the on-level's model speed is a pulse train
  // at the on-level, density |w_cmd| / w_on; continuous with the duty above it (at w_on the
  // continuous duty is p_on itself).
  if (g.dither.margin > 0.0 && d.duty != 0.0) {
    const double dz = s > 0 ? m.positive.deadzone : m.negative.deadzone;
    const double p_on_model = s * std::min(dz + g.dither.margin, 1.0);
    const double w_on = std::abs(m.velocity(c.th, p_on_model));
    if (w_on > g.zero_demand_rad_s && s * w_cmd < w_on) {
      d.density = s * w_cmd / w_on;
      d.p_on = edge_shift(m, p_on_model, c.delta);
      d.p_off = edge_shift(m, s * std::max(dz - g.dither.off_margin, 0.0), c.delta);
    }
  }
  // DeadZoneEdge: learn the edge while the demand is slow, the valve open and past the
  // start's dead time and lag. Too fast at the edge lowers it, too slow raises it.
  const DeadZoneEdge& e = g.edge;
  if (e.gain_per_s > 0.0 && d.duty != 0.0 && jt.since_start_s >= e.settle_s &&
      std::abs(c.wd) <= e.max_fraction * c.wm) {
    jt.edge[c.dir] =
        std::clamp(jt.edge[c.dir] - e.gain_per_s * (s * c.w - std::abs(c.wd)) / c.wm * dt_s, -e.band, e.band);
  }
  return d;
}

// One joint's cycle: the guards that close the valve, then Eq. (10)-(12), then the output stage.
void JointVelocityController::update_joint(int j, double wd, double th, double w, double dt_s,
                                           JointVelocityResult& r) noexcept {
  const bool use_ff = settings_.mode != VelocityControlMode::kPid;
  const bool use_pid = settings_.mode != VelocityControlMode::kFeedforward;
  const auto k = static_cast<std::size_t>(j);
  const JointVelocityGains& g = settings_.joint[k];
  const core::JointModel& m = models_[k];
  Joint& jt = joints_[k];
  if (!std::isfinite(wd) || !std::isfinite(th) || !std::isfinite(w)) {
    jt.pid.reset();  // nothing to trust: a closed valve, no brake
    jt.last_sign = 0;
    jt.spool = 0.0;
    (void)hysteresis_step(j, 0.0);  // the model pilot sees the zero duty sent
    dither_reset(j, false);
    return;
  }
  if (std::abs(wd) < g.zero_demand_rad_s) {
    // A stop: the closed valve holds the cylinder; nothing to integrate. With the spool-lag
    // compensation the spool is first braked shut (a few cycles), then the duty is zero.
    jt.pid.reset();
    jt.last_sign = 0;
    dither_reset(j, false);
    r.duty[k] = hysteresis_step(j, lead_step(j, 0.0, 0.0, dt_s));
    r.lead[k] = r.duty[k];
    if (g.adapt.enabled) adapt_step(j, th, w, r.duty[k], dt_s);
    return;
  }
  const int s = sign_of(wd);
  // A reversal or a start: the integrator's content belongs to the other side of the dead zone.
  if (s != jt.last_sign && (jt.last_sign == 0 || g.reset_on_reversal)) jt.pid.reset();
  if (s != jt.last_sign) dither_reset(j, false);  // the pulses belong to the valve side they opened
  jt.since_start_s = s == jt.last_sign ? jt.since_start_s + dt_s : 0.0;
  jt.last_sign = s;
  const double wm = std::abs(m.omega_m(th, s));
  if (!(wm > 1e-6)) {
    jt.pid.reset();  // the model says this direction cannot move here: refuse to push
    r.duty[k] = hysteresis_step(j, lead_step(j, 0.0, 0.0, dt_s));
    r.lead[k] = r.duty[k];
    return;
  }
  const double ks = g.adapt.enabled ? jt.adapt.k[s > 0 ? 0 : 1] : 1.0;
  const double w_ff = wd / ks;  // what the model must deliver
  // Eq. (10); in FF-PID through the learnt dead-zone edge (DeadZoneEdge, 0 unless learnt).
  const std::size_t dir = s > 0 ? 0 : 1;
  const double delta = use_ff && use_pid ? jt.edge[dir] : 0.0;
  const double p_f = use_ff ? edge_shift(m, m.feedforward_duty(th, w_ff), delta) : 0.0;
  Demand d;  // feedforward alone: its duty, never pulsed
  d.duty = p_f;
  if (use_pid && use_ff) {
    d = ffpid_demand(j, JointCycle{wd, th, w, wm, w_ff, delta, s, dir}, dt_s);
  } else if (use_pid) {
    // PID alone (the paper's comparison): its output is the duty itself, with its own gains.
    core::PidGains pg = mode_pid(g, settings_.mode);
    pg.output_min = std::max(pg.output_min, -1.0);
    pg.output_max = std::min(pg.output_max, 1.0);
    if (pg.output_min < pg.output_max) (void)jt.pid.set_gains(pg);
    d.duty = jt.pid.update((wd - w) / wm, dt_s);  // Eq. (11)'s normalised error
  }
  double duty = d.duty;
  const double p_pid = duty - p_f;     // Eq. (12)'s split of the duty, for the logs
  duty = std::clamp(duty, -1.0, 1.0);  // Eq. (12)
  if (d.density > 0.0) {
    // Pulsing: the on-level or exactly zero, neither overdriven by the lead nor corrected for
    // the play (each pulse crosses both anyway; the loop closes around their density), but
    // their models follow the duties sent so that they take over where the valve is.
    duty = dither_step(j, d.density, d.p_on, d.p_off, dt_s);
    pulse_models_step(j, duty, dt_s);
    r.dither[k] = d.density;
  } else {
    dither_reset(j, true);
    const double sent = lead_step(j, duty, p_f, dt_s);
    r.lead[k] = sent - duty;
    duty = hysteresis_step(j, sent);
  }
  r.duty[k] = duty;
  r.feedforward[k] = p_f;
  r.feedback[k] = p_pid;
  r.gain[k] = ks;
  if (g.adapt.enabled) adapt_step(j, th, w, duty, dt_s);
}

JointVelocityResult JointVelocityController::update(const Eigen::Vector3d& omega_desired,
                                                    const core::JointVector& theta,
                                                    const Eigen::Vector3d& omega, double dt_s) noexcept {
  JointVelocityResult r;
  if (!ok_ || !(dt_s > 0.0) || !std::isfinite(dt_s)) return r;
  for (int j = 0; j < 3; ++j) update_joint(j, omega_desired[j], theta[j], omega[j], dt_s, r);
  return r;
}

}  // namespace exc::control
