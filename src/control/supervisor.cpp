#include "exc/control/supervisor.hpp"

#include <cmath>
#include <limits>

#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

constexpr double kNsPerS = 1e9;

std::int64_t to_ns(double s) noexcept {
  return static_cast<std::int64_t>(std::llround(s * kNsPerS));
}

Fault sensor_fault(core::SensorHealth h) noexcept {
  switch (h) {
    case core::SensorHealth::kOk:
      return Fault::kNone;
    case core::SensorHealth::kNeverSeen:
      return Fault::kSensorMissing;
    case core::SensorHealth::kStale:
    case core::SensorHealth::kRateStale:  // a configured rate stream missing: a stale sensor (docs/SAFETY.md)
      return Fault::kSensorStale;
    case core::SensorHealth::kFrozen:
      return Fault::kSensorFrozen;
    case core::SensorHealth::kJump:
      return Fault::kSensorJump;
    case core::SensorHealth::kError:
      return Fault::kSensorError;
  }
  return Fault::kSensorError;  // an out-of-range value is itself an error
}

bool positive_finite(double x) noexcept {
  return std::isfinite(x) && x > 0.0;
}

}  // namespace

const char* validate(const SupervisorConfig& c) noexcept {
  for (double p : c.sensor_period_s) {
    if (!positive_finite(p)) return "supervisor: sensor_period_s must be finite and > 0";
  }
  if (!positive_finite(c.sensor_stale_periods))
    return "supervisor: sensor_stale_periods must be finite and > 0";
  if (!positive_finite(c.teleop_timeout_s)) return "supervisor: teleop_timeout_s must be finite and > 0";
  if (!positive_finite(c.plc_status_timeout_s))
    return "supervisor: plc_status_timeout_s must be finite and > 0";
  if (!positive_finite(c.plc_enable_timeout_s))
    return "supervisor: plc_enable_timeout_s must be finite and > 0";
  if (!positive_finite(c.cycle_period_s)) return "supervisor: cycle_period_s must be finite and > 0";
  if (!positive_finite(c.command_deadline_s) || !(c.command_deadline_s > c.cycle_period_s))
    return "supervisor: command_deadline_s (plc.watchdog_s) must be finite and longer than the period";
  if (!c.plausible_range.lower.allFinite() || !c.plausible_range.upper.allFinite() ||
      !(c.plausible_range.lower.array() < c.plausible_range.upper.array()).all()) {
    return "supervisor: plausible_range must be finite with lower < upper for every joint";
  }
  if (!positive_finite(c.max_plausible_rate_rad_s)) {
    return "supervisor: max_plausible_rate_rad_s must be finite and > 0";
  }
  if (!positive_finite(c.misreading_time_s)) return "supervisor: misreading_time_s must be finite and > 0";
  return nullptr;
}

SupervisorConfig supervisor_config_from(const core::MachineConfig& m, double plausible_margin_rad) noexcept {
  SupervisorConfig c;
  for (std::size_t i = 0; i < c.sensor_period_s.size(); ++i)
    c.sensor_period_s[i] = m.sensors.sensor[i].period_s;
  c.sensor_stale_periods = m.safety.sensor_stale_periods;
  c.teleop_timeout_s = m.safety.teleop_timeout_s;
  c.max_plausible_rate_rad_s = m.safety.max_sensor_rate_rad_s;
  c.frozen_time_s = m.safety.frozen_time_s;
  c.max_jump_rad = m.safety.max_jump_rad;
  c.misreading_time_s = m.safety.misreading_time_s;
  c.plc_status_timeout_s = m.plc.status_timeout_s;
  c.command_deadline_s = m.plc.watchdog_s;
  c.cycle_period_s = m.plc.command_period_s;
  c.plausible_range.lower = m.limits.joints.lower.array() - plausible_margin_rad;
  c.plausible_range.upper = m.limits.joints.upper.array() + plausible_margin_rad;
  return c;
}

Supervisor::Supervisor(const SupervisorConfig& c) noexcept : config_(c), config_ok_(validate(c) == nullptr) {}

void Supervisor::reset() noexcept {
  const SupervisorConfig c = config_;
  *this = Supervisor(c);
}

void Supervisor::disengage() noexcept {
  engaged_ = false;
  plc_seen_enabled_ = false;
}

