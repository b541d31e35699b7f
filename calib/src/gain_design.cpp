// The gain rule of exc/calib/gain_design.hpp: SIMC on the identified valve chain and joint model.
// docs/CONTROL.md, "How every gain follows from the model", carries the same formulas with the
// argument for each; keep the two in step.
#include "exc/calib/gain_design.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace exc::calib {

namespace {

constexpr std::array<const char*, 3> kJoint{"boom", "stick", "bucket"};
constexpr double kPi = 3.14159265358979323846;

std::string num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

void require(bool ok, const std::string& where, const std::string& rule, double got) {
  if (!ok) throw std::invalid_argument("gain derivation: " + where + " " + rule + " (is " + num(got) + ")");
}

void check_plant(const PlantModel& p) {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  auto non_negative = [](double x) { return std::isfinite(x) && x >= 0.0; };
  require(positive(p.command_period_s), "command_period_s", "must be finite and > 0", p.command_period_s);
  require(positive(p.sensor_period_s), "sensor_period_s", "must be finite and > 0", p.sensor_period_s);
  require(non_negative(p.sensor_delay_s), "sensor_delay_s", "must be finite and >= 0", p.sensor_delay_s);
  for (std::size_t j = 0; j < 3; ++j) {
    const JointPlant& m = p.joint[j];
    const std::string at = std::string(kJoint[j]) + ".";
    require(non_negative(m.dead_time_s), at + "dead_time_s", "must be finite and >= 0", m.dead_time_s);
    // A zero lag would make SIMC's proportional gain zero: the rule needs the spool's dynamics.
    require(positive(m.lag_s), at + "lag_s", "must be finite and > 0 (the spool's time constant)", m.lag_s);
    require(std::isfinite(m.hysteresis) && m.hysteresis >= 0.0 && m.hysteresis < 0.5, at + "hysteresis",
            "must be in [0, 0.5) duty", m.hysteresis);
    require(std::isfinite(m.deadzone_pos) && m.deadzone_pos >= 0.0 && m.deadzone_pos < 1.0,
            at + "deadzone_pos", "must be in [0, 1) duty", m.deadzone_pos);
    require(std::isfinite(m.deadzone_neg) && m.deadzone_neg >= 0.0 && m.deadzone_neg < 1.0,
            at + "deadzone_neg", "must be in [0, 1) duty", m.deadzone_neg);
    require(positive(m.omega_ref_rad_s), at + "omega_ref_rad_s", "must be finite and > 0 (the joint moves)",
            m.omega_ref_rad_s);
    require(positive(m.omega_max_rad_s) && m.omega_max_rad_s >= m.omega_ref_rad_s, at + "omega_max_rad_s",
            "must be finite and >= omega_ref_rad_s", m.omega_max_rad_s);
    require(positive(m.vn_slope_per_duty), at + "vn_slope_per_duty",
            "must be finite and > 0 (v_n rises with duty, Eq. (9))", m.vn_slope_per_duty);
    require(non_negative(m.model_error), at + "model_error", "must be finite and >= 0", m.model_error);
    require(positive(m.sensor_noise_rad), at + "sensor_noise_rad", "must be finite and > 0",
            m.sensor_noise_rad);
    require(non_negative(m.mode_hz), at + "mode_hz", "must be finite and >= 0 (0 = none)", m.mode_hz);
    require(non_negative(m.max_speed_rad_s), at + "max_speed_rad_s", "must be finite and >= 0 (0 = none)",
            m.max_speed_rad_s);
  }
}

// SIMC for a first-order-plus-dead-time plant k e^{-theta s} / (tau s + 1) with tau_c: PI.
core::PidGains simc_fopdt(double k, double theta, double tau, double tau_c) {
  core::PidGains g;
  g.kp = tau / (k * (tau_c + theta));
  const double ti = std::min(tau + theta / 3.0, 4.0 * (tau_c + theta));
  g.ki = g.kp / ti;
  g.kd = 0.0;
  return g;
}

// SIMC for an integrating plant k e^{-theta s} / s with tau_c: P, or PI with ti = 4 (tau_c + theta)
// where a load disturbance enters at the plant's input.
core::PidGains simc_integrating(double k, double theta, double tau_c, bool integral) {
  core::PidGains g;
  g.kp = 1.0 / (k * (tau_c + theta));
  g.ki = integral ? g.kp / (4.0 * (tau_c + theta)) : 0.0;
  g.kd = 0.0;
  return g;
}

void check_margins(const LoopMargins& m, const GainRule& r, const std::string& loop) {
  if (!(m.phase_margin_deg >= r.min_phase_margin_deg) || !(m.gain_margin >= r.min_gain_margin)) {
    throw std::invalid_argument("gain derivation: " + loop + " misses the rule's margins (phase " +
                                num(m.phase_margin_deg) + " deg, want >= " + num(r.min_phase_margin_deg) +
                                "; gain " + num(m.gain_margin) + ", want >= " + num(r.min_gain_margin) + ")");
  }
}

// SIMC's tau_c, raised in 5 % steps from its tight value until the modelled loop has the rule's
// margins (SIMC's tight tau_c = theta gives a PI on an integrating plant only ~47 deg). With
// `tightest`, a tau_c0 whose loop already has them is lowered in 5 % steps (not below
// tau_c_floor) while the loop keeps them: the tightest loop the margins allow.
template <class Design, class Margins>
core::PidGains design_for_margins(Design design, Margins margins, double tau_c0, const GainRule& r,
                                  const std::string& loop, double* tau_c_out, LoopMargins* m_out,
                                  bool tightest = false, double tau_c_floor = 0.0, double min_pm_deg = -1.0) {
  const double pm_min = min_pm_deg >= 0.0 ? min_pm_deg : r.min_phase_margin_deg;
  auto holds = [&](const LoopMargins& m) {
    return m.phase_margin_deg >= pm_min && m.gain_margin >= r.min_gain_margin;
  };
  auto done = [&](double tau_c, const core::PidGains& g, const LoopMargins& m) {
    if (tau_c_out != nullptr) *tau_c_out = tau_c;
    if (m_out != nullptr) *m_out = m;
    return g;
  };
  double tau_c = tau_c0;
  if (tightest && holds(margins(design(tau_c0)))) {
    for (int k = 0; k < 200 && tau_c / 1.05 >= tau_c_floor; ++k) {
      const core::PidGains g = design(tau_c / 1.05);
      if (!holds(margins(g))) break;
      tau_c /= 1.05;
    }
    const core::PidGains g = design(tau_c);
    return done(tau_c, g, margins(g));
  }
  for (int k = 0; k < 200; ++k, tau_c *= 1.05) {
    const core::PidGains g = design(tau_c);
    const LoopMargins m = margins(g);
    if (holds(m)) return done(tau_c, g, m);
  }
  LoopMargins m = margins(design(tau_c0));
  GainRule shown = r;
  shown.min_phase_margin_deg = pm_min;
  check_margins(m, shown, loop);  // throws: no tau_c up to 17000 times theta reaches them
  return design(tau_c0);
}

// Paths -> fields the derivation writes, in file order (one list for derived_key_paths and apply).
std::vector<std::pair<std::string, double*>> slots(core::MachineConfig& m) {
  std::vector<std::pair<std::string, double*>> s;
  auto pid = [&](const std::string& base, core::PidGains& g, const char* kp, const char* ki, const char* kd) {
    s.emplace_back(base + "." + kp, &g.kp);
    s.emplace_back(base + "." + ki, &g.ki);
    s.emplace_back(base + "." + kd, &g.kd);
  };
  for (std::size_t j = 0; j < 3; ++j) {
    pid(std::string("gains.velocity.") + kJoint[j], m.gains.velocity[j], "kp_per_normalised",
        "ki_per_normalised_s", "kd_s_per_normalised");
  }
  for (std::size_t j = 0; j < 3; ++j) {
    pid(std::string("gains.velocity_pid.") + kJoint[j], m.gains.velocity_pid[j], "kp_duty_per_normalised",
        "ki_duty_per_normalised_s", "kd_duty_s_per_normalised");
  }
  for (std::size_t j = 0; j < 3; ++j)
    s.emplace_back(std::string("gains.velocity_lead.") + kJoint[j] + ".target_s",
                   &m.gains.velocity_lead[j].target_s);
  for (std::size_t j = 0; j < 3; ++j)
    pid(std::string("gains.trajectory.") + kJoint[j], m.gains.trajectory[j], "kp", "ki", "kd");
  pid("gains.bucket_lock", m.gains.bucket_lock, "kp", "ki", "kd");
  for (std::size_t j = 0; j < 3; ++j)
    pid(std::string("gains.cartesian.") + kJoint[j], m.gains.cartesian[j], "kp", "ki", "kd");
  for (std::size_t j = 0; j < 3; ++j) {
    s.emplace_back(std::string("gains.task.") + kJoint[j] + ".kp_per_s", &m.gains.task[j].kp_per_s);
    s.emplace_back(std::string("gains.task.") + kJoint[j] + ".ki_per_s2", &m.gains.task[j].ki_per_s2);
  }
  for (std::size_t j = 0; j < 3; ++j) {
    s.emplace_back(std::string("gains.velocity_dither.") + kJoint[j] + ".margin",
                   &m.gains.velocity_dither[j].margin);
    s.emplace_back(std::string("gains.velocity_dither.") + kJoint[j] + ".off_margin",
                   &m.gains.velocity_dither[j].off_margin);
  }
  s.emplace_back("gains.velocity_edge.boom.gain_per_s", &m.gains.velocity_edge[0].gain_per_s);
  s.emplace_back("gains.velocity_edge.boom.hysteresis", &m.gains.velocity_edge[0].hysteresis);
  s.emplace_back("velocity_estimate.noise.angle_noise_deg", &m.velocity_estimate.angle_noise_rad);
  s.emplace_back("velocity_estimate.noise.accel_noise", &m.velocity_estimate.accel_noise);
  for (std::size_t j = 0; j < 3; ++j) {
    s.emplace_back(std::string("limits.joints.") + kJoint[j] + ".deceleration_rad_s2",
                   &m.limits.joint_deceleration_rad_s2(static_cast<Eigen::Index>(j)));
  }
  return s;
}

// What the rule leaves as the file has it, and why (provenance.gains.note).
constexpr const char* kNotDerived =
    "kept from the file: output clamps (the technician's speed limits), gains.velocity_lead "
    "enabled/release, gains.velocity_edge but the boom's gain_per_s and hysteresis (stick and bucket: "
    "their passes do not turn), gains.velocity_dither min_on_s and where its margin is 0 (off), "
    "limits.efence.deceleration_m_s2 (the tip's, a sum over the joints' levers), gains.task (the "
    "dig/grade loop: the rule's PI, designed on the valve chain alone, under-rejects the soil's load "
    "and left a grade uncut; designed and reported, not applied), "
    "limits.joints.*.deceleration_rad_s2 of a joint without an identified mode (it stops with its "
    "flow; the stop model's reaction time carries its valve chain)";

}  // namespace