void Supervisor::latch(const Condition& c, std::int64_t now_ns) noexcept {
  // Keep the first fault: it is the root cause; later ones are usually its consequences and
  // remain visible in `conditions`.
  if (out_.fault != Fault::kNone) return;
  out_.fault = c.fault;
  out_.fault_joint = c.joint;
  out_.fault_time_ns = now_ns;
  out_.fault_value = c.value;
  out_.fault_limit = c.limit;
}

void Supervisor::Conditions::add(Fault f, int joint, double value, double limit) noexcept {
  mask |= fault_bit(f);
  if (first.fault == Fault::kNone) first = {f, joint, value, limit};
}

// The machine stops, the operator, the loop and the links: the conditions that outrank sensors.
void Supervisor::link_conditions(const SupervisorInputs& in, Conditions& c) const noexcept {
  const std::int64_t now = in.now_ns;
  const std::int64_t slack_ns = to_ns(config_.cycle_period_s);
  if (!config_ok_) c.add(Fault::kConfigInvalid, kNoJoint);
  if (have_time_ && now < last_now_ns_) c.add(Fault::kClockError, kNoJoint);

  // A PLC status is trusted only while fresh; its flags are meaningless once it is stale. A
  // receive time in the future beyond one cycle is a stamping bug, so it is not trusted either.
  const std::int64_t plc_age = now - in.plc.last_valid_ns;
  const bool plc_fresh =
      in.plc.valid && plc_age <= to_ns(config_.plc_status_timeout_s) && plc_age >= -slack_ns;
  if (plc_fresh && (in.plc.state == PlcState::kEStop || in.plc.estop_input))
    c.add(Fault::kPlcEStop, kNoJoint);
  if (plc_fresh && in.plc.operator_lever) c.add(Fault::kOperatorOverride, kNoJoint);
  if (in.bus_off) c.add(Fault::kBusOff, kNoJoint);
  // The PLC's watchdog neutralises the valves when no command frame reaches it within its deadline;
  // a loop that stood still that long latches here too (a single slow cycle within it does not).
  if (static_cast<double>(in.command_gap_ns) / kNsPerS > config_.command_deadline_s) {
    c.add(Fault::kOverrun, kNoJoint, static_cast<double>(in.command_gap_ns) / kNsPerS,
          config_.command_deadline_s);
  }
  if (!plc_fresh) c.add(Fault::kPlcStatusStale, kNoJoint);
  if (plc_fresh && !in.plc.key_on) c.add(Fault::kPlcKeyOff, kNoJoint);
}

// Each sensor's verdict with the number it is about, for the fault text; true when all are good.
bool Supervisor::sensor_conditions(const core::EstimatedState& e, std::int64_t now,
                                   Conditions& c) const noexcept {
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  // The estimator's verdict, then staleness re-judged against this cycle's time (the estimate may
  // be older than now if the estimator did not run).
  const std::int64_t estimate_age = now - e.time_ns;
  bool sensors_ok = true;
  for (int i = 0; i < core::kSensorCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    Fault f = sensor_fault(e.health[k]);
    const double stale_limit_s = config_.sensor_stale_periods * config_.sensor_period_s[k];
    // The number each verdict is about, for the fault text (SupervisorOutput::fault_value).
    const double age_s = static_cast<double>(estimate_age + e.sample_age_ns[k]) / kNsPerS;
    double value = kNone, limit = kNone;
    switch (e.health[k]) {
      case core::SensorHealth::kOk:
        if (age_s > stale_limit_s) {
          f = Fault::kSensorStale;
          value = age_s;
          limit = stale_limit_s;
        }
        break;
      case core::SensorHealth::kStale:
        value = age_s;
        limit = stale_limit_s;
        break;
      case core::SensorHealth::kRateStale:  // the stream that went quiet is the rate's
        value = static_cast<double>(estimate_age + e.rate_age_ns[k]) / kNsPerS;
        limit = stale_limit_s;
        break;
      case core::SensorHealth::kFrozen:
        value = e.phi[i];
        limit = config_.frozen_time_s;
        break;
      case core::SensorHealth::kJump:
        value = e.phi[i];
        limit = config_.max_jump_rad;
        break;
      case core::SensorHealth::kError:
        value = e.sample_age_ns[k] >= 0 ? age_s : kNone;
        break;
      case core::SensorHealth::kNeverSeen:
        break;
    }
    if (f != Fault::kNone) {
      c.add(f, i, value, limit);
      sensors_ok = false;
    }
  }
  return sensors_ok;
}

// Rule 10: the plausibility of angles and rates keeps per-joint timers, so it is the one part of
// the evaluation with state of its own.
void Supervisor::plausibility_conditions(const core::EstimatedState& e, std::int64_t now, bool sensors_ok,
                                         Conditions& c) noexcept {
  // Angles and rates are only meaningful from good sensors; otherwise the sensor fault says it.
  // Joint j's angle and rate come from the sensors of Eq. (1): theta_1 from the boom and cab
  // sensors, theta_2 from boom and stick, theta_3 from stick and bucket. While one of them is an
  // accelerometer sensor on a moving link, an implausible value counts once it has persisted.
  constexpr std::array<std::array<int, 2>, 3> kJointSensors{{{0, 3}, {0, 1}, {1, 2}}};
  const auto persist_ns = to_ns(config_.misreading_time_s);
  auto persisted = [&](std::int64_t& since, bool bad, int j) {
    if (!bad) {
      since = 0;
      return false;
    }
    if (since == 0) since = now;
    const auto& s = kJointSensors[static_cast<std::size_t>(j)];
    const bool dynamic =
        e.dynamic[static_cast<std::size_t>(s[0])] || e.dynamic[static_cast<std::size_t>(s[1])];
    return !dynamic || now - since > persist_ns;
  };
  for (int j = 0; j < 3; ++j) {
    auto& angle_since = angle_bad_since_ns_[static_cast<std::size_t>(j)];
    auto& rate_since = rate_bad_since_ns_[static_cast<std::size_t>(j)];
    if (!sensors_ok) {
      angle_since = rate_since = 0;
      continue;
    }
    const double th = e.theta[j];
    const bool angle_bad =
        !std::isfinite(th) || th < config_.plausible_range.lower[j] || th > config_.plausible_range.upper[j];
    if (persisted(angle_since, angle_bad, j)) {
      const bool low = th < config_.plausible_range.lower[j];
      c.add(Fault::kAngleImplausible, j, th,
            low ? config_.plausible_range.lower[j] : config_.plausible_range.upper[j]);
    }
  }
  for (int j = 0; j < 3; ++j) {
    if (!sensors_ok) continue;
    const double w = e.omega[j];
    const bool rate_bad = !std::isfinite(w) || std::abs(w) > config_.max_plausible_rate_rad_s;
    if (persisted(rate_bad_since_ns_[static_cast<std::size_t>(j)], rate_bad, j))
      c.add(Fault::kRateImplausible, j, w, config_.max_plausible_rate_rad_s);
  }
}

Supervisor::Condition Supervisor::evaluate_conditions(const core::EstimatedState& e,
                                                      const SupervisorInputs& in) noexcept {
  // Every present condition goes into the mask; the first in this priority order (machine
  // stops and operator first, then the loop and links, then sensors) is the one reported.
  Conditions c;
  link_conditions(in, c);
  const bool sensors_ok = sensor_conditions(e, in.now_ns, c);
  plausibility_conditions(e, in.now_ns, sensors_ok, c);
  const std::int64_t estimate_age = in.now_ns - e.time_ns;
  const std::int64_t slack_ns = to_ns(config_.cycle_period_s);
  if (!e.valid || estimate_age > slack_ns || estimate_age < -slack_ns)
    c.add(Fault::kEstimatorInvalid, kNoJoint);
  out_.conditions = c.mask;
  return c.first;
}

// Rule 9's re-arm, shared by the enable and by every interruption of an engaged cycle.
void Supervisor::require_centred(const TeleopInput& t, std::int64_t now) noexcept {
  // From here on no motion before a neutral sample received after this cycle's (the one held now
  // predates the interruption, whoever sent it).
  if (sticks_centred_needed_) return;
  sticks_centred_needed_ = true;
  centred_after_ns_ = t.present && t.receive_ns > now ? t.receive_ns : now;
}