const char* gain_rule_name() noexcept {
  return "simc/4";
}

LoopMargins loop_margins(const core::PidGains& c, double k, double theta_s, double tau_s, bool integrating) {
  // Magnitude and (unwrapped) phase in closed form, on a log grid refined by bisection.
  auto mag = [&](double w) {
    const std::complex<double> s(0.0, w);
    std::complex<double> l = (c.kp + c.ki / s + c.kd * s) * k / (tau_s * s + 1.0);
    if (integrating) l /= s;
    return std::abs(l);
  };
  auto phase = [&](double w) {
    const double pid = std::atan2(c.kd * w - c.ki / w, c.kp);  // in (-pi/2, pi/2)
    return pid - w * theta_s - std::atan(w * tau_s) - (integrating ? kPi / 2.0 : 0.0);
  };
  auto bisect = [](auto f, double lo, double hi) {
    for (int i = 0; i < 80; ++i) {
      const double mid = std::sqrt(lo * hi);
      (f(mid) > 0.0 ? lo : hi) = mid;
    }
    return std::sqrt(lo * hi);
  };
  LoopMargins m;
  m.gain_margin = std::numeric_limits<double>::infinity();
  constexpr int kN = 4000;
  constexpr double kLo = 1e-3, kHi = 1e4;
  double prev_w = kLo;
  bool have_crossover = false, have_180 = false;
  for (int i = 1; i <= kN; ++i) {
    const double w = kLo * std::pow(kHi / kLo, static_cast<double>(i) / kN);
    if (!have_crossover && mag(prev_w) >= 1.0 && mag(w) < 1.0) {
      m.crossover_rad_s = bisect([&](double x) { return mag(x) - 1.0; }, prev_w, w);
      m.phase_margin_deg = 180.0 + phase(m.crossover_rad_s) * 180.0 / kPi;
      have_crossover = true;
    }
    if (!have_180 && phase(prev_w) > -kPi && phase(w) <= -kPi) {
      const double w180 = bisect([&](double x) { return phase(x) + kPi; }, prev_w, w);
      m.gain_margin = 1.0 / mag(w180);
      have_180 = true;
    }
    prev_w = w;
  }
  if (!have_crossover) {
    throw std::invalid_argument("gain derivation: the loop has no gain crossover in [1e-3, 1e4] rad/s (kp " +
                                num(c.kp) + ", ki " + num(c.ki) + ")");
  }
  return m;
}