// Step 1 and rule 8: what ends an engagement before any request is looked at.
void Supervisor::latch_engaged_faults(const Condition& cond, const SupervisorInputs& in) noexcept {
  const std::int64_t now = in.now_ns;
  // Faults while engaged latch and drop to neutral in this very cycle.
  if (engaged_) {
    Condition f = cond;
    if (in.plc.state == PlcState::kEnabled) plc_seen_enabled_ = true;
    // Our enable request is what brings the PLC out of neutral / watchdog, so those states are
    // faults only once the PLC has been enabled since we engaged, or had its grace time.
    const bool plc_due = plc_seen_enabled_ || now - engaged_since_ns_ > to_ns(config_.plc_enable_timeout_s);
    if (f.fault == Fault::kNone && plc_due) {
      if (in.plc.state == PlcState::kWatchdog) f = {Fault::kPlcWatchdog, kNoJoint};
      if (in.plc.state == PlcState::kNeutral) f = {Fault::kPlcNotEnabled, kNoJoint};
    }
    if (f.fault != Fault::kNone) {
      out_.conditions |= fault_bit(f.fault);
      latch(f, now);
      disengage();
    }
  }
  // Rule 8: another client in control (or none) never inherits this engagement.
  if (engaged_ && in.control_epoch != engaged_epoch_) disengage();
}

// Step 2: the operator's explicit requests; disable wins over enable.
void Supervisor::handle_enable_disable(const Condition& cond, const SupervisorInputs& in) noexcept {
  const std::int64_t now = in.now_ns;
  if (in.task.disable) {
    disengage();
  } else if (in.task.enable && engaged_) {
    // A repeated enable is answered as every enable is (rule 9): it re-arms, so the arm stops
    // until the operator has centred the sticks, instead of carrying on under a deflected stick.
    sticks_centred_needed_ = false;
    require_centred(in.teleop, now);
  } else if (in.task.enable && !engaged_) {
    // An enable that arrives in the cycle a fault latched was sent before the operator could
    // see that fault: it does not clear it.
    const bool fault_this_cycle = out_.fault != Fault::kNone && out_.fault_time_ns == now;
    if (cond.fault == Fault::kNone && !fault_this_cycle) {
      engaged_ = true;
      engaged_since_ns_ = now;
      engaged_epoch_ = in.control_epoch;
      plc_seen_enabled_ = false;
      deadman_rearm_needed_ = false;
      // An enable must not start the arm with the sticks already deflected (the operator might
      // be holding them from before the fault): motion waits for one centred sample, sent after
      // the enable (the sample held now may be the previous holder's, or from before the stop).
      sticks_centred_needed_ = false;
      require_centred(in.teleop, now);
      out_.fault = Fault::kNone;
      out_.fault_joint = kNoJoint;
      out_.fault_time_ns = 0;
      out_.fault_value = std::numeric_limits<double>::quiet_NaN();
      out_.fault_limit = std::numeric_limits<double>::quiet_NaN();
    } else {
      out_.enable_refused = true;
      if (cond.fault == Fault::kNone) {
        out_.enable_blocker = out_.fault;
        out_.enable_blocker_joint = out_.fault_joint;
        out_.enable_blocker_value = out_.fault_value;
        out_.enable_blocker_limit = out_.fault_limit;
      }
    }
  }
  out_.engaged = engaged_;
}

// Step 3: teleop freshness by local receive time, and the deadman / centred-sticks state it moves.
Supervisor::TeleopVerdict Supervisor::judge_teleop(const SupervisorInputs& in) noexcept {
  // A receive time up to one cycle after now is a command stamped later in this cycle by the
  // receiving thread. Rule 8: a sample accepted under another control epoch is not this holder's
  // command.
  const TeleopInput& t = in.teleop;
  TeleopVerdict v;
  v.present = t.present && t.control_epoch == in.control_epoch;
  const std::int64_t teleop_age = in.now_ns - t.receive_ns;
  v.fresh = v.present && teleop_age <= to_ns(config_.teleop_timeout_s) &&
            teleop_age >= -to_ns(config_.cycle_period_s);
  if (v.present && !v.fresh && t.deadman && engaged_) deadman_rearm_needed_ = true;
  if (v.fresh && !t.deadman) deadman_rearm_needed_ = false;
  v.neutral_command = v.fresh && t.deadman && t.axes_neutral;
  if (v.neutral_command && t.receive_ns > centred_after_ns_) sticks_centred_needed_ = false;
  return v;
}

// Why the operator's controls do not allow motion now (kNone: they do).
Fault Supervisor::teleop_gate(const TeleopVerdict& v, const TeleopInput& t) const noexcept {
  if (!v.present) return Fault::kNoCommand;
  if (!v.fresh) return Fault::kTeleopTimeout;
  if (deadman_rearm_needed_) return Fault::kDeadmanRearm;
  if (!t.deadman) return Fault::kDeadmanReleased;
  if (sticks_centred_needed_) return Fault::kSticksNotCentred;
  return Fault::kNone;
}

// Step 4: the mode asked for and what stands in its way; a task's automation mode wins over teleop.
Supervisor::ModeChoice Supervisor::select_mode(const SupervisorInputs& in, const TeleopVerdict& v) noexcept {
  const TeleopInput& t = in.teleop;
  const Mode task_mode = in.task.automation_mode;
  ModeChoice c;
  c.automation_requested = is_automation_mode(task_mode);
  if (task_mode == Mode::kNeutral) automation_blocked_ = false;
  if (!engaged_) {
    c.why = out_.fault != Fault::kNone ? out_.fault : Fault::kNotEnabled;
  } else if (task_mode != Mode::kNeutral && !c.automation_requested) {
    c.why = Fault::kInvalidRequest;
  } else if (c.automation_requested &&
             (config_.drivable_modes & (1u << static_cast<unsigned>(task_mode))) == 0) {
    c.why = Fault::kInvalidRequest;
  } else if (c.automation_requested) {
    if (automation_blocked_) {
      c.why = Fault::kAutomationBlocked;
    } else {
      c.why = config_.automation_requires_deadman ? teleop_gate(v, t) : Fault::kNone;
      c.want = task_mode;
    }
  } else {
    c.why = teleop_gate(v, t);
    if (c.why == Fault::kNone) {
      if (t.requested_mode == Mode::kNeutral) {
        c.why = Fault::kNoCommand;
      } else if (!is_teleop_mode(t.requested_mode) ||
                 (config_.drivable_modes & (1u << static_cast<unsigned>(t.requested_mode))) == 0) {
        c.why = Fault::kInvalidRequest;
      } else {
        c.want = t.requested_mode;
      }
    }
  }
  if (engaged_) {
    out_.request_plc_enable = true;
    if (c.why == Fault::kNone && in.plc.state != PlcState::kEnabled) c.why = Fault::kPlcNotEnabled;
  }
  return c;
}

// Steps 5 and rule 9: the verdict, and what a cycle without motion does to the engagement and task.
void Supervisor::grant(const ModeChoice& c, const SupervisorInputs& in, const TeleopVerdict& v) noexcept {
  out_.motion_allowed = c.why == Fault::kNone && c.want != Mode::kNeutral;
  out_.mode = out_.motion_allowed ? c.want : Mode::kNeutral;
  out_.inhibit = out_.motion_allowed ? Fault::kNone : c.why;

  // Rule 9: an engaged cycle without motion is an interruption, unless it only waits for the PLC
  // (the enable already asked for centred sticks) or the operator is sending a neutral command.
  if (engaged_ && !out_.motion_allowed && c.why != Fault::kPlcNotEnabled && !v.neutral_command)
    require_centred(in.teleop, in.now_ns);

  // A stopped automation task is cancelled, not paused: the trajectory it was following is no
  // longer where the arm is. Waiting for the PLC right after enable is not a stop.
  if (c.automation_requested && !out_.motion_allowed && c.why != Fault::kPlcNotEnabled) {
    out_.abort_task = true;
    automation_blocked_ = true;
  }
}

SupervisorOutput Supervisor::update(const core::EstimatedState& estimate,
                                    const SupervisorInputs& in) noexcept {
  const Condition cond = evaluate_conditions(estimate, in);
  have_time_ = true;
  last_now_ns_ = in.now_ns;

  // Per-cycle fields; the latched fault fields persist.
  out_.motion_allowed = false;
  out_.mode = Mode::kNeutral;
  out_.request_plc_enable = false;
  out_.enable_refused = false;
  out_.abort_task = false;
  out_.enable_blocker = cond.fault;
  out_.enable_blocker_joint = cond.joint;
  out_.enable_blocker_value = cond.value;
  out_.enable_blocker_limit = cond.limit;

  latch_engaged_faults(cond, in);                     // 1. faults while engaged, and rule 8's hand-over
  handle_enable_disable(cond, in);                    // 2. the operator's requests
  const TeleopVerdict teleop = judge_teleop(in);      // 3. the operator's controls
  const ModeChoice choice = select_mode(in, teleop);  // 4. the mode and what blocks it
  grant(choice, in, teleop);                          // 5. the verdict
  return out_;
}

}  // namespace exc::control