namespace {

// The identified FOPDT of a valve chain is delay-dominant (ze205e's stick: 84 ms dead in all,
// 42 ms lag; the truth 45 ms and 80 ms): fit-timing determines the sum theta + tau well and
// trades its split within the noise (the oil column's build-up after the spool reads as dead
// time). SIMC's kc = tau / (tau_c + theta) and ti = tau + theta / 3 hang on the split: kc <=
// tau / theta (0.5 there, GM 4.5 at SIMC's tight 0.25) and an integral faster than the chain.
// So: ti = theta + tau, the chain's own response time, and kc the largest the modelled loop
// allows with the rule's margins, and no larger than SIMC's tau / (tau_c + theta) at the
// mode's floor (the ringing joint's bandwidth bound).
core::PidGains tightest_velocity_pi(double theta, double tau, double mode_hz, double mode_floor,
                                    const GainRule& r, const std::string& name, LoopMargins& margins,
                                    double& tau_c_s) {
  const double ti = theta + tau;
  auto margins_at = [&](double kc) {
    return loop_margins(core::PidGains{kc, kc / ti, 0.0}, 1.0, theta, tau, false);
  };
  auto holds = [&](double kc) {
    const LoopMargins lm = margins_at(kc);
    return lm.phase_margin_deg >= r.min_phase_margin_deg && lm.gain_margin >= r.min_gain_margin;
  };
  double lo = 0.01, hi = 0.01;  // a crossover above 1e-3 rad/s for any ti below 5 s
  if (!holds(lo)) check_margins(margins_at(lo), r, "the " + name + " velocity loop");  // throws
  while (holds(hi) && hi < 1e4) hi *= 2.0;
  lo = hi / 2.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (holds(mid) ? lo : hi) = mid;
  }
  double kc = lo;
  if (mode_hz > 0.0) kc = std::min(kc, tau / std::max(mode_floor + theta, 1e-9));
  const core::PidGains ff{kc, kc / ti, 0.0};
  margins = loop_margins(ff, 1.0, theta, tau, false);
  tau_c_s = std::max(0.0, tau / kc - theta);  // SIMC's tau_c of the same kc
  return ff;
}

// Joint j's velocity loop (FF-PID and PID alone), its lead's target, the dither at the dead-zone
// edge and the boom's play inverse: the inner loop every outer loop is then designed on.
// Separate so derive_gains reads as its loops, inner to outer.
void design_velocity_loop(const PlantModel& p, const core::MachineConfig& base, const GainRule& r,
                          std::size_t j, DerivedGains& d) {
  // The feedback's age: the newest sample is on average half a period old, plus its transport.
  const double t_meas = p.sensor_delay_s + 0.5 * p.sensor_period_s;
  const JointPlant& m = p.joint[j];
  const std::string name = kJoint[j];
  // Velocity loop's dead time: the valve's, a command period (the frame waits for its slot and
  // the PLC holds it), and the feedback's age.
  const double theta = m.dead_time_s + p.command_period_s + t_meas;
  const double tau = m.lag_s;
  d.velocity_theta_s[j] = theta;
  // FF-PID: the correction u (normalised velocity) goes through the feedforward's inverse v_n^-1,
  // so the plant from u to the normalised velocity has gain 1 (joint_velocity_controller.cpp).
  // Designed against the spool's own lag, not the lead's target: the lead saturates at full duty
  // and releases near zero, exactly where the loop has to work.
  // SIMC's tight tau_c = theta, unless the joint rings at a mode the FOPDT model leaves out: then
  // the velocity loop's bandwidth 1 / (tau_c + theta) stays mode_bandwidth_factor below it (the
  // velocity loop feeds back the rate, where the ringing is w_r / w_c times larger than in the
  // angle the position loops feed back; those keep their design).
  double tau_c = r.velocity_tau_c_per_theta * theta;
  const double mode_floor = m.mode_hz > 0.0 ? r.mode_bandwidth_factor / (2.0 * kPi * m.mode_hz) - theta : 0.0;
  tau_c = std::max(tau_c, mode_floor);
  core::PidGains ff;
  if (r.velocity_tightest) {
    ff = tightest_velocity_pi(theta, tau, m.mode_hz, mode_floor, r, name, d.velocity[j],
                              d.velocity_tau_c_s[j]);
  } else {
    ff = design_for_margins([&](double tc) { return simc_fopdt(1.0, theta, tau, tc); },
                            [&](const core::PidGains& g) { return loop_margins(g, 1.0, theta, tau, false); },
                            tau_c, r, "the " + name + " velocity loop", &d.velocity_tau_c_s[j],
                            &d.velocity[j]);
  }
  d.gains.velocity[j].kp = ff.kp;
  d.gains.velocity[j].ki = ff.ki;
  d.gains.velocity[j].kd = 0.0;
  // PID alone: error -> duty, so the plant's gain is the valve curve's slope dv_n/dp at p_ref: the
  // same loop (the same margins) with kc and ki divided by it.
  d.gains.velocity_pid[j].kp = ff.kp / m.vn_slope_per_duty;
  d.gains.velocity_pid[j].ki = ff.ki / m.vn_slope_per_duty;
  d.gains.velocity_pid[j].kd = 0.0;
  // The lead's target: a third of the lag the lead models (an opening overdriven at most threefold
  // stays inside the duty range for demands up to a third of full), never faster than three
  // control periods (a discrete first-order target faster than that is a step, not a lag). The
  // lag it models is its own (gains.velocity_lead lag_s, else velocity_estimate.valves' lag_s),
  // which is not the identified mean lag: overdrive is a ratio to the lag in the lead's model.
  const double lead_lag = p.lead_lag_s[j] > 0.0 ? p.lead_lag_s[j] : tau;
  d.gains.velocity_lead[j].target_s = std::max(3.0 * p.command_period_s, lead_lag / 3.0);
  const double tau_eff = p.lead_enabled[j] ? d.gains.velocity_lead[j].target_s : tau;
  // The outer loops see the closed velocity loop as its dead time plus the (compensated) lag.
  const double t_v = theta + tau_eff;
  d.velocity_delay_s[j] = t_v;
  d.stop_reaction_s[j] = m.dead_time_s + m.lag_s + p.command_period_s;
  // The low-speed dither at the dead-zone edge (EdgeDither), where the file has it on: its
  // on-level must clear the pilot's play (h/2 past the edge's centre) and the edge's uncertainty
  // (half its measured spread, at least h/2, the fit's typical error), and its off-level sits
  // twice that inside the edge, so a pulse's end closes the valve through the same play.
  if (base.gains.velocity_dither[j].margin > 0.0) {
    const double margin = 0.5 * m.hysteresis + std::max(0.5 * m.deadzone_span, 0.5 * m.hysteresis);
    if (margin > 0.0) {
      d.gains.velocity_dither[j].margin = margin;
      d.gains.velocity_dither[j].off_margin = 2.0 * margin;
    }
  }
  // The boom's play inverse and learnt dead-zone edge (DeadZoneEdge): the boom carries the tip's
  // height, and a level pass (the grade, a horizontal line) turns it from up to down at slow speed,
  // through the dead zone's edge and the pilot's play. Without the inverse the task's PI has to
  // integrate across the play h at each turn: the boom lags, then overshoots, a slow +-0.005 rad
  // swing (+-0.04 m at the tip) along ze205e's grade that moved with any small change of the
  // plant (exc-bench grade, seeds 42-45: 0.028-0.031 m RMS without, 0.016-0.021 m with). Stick and
  // bucket keep the file's (their passes do not turn; the inverse on all three graded worse:
  // 0.016 against 0.014 m at seed 42). The learning rate is the DeadZoneEdge's unit rate.
  if (j == 0 && m.hysteresis > 0.0) {
    d.gains.velocity_edge[j].hysteresis = m.hysteresis;
    d.gains.velocity_edge[j].gain_per_s = 1.0;
  }
}

// The tip-path position loops (trajectory, Cartesian) and the dig/grade PI, all on the slowest
// joint's closed velocity loop; each joint's loop checked against the rule's margins.
void design_position_loops(const GainRule& r, DerivedGains& d) {
  // The tip-path loops (Eq. (13) lines and letters, Eq. (14), dig/grade) move the three joints
  // together through the inverse kinematics: a joint that follows its reference faster than
  // another bends the tip's path, so all three get the slowest joint's bandwidth.
  const double t_max = *std::max_element(d.velocity_delay_s.begin(), d.velocity_delay_s.end());
  // No integral of their own in Eq. (13) and (14): the load (gravity) enters at the velocity
  // loop's input and its integral removes it, and an integrating plant tracks a setpoint with P
  // alone without offset (Skogestad 2003, section 4.3); a second integrator only adds lag.
  // Designed on the slowest joint's loop (the others have more margin with the same gains).
  std::size_t slowest = 0;
  for (std::size_t j = 1; j < 3; ++j)
    if (d.velocity_delay_s[j] > d.velocity_delay_s[slowest]) slowest = j;
  const double th_s = d.velocity_theta_s[slowest];
  const double tau_s = t_max - th_s;
  auto slowest_margins = [&](const core::PidGains& g) { return loop_margins(g, 1.0, th_s, tau_s, true); };
  const core::PidGains path = design_for_margins(
      [&](double tc) { return simc_integrating(1.0, t_max, tc, r.position_integral); }, slowest_margins,
      r.position_tau_c_per_delay * t_max, r, "the tip-path position loop", nullptr, nullptr);
  // The dig/grade controller's soil loads exceed what the velocity loop's clamped correction can
  // take (the valves saturate in the cut), so its position loop keeps SIMC's integral for an
  // input disturbance, ti = 4 (tau_c + T). It is both a tracker (the planned path: overshoot into
  // the design surface is a gouge) and a regulator (the soil's load): its phase margin sits between
  // the two, task_min_phase_margin_deg (50), the smallest tau_c that reaches it. (Grade RMS on the
  // commissioned ze205e / xe75d / family:7 / family:11, five seeds: 0.0129 / 0.0155 / 0.0129 /
  // 0.0189 m at 50 deg against the hand-tuned 2.5 / 1.5's 0.0124 / 0.0141 / 0.0126 / 0.0228; 55 deg
  // graded ze205e and family:7 at 0.0153 and 0.0181, 45 deg all four worse; docs/CONTROL.md.)
  const core::PidGains task =
      design_for_margins([&](double tc) { return simc_integrating(1.0, t_max, tc, true); }, slowest_margins,
                         r.position_tau_c_per_delay * t_max, r, "the dig/grade loop", nullptr, &d.task, true,
                         0.0, r.task_min_phase_margin_deg);
  for (std::size_t j = 0; j < 3; ++j) {
    const std::string name = kJoint[j];
    const double tau_eff = d.velocity_delay_s[j] - d.velocity_theta_s[j];
    d.gains.trajectory[j].kp = path.kp;
    d.gains.trajectory[j].ki = path.ki;
    d.gains.trajectory[j].kd = 0.0;
    d.position[j] = loop_margins(d.gains.trajectory[j], 1.0, d.velocity_theta_s[j], tau_eff, true);
    check_margins(d.position[j], r, "the " + name + " position loop");
    d.gains.cartesian[j].kp = path.kp;
    d.gains.cartesian[j].ki = 0.0;  // also: its reference is re-anchored every second
    d.gains.cartesian[j].kd = 0.0;
    // Designed and reported (d.task_pi), not applied: gains.task stays the file's. Applied, the
    // rule's PI (kp 1.96, ki 0.96 on the commissioned family:1002, against the file's 2.5 / 1.5)
    // left that machine's bucket above the soil for the whole grade (RMS = max = the 0.05 m of an
    // uncut surface), where the file's gains grade it at 0.010 m; on ze205e it graded 0.0102 m RMS
    // but 0.029 m max against the file's 0.0103 / 0.021 (`exc-bench grade --plant P --machine` the
    // commissioned file with each set). What the loop lacks is the soil's load in the model: the
    // rule sees only the valve chain, and a PI sized for tracking under-rejects the cut's force.
    d.task_pi[j] = core::PidGains{task.kp, task.ki, 0.0};
    GainRule task_rule = r;
    task_rule.min_phase_margin_deg = r.task_min_phase_margin_deg;
    check_margins(loop_margins(core::PidGains{task.kp, task.ki, 0.0, -1.0, 1.0, core::AntiWindup::kNone, 0.0},
                               1.0, d.velocity_theta_s[j], tau_eff, true),
                  task_rule, "the " + name + " dig/grade loop");
  }
}

// Eq. (15): the bucket angle is moved by the bucket joint alone (boom and stick are its
// disturbance, not a path it shares), so the lock is the bucket's own loop, P as above. It is a
// regulator, not a tracker: its set-point is the angle locked at the switch and never steps, and
// what it rejects is the boom and stick's motion the feedforward leaves (its estimate's lag). A
// set-point loop keeps 60 deg against overshoot on a step it will never see; a load-disturbance
// regulator is designed tighter (Astrom & Hagglund, "Advanced PID control", 2006: a maximum
// sensitivity Ms of 1.4-2, phase margins of 45-50 deg), so the lock is the tightest P loop with
// regulator_min_phase_margin_deg (45) and the rule's gain margin.
void design_bucket_lock(const GainRule& r, DerivedGains& d) {
  const double tv = d.velocity_delay_s[2];
  const double th = d.velocity_theta_s[2];
  const core::PidGains lock =
      design_for_margins([&](double tc) { return simc_integrating(1.0, tv, tc, r.position_integral); },
                         [&](const core::PidGains& g) { return loop_margins(g, 1.0, th, tv - th, true); },
                         r.position_tau_c_per_delay * tv, r, "the bucket lock", nullptr, &d.bucket_lock, true,
                         0.0, r.regulator_min_phase_margin_deg);
  d.gains.bucket_lock.kp = lock.kp;
  d.gains.bucket_lock.ki = lock.ki;
  d.gains.bucket_lock.kd = 0.0;
}

// The velocity estimate's two noise figures: the measurement's and the process's.
void design_estimate_noise(const PlantModel& p, const core::MachineConfig& base, const GainRule& r,
                           DerivedGains& d) {
  // Measurement noise: the sensors' own (datasheet) noise with their quantisation (a uniform
  // rounding error has variance LSB^2 / 12); the filter takes one figure, the worst joint's.
  double noise = 0.0;
  for (std::size_t j = 0; j < 3; ++j) {
    const double lsb_deg = base.sensors.sensor[j].pgn == core::SlopePgn::kSsi ? 0.002 : 1.0 / 32768.0;
    const double lsb = lsb_deg * kPi / 180.0;
    noise = std::max(noise,
                     std::sqrt(p.joint[j].sensor_noise_rad * p.joint[j].sensor_noise_rad + lsb * lsb / 12.0));
  }
  d.angle_noise_rad = noise;
  // Process noise: the filter's bandwidth, not a guess of the model's error. The steady-state
  // Kalman filter of an angle with a random-walk rate (process density q, samples of std dev sigma
  // every T_s, R = sigma^2 T_s) is a second-order loop with w_n = sqrt(q / sqrt(R)), damping
  // 1/sqrt(2), and its rate estimate lags by sqrt(2) / w_n. A lag below one sample period cannot be
  // had from the samples (the filter only passes their noise); a larger one adds to every loop's
  // dead time theta_v. So the lag is estimate_lag_periods T_s and q = w_n^2 sigma sqrt(T_s), which
  // also sizes q to the model's error where it matters: how fast the estimate leaves the model
  // for the measurement. (0.5 on a 0.014-deg sensor at 100 Hz, the figure exc-bench estimator
  // found best by hand.)
  require(std::isfinite(r.estimate_lag_periods) && r.estimate_lag_periods > 0.0, "rule estimate_lag_periods",
          "must be > 0", r.estimate_lag_periods);
  const double ts = p.sensor_period_s;
  const double wn = std::sqrt(2.0) / (r.estimate_lag_periods * ts);
  d.accel_noise = wn * wn * noise * std::sqrt(ts);
}

// The stop model s(w) = w T + w^2 / 2a (limits.cpp): T covers the valve chain's reaction (dead
// time, then a first-order spool closes from w over w tau: stop_reaction_s), so a is what the
// joint does after its flow is gone. A joint with an identified mode w_r (the boom on its oil
// columns) overshoots a stop by w / w_r, the coast of a mass on its oil spring at w: matched at
// full speed, a = w_top w_r / 2. A joint without one stops with its flow, so the model has no a
// for it: the file's stays (NaN here, kept by apply_derived_gains). An earlier bound, a <= w_top /
// (L + tau), counted the spool's closing twice (it is in T): the commissioned ze205e's stick
// predicted 0.127 rad to rest against 0.073 measured (exc-bench plant_realism), and the limiter's
// early slowing graded the ze205e at 0.0175 m RMS against 0.0102 m with the file's 8 rad/s^2.
// More dead time or lag lengthens every predicted stop through T, not through a.
void design_stop_deceleration(const PlantModel& p, DerivedGains& d) {
  for (std::size_t j = 0; j < 3; ++j) {
    const JointPlant& m = p.joint[j];
    // Matched at the fastest the joint is let to move: the limiter caps every demand at max_speed,
    // and a joint model faster than that (a nominal file's) would set a deceleration no stop at the
    // allowed speeds reaches (test/daemon/soft_limit_test.cpp: the shipped ze205e's boom matched at
    // its nominal model's 1.4 rad/s, a = 7.0, ran 0.005 rad past its upper limit; at its 0.8 cap,
    // a = 4.0, it stops 0.015 rad inside).
    const double w_top =
        m.max_speed_rad_s > 0.0 ? std::min(m.max_speed_rad_s, m.omega_max_rad_s) : m.omega_max_rad_s;
    d.stop_deceleration_rad_s2[j] =
        m.mode_hz > 0.0 ? 0.5 * w_top * 2.0 * kPi * m.mode_hz : std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace

DerivedGains derive_gains(const PlantModel& p, const core::MachineConfig& base, const GainRule& r) {
  check_plant(p);
  require(std::isfinite(r.velocity_tau_c_per_theta) && r.velocity_tau_c_per_theta > 0.0,
          "rule velocity_tau_c_per_theta", "must be > 0", r.velocity_tau_c_per_theta);
  require(std::isfinite(r.mode_bandwidth_factor) && r.mode_bandwidth_factor > 0.0,
          "rule mode_bandwidth_factor", "must be > 0", r.mode_bandwidth_factor);
  require(std::isfinite(r.position_tau_c_per_delay) && r.position_tau_c_per_delay > 0.0,
          "rule position_tau_c_per_delay", "must be > 0", r.position_tau_c_per_delay);
  DerivedGains d;
  d.gains = base.gains;
  d.not_derived = kNotDerived;
  for (std::size_t j = 0; j < 3; ++j) design_velocity_loop(p, base, r, j, d);
  design_position_loops(r, d);
  design_bucket_lock(r, d);
  design_estimate_noise(p, base, r, d);
  design_stop_deceleration(p, d);
  return d;
}

PlantModel valve_model_from(const core::MachineConfig& m) {
  // The one adapter from the machine file to the rule's input: valve timing from
  // velocity_estimate.valves and the play from gains.velocity_edge (until the identified valve
  // model has its own section), the joint model's shape at mid-range.
  PlantModel p;
  p.command_period_s = m.plc.command_period_s;
  p.sensor_period_s = 0.0;
  for (const core::SensorMapping& s : m.sensors.sensor)
    p.sensor_period_s = std::max(p.sensor_period_s, s.period_s);
  for (std::size_t j = 0; j < 3; ++j) {
    JointPlant& q = p.joint[j];
    const core::JointModel& jm = m.joint_model[j];
    const core::ValveTimingConfig& vt = m.velocity_estimate.valve[j];
    if (m.provenance.valves.source != "nominal" && !m.provenance.valves.source.empty()) {
      // Identified by exc-fit-joints fit-timing, per direction. Its dead time runs from the command
      // frame to the first motion the inclinometers show, so it already holds the command period
      // and the feedback's age that the rule adds to the valve's own (derive_gains: theta); those
      // are taken off here. The slower direction's dead time (the loop must be stable in both),
      // the mean lag (SIMC's kc grows with tau: neither direction's extreme), the wider play.
      const double loop = p.command_period_s + p.sensor_delay_s + 0.5 * p.sensor_period_s;
      q.dead_time_s = std::max(0.0, std::max(vt.positive.dead_time_s, vt.negative.dead_time_s) - loop);
      q.lag_s = 0.5 * (vt.positive.lag_s + vt.negative.lag_s);
      q.hysteresis = std::max(vt.positive.hysteresis, vt.negative.hysteresis);
      q.deadzone_span = std::max(vt.positive.deadzone_span, vt.negative.deadzone_span);
    } else {
      q.dead_time_s = vt.dead_time_s;
      q.lag_s = vt.lag_s;
      q.hysteresis = m.gains.velocity_edge[j].hysteresis;
    }
    q.deadzone_pos = jm.positive.deadzone;
    q.deadzone_neg = jm.negative.deadzone;
    const double mid = 0.5 * (jm.theta_min_rad + jm.theta_max_rad);
    q.omega_ref_rad_s = std::min(std::abs(jm.omega_m(mid, 1)), std::abs(jm.omega_m(mid, -1)));
    q.omega_max_rad_s = std::max(std::abs(jm.velocity(mid, 1.0)), std::abs(jm.velocity(mid, -1.0)));
    q.omega_max_rad_s = std::max(q.omega_max_rad_s, q.omega_ref_rad_s);
    // dv_n/dp at p_ref, the steeper direction (the larger plant gain is the one to be robust to).
    auto slope = [&](const core::JointDirectionModel& d) {
      const double h = 1e-4;
      return (d.v_n(jm.p_ref + h) - d.v_n(jm.p_ref - h)) / (2.0 * h);
    };
    q.vn_slope_per_duty = std::max(slope(jm.positive), slope(jm.negative));
    q.max_speed_rad_s = m.limits.max_speed_rad_s[static_cast<Eigen::Index>(j)];
    q.model_error = m.provenance.joint_model.statistic > 0.0 ? m.provenance.joint_model.statistic : 0.01;
    q.sensor_noise_rad = 2.5e-4;  // the inclinometers' datasheet noise class (0.014 deg), 1 sigma
    q.mode_hz = m.joint_mode_hz[j];
    p.lead_enabled[j] = m.gains.velocity_lead[j].enabled;
    // The lag the lead models, as loop_mapping gives it to the velocity stage.
    p.lead_lag_s[j] = m.gains.velocity_lead[j].lag_s > 0.0 ? m.gains.velocity_lead[j].lag_s : vt.lag_s;
  }
  return p;
}

std::vector<std::string> derived_key_paths() {
  core::MachineConfig m;
  std::vector<std::string> out;
  for (const auto& [path, ptr] : slots(m)) out.push_back(path);
  return out;
}

std::vector<std::string> parse_overrides(const std::string& text) {
  std::vector<std::string> out;
  const std::vector<std::string> known = derived_key_paths();
  std::size_t at = 0;
  while (at <= text.size()) {
    std::size_t end = text.find(',', at);
    if (end == std::string::npos) end = text.size();
    std::string item = text.substr(at, end - at);
    const std::size_t a = item.find_first_not_of(" \t");
    const std::size_t b = item.find_last_not_of(" \t");
    item = a == std::string::npos ? std::string() : item.substr(a, b - a + 1);
    if (!item.empty()) {
      if (std::find(known.begin(), known.end(), item) == known.end()) {
        throw std::invalid_argument(
            "provenance.gains.overrides: '" + item +
            "' is not a key the gain derivation writes (e.g. gains.trajectory.boom.kp)");
      }
      if (std::find(out.begin(), out.end(), item) == out.end()) out.push_back(item);
    }
    at = end + 1;
  }
  return out;
}

namespace {

// Three significant digits: the rule's inputs are known to a few per cent, and a file that reads
// 0.8 rather than 0.7999999999999999 can be checked by eye.
double round3(double x) {
  if (!(x != 0.0) || !std::isfinite(x)) return x;
  const double scale = std::pow(10.0, 2 - static_cast<int>(std::floor(std::log10(std::abs(x)))));
  return std::round(x * scale) / scale;
}

}  // namespace

core::MachineConfig apply_derived_gains(const core::MachineConfig& m, const DerivedGains& d) {
  const std::vector<std::string> overrides = parse_overrides(m.provenance.gains.overrides);
  core::MachineConfig derived = m;
  derived.gains = d.gains;
  derived.velocity_estimate.angle_noise_rad = d.angle_noise_rad;
  derived.velocity_estimate.accel_noise = d.accel_noise;
  for (std::size_t j = 0; j < 3; ++j)
    if (std::isfinite(d.stop_deceleration_rad_s2[j]))  // else no mode: the file's stays
      derived.limits.joint_deceleration_rad_s2(static_cast<Eigen::Index>(j)) = d.stop_deceleration_rad_s2[j];
  core::MachineConfig out = m;
  auto from = slots(derived);
  auto to = slots(out);
  for (std::size_t i = 0; i < to.size(); ++i) {
    if (std::find(overrides.begin(), overrides.end(), to[i].first) != overrides.end()) continue;  // by hand
    *to[i].second = round3(*from[i].second);
  }
  out.provenance.gains.source = "derived";
  out.provenance.gains.rule = gain_rule_name();
  std::string list;
  for (const std::string& o : overrides) list += (list.empty() ? "" : ", ") + o;
  out.provenance.gains.overrides = list;
  out.provenance.gains.note = d.not_derived;
  core::validate_machine_config(out);
  return out;
}

std::string format_derivation(const PlantModel& p, const DerivedGains& d) {
  std::ostringstream s;
  s << std::fixed;
  s.precision(3);
  s << "gain rule " << gain_rule_name() << " (SIMC, Skogestad 2003; docs/CONTROL.md)\n";
  s << "joint   L [s]  tau [s]  theta_v [s]  tau_c [s]  vel kp   vel ki   w_c [rad/s]  PM [deg]  GM    T_v "
       "[s]  pos kp   pos ki   PM [deg]\n";
  for (std::size_t j = 0; j < 3; ++j) {
    s << std::left;
    s.width(8);
    s << kJoint[j] << std::right;
    s << p.joint[j].dead_time_s << "  " << p.joint[j].lag_s << "    " << d.velocity_theta_s[j] << "        "
      << d.velocity_tau_c_s[j] << "      " << d.gains.velocity[j].kp << "    " << d.gains.velocity[j].ki
      << "    " << d.velocity[j].crossover_rad_s << "        " << d.velocity[j].phase_margin_deg << "    "
      << d.velocity[j].gain_margin << "  " << d.velocity_delay_s[j] << "    " << d.gains.trajectory[j].kp
      << "    " << d.gains.trajectory[j].ki << "    " << d.position[j].phase_margin_deg << "\n";
  }
  s << "dig/grade (designed, not applied): kp " << d.task_pi[0].kp << ", ki " << d.task_pi[0].ki << " (PM "
    << d.task.phase_margin_deg << " deg)"
    << "; Cartesian teleop: kp " << d.gains.cartesian[0].kp << "\n";
  s << "bucket lock: kp " << d.gains.bucket_lock.kp << ", ki " << d.gains.bucket_lock.ki << " (PM "
    << d.bucket_lock.phase_margin_deg << " deg); angle noise " << std::scientific << d.angle_noise_rad
    << " rad, accel noise " << std::fixed << d.accel_noise << " rad/s^2/sqrt(Hz)\n";
  auto decel = [&](std::size_t j) {
    std::ostringstream o;
    o.copyfmt(s);
    if (std::isfinite(d.stop_deceleration_rad_s2[j]))
      o << d.stop_deceleration_rad_s2[j];
    else
      o << "the file's (no mode)";
    return o.str();
  };
  s << "stop model: deceleration boom " << decel(0) << ", stick " << decel(1) << ", bucket " << decel(2)
    << " rad/s^2; reaction " << d.stop_reaction_s[0] << " / " << d.stop_reaction_s[1] << " / "
    << d.stop_reaction_s[2] << " s\n";
  s << d.not_derived << "\n";
  return s.str();
}

core::MachineConfig rederive_gains(const core::MachineConfig& m, const GainRule& rule) {
  return apply_derived_gains(m, derive_gains(valve_model_from(m), m, rule));
}

}  // namespace exc::calib
