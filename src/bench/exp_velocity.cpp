// velocity: the joint velocity controller of Eq. (10)-(12) in the daemon's loop on the plant, FF
// (Eq. 10 alone), PID (Eq. 11 alone) and FF-PID (Eq. 12), the paper's comparison (Table I,
// Figs. 8-9). Per joint: a step sequence (+w, 0, -w, 0, 1.5 s each) and a periodic demand
// (w sin(2 pi t / 4 s), two periods), commanded in-process (ControlLoop::command_joint_velocity,
// under joint teleop's supervisor rules). Errors are |omega_true - omega_d| from the plant's truth
// at every cycle, averaged over the whole run; the FF-PID stick step at 0.4 rad/s gives rise time
// (10-90 %), settling time (+/- 5 %) and steady-state error as Table I defines them, beside the
// open-loop FF's. The controllers feed back the loop's velocity estimate (the machine file's kind).
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "bench.hpp"
#include "bounds.hpp"
#include "commission.hpp"

namespace exc::bench {
namespace {

constexpr std::array<const char*, 3> kJoint{"boom", "stick", "bucket"};
constexpr std::array<double, 3> kAmplitude{0.2, 0.4, 0.6};  // rad/s, within each joint's reach
constexpr std::array<control::VelocityControlMode, 3> kModes{control::VelocityControlMode::kFeedforward,
                                                             control::VelocityControlMode::kPid,
                                                             control::VelocityControlMode::kFfPid};
constexpr std::array<const char*, 3> kModeName{"ff", "pid", "ffpid"};
constexpr double kStepS = 1.5;
constexpr double kPeriodS = 4.0;
constexpr double kTransientS = 0.3;  // a step's transient: dead time + 2-3 spool lags
constexpr double kLowSpeed = 0.03;   // rad/s: a joint's share of 0.15 m/s at the tip
constexpr double kLowStepS = 2.0;
constexpr double kLowRampPeak = 0.05;  // rad/s
constexpr double kLowRampS = 8.0;

struct Run {
  double mean_abs_error = NAN;
  double transient_error = NAN;  // the part of mean_abs_error within kTransientS of a demand change
  std::vector<double> t, w, w_d;
  std::vector<double> w_est, duty;  // the loop's estimate and the applied duty (traces)
  std::vector<double> compute_s;
  std::vector<double> age_oldest_s, age_newest_s;  // sensor-to-command age of each cycle
};

// How a run differs from the shipped daemon: beyond-the-paper adaptation of the feedforward's
// gain, and the cycle started by the sensor group instead of the timer.
struct Variant {
  bool adapt = false;
  daemon::Trigger trigger = daemon::Trigger::kTimer;
  /// The demand's sign turned towards the farther soft limit from the start pose (a long step
  /// must not run into the limit, which slows it and spoils the steady state).
  bool toward_room = false;
  /// Before the measured run, the joint is driven to within kPrepositionMarginRad of the nearer
  /// soft limit and held still for a second, so that a step towards the farther one has the whole
  /// range (the stick's 0.74 rad on ze205e is 1.8 s at 0.4 rad/s; from mid-range the run reached
  /// the limit's slow-down within 1.2 s, which Table I's steady state then averaged).
  bool preposition = false;
};

constexpr double kPrepositionMarginRad = 0.06;
constexpr double kPrepositionSpeed = 0.3;  // rad/s

// Runs omega_d(t) on joint j for `duration` seconds in a fresh rig.
template <class Demand>
Run run_demand(const Options& o, const core::MachineConfig& m, control::VelocityControlMode mode, int j,
               double duration, Demand demand, Variant v = {}) {
  Run r;
  LockstepRig rig(plant_without_soil(o.plant_file), m, o.seed);
  rig.loop.set_velocity_mode(mode);
  rig.loop.set_velocity_adaptation(v.adapt);
  if (!rig.engage()) return r;
  rig.runner.set_trigger(v.trigger);
  if (v.preposition) {
    const double th0 = rig.loop.estimate().theta[j];
    const bool to_lower = th0 - m.limits.joints.lower[j] <= m.limits.joints.upper[j] - th0;
    const double goal = to_lower ? m.limits.joints.lower[j] + kPrepositionMarginRad
                                 : m.limits.joints.upper[j] - kPrepositionMarginRad;
    Eigen::Vector3d omega = Eigen::Vector3d::Zero();
    for (int i = 0; i < static_cast<int>(8.0 / rig.period_s()); ++i) {
      const double th = rig.loop.estimate().theta[j];
      if (to_lower ? th <= goal : th >= goal) break;
      omega[j] = to_lower ? -kPrepositionSpeed : kPrepositionSpeed;
      rig.loop.command_joint_velocity(omega);
      rig.runner.cycle();
      rig.runner.finish_period();
    }
    omega[j] = 0.0;
    for (int i = 0; i < static_cast<int>(1.0 / rig.period_s()); ++i) {
      rig.loop.command_joint_velocity(omega);
      rig.runner.cycle();
      rig.runner.finish_period();
    }
  }
  double dir = 1.0;
  if (v.toward_room) {
    const double th = rig.loop.estimate().theta[j];
    dir = m.limits.joints.upper[j] - th >= th - m.limits.joints.lower[j] ? 1.0 : -1.0;
  }
  const double t0 = rig.t_s();
  std::vector<double> err;
  const int n = static_cast<int>(duration / rig.period_s());
  for (int i = 0; i < n; ++i) {
    const double t = rig.t_s() - t0;
    const double wd = dir * demand(t);
    Eigen::Vector3d omega = Eigen::Vector3d::Zero();
    omega[j] = wd;
    rig.loop.command_joint_velocity(omega);
    // The loop's cycle() alone, timed around the call (the snapshot's cycle_time_s stops before
    // the publish and the task status).
    const std::int64_t c0 = daemon::monotonic_ns();
    rig.runner.cycle();
    r.compute_s.push_back(static_cast<double>(daemon::monotonic_ns() - c0) * 1e-9);
    rig.runner.finish_period();
    const daemon::SensorCommandAge& age = rig.loop.sensor_command_age();
    if (age.valid) {
      r.age_oldest_s.push_back(static_cast<double>(age.oldest_ns) * 1e-9);
      r.age_newest_s.push_back(static_cast<double>(age.newest_ns) * 1e-9);
    }
    // Errors at the cycle's own time grid: with the sensor trigger the period is the sensors'.
    const double w = rig.sim.truth().omega_rad_s[static_cast<std::size_t>(j)];
    err.push_back(std::abs(w - wd));
    r.t.push_back(t);
    r.w.push_back(w);
    r.w_d.push_back(wd);
    r.w_est.push_back(rig.loop.control_estimate().omega[j]);
    r.duty.push_back(rig.sim.truth().duty[static_cast<std::size_t>(j)]);
  }
  r.mean_abs_error = mean(err);
  // The part of the mean accumulated within kTransientS of a change of the demand (a step's start,
  // stop or reversal): what the valve's dead time and lag cost before any feedback can act.
  double transient = 0.0, since_change = 1e9;
  for (std::size_t i = 0; i < err.size(); ++i) {
    if (i == 0 ? r.w_d[0] != 0.0 : r.w_d[i] != r.w_d[i - 1]) since_change = 0.0;
    if (since_change < kTransientS) transient += err[i];
    since_change += rig.period_s();
  }
  r.transient_error = err.empty() ? NAN : transient / static_cast<double>(err.size());
  return r;
}

double step_demand(double t, double w) {
  const int phase = static_cast<int>(t / kStepS) % 4;
  return phase == 0 ? w : phase == 2 ? -w : 0.0;
}

struct StepMetrics {
  double rise = NAN, settle = NAN, steady_error = NAN;
};

// Table I's definitions on a step from rest to w_d (the steady state: the last 0.5 s).
StepMetrics analyse_step(const Run& r, double w_d, double length_s) {
  StepMetrics m;
  std::vector<double> tail;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] >= length_s - 0.5) tail.push_back(r.w[i]);
  }
  const double s = mean(tail);
  m.steady_error = (s - w_d) * (w_d < 0.0 ? -1.0 : 1.0);  // > 0: faster than demanded
  if (!std::isfinite(s) || std::abs(s) < 1e-6) return m;
  double t10 = NAN, t90 = NAN, last_out = 0.0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const double f = r.w[i] / s;
    if (!std::isfinite(t10) && f >= 0.1) t10 = r.t[i];
    if (!std::isfinite(t90) && f >= 0.9) t90 = r.t[i];
    if (std::abs(r.w[i] - s) > 0.05 * std::abs(s)) last_out = r.t[i];
  }
  m.rise = t90 - t10;
  m.settle = last_out < length_s - 0.5 ? last_out : NAN;
  return m;
}

/// The three modes' mean errors per joint (steps, periodic) and what the FF-PID runs measured beside.
struct ModeComparison {
  std::array<std::array<double, 3>, 3> steps{}, periodic{};
  std::vector<double> compute;
  Run timer_ages_steps, timer_ages_periodic;  // the FF-PID runs' sensor-to-command ages (timer)
};

// The paper's comparison, FF / PID / FF-PID on every joint: the runs the other tables compare with.
ModeComparison compare_modes(Result& r, const Options& o, const core::MachineConfig& m) {
  ModeComparison c;
  auto& [steps, periodic, compute, timer_ages_steps, timer_ages_periodic] = c;
  Table t;
  t.header = {"joint", "mode", "steps [rad/s]", "periodic [rad/s]", "paper (stick) steps / periodic"};
  for (int j = 0; j < 3; ++j) {
    const double w = kAmplitude[static_cast<std::size_t>(j)];
    for (std::size_t k = 0; k < kModes.size(); ++k) {
      const Run s = run_demand(o, m, kModes[k], j, 4 * kStepS, [w](double tt) { return step_demand(tt, w); });
      const Run p = run_demand(o, m, kModes[k], j, 2 * kPeriodS,
                               [w](double tt) { return w * std::sin(2.0 * M_PI * tt / kPeriodS); });
      if (kModes[k] == control::VelocityControlMode::kFfPid) {
        timer_ages_steps.age_oldest_s.insert(timer_ages_steps.age_oldest_s.end(), s.age_oldest_s.begin(),
                                             s.age_oldest_s.end());
        timer_ages_steps.age_newest_s.insert(timer_ages_steps.age_newest_s.end(), s.age_newest_s.begin(),
                                             s.age_newest_s.end());
        timer_ages_periodic.age_oldest_s.insert(timer_ages_periodic.age_oldest_s.end(),
                                                p.age_oldest_s.begin(), p.age_oldest_s.end());
        timer_ages_periodic.age_newest_s.insert(timer_ages_periodic.age_newest_s.end(),
                                                p.age_newest_s.begin(), p.age_newest_s.end());
      }
      steps[static_cast<std::size_t>(j)][k] = s.mean_abs_error;
      periodic[static_cast<std::size_t>(j)][k] = p.mean_abs_error;
      compute.insert(compute.end(), s.compute_s.begin(), s.compute_s.end());
      compute.insert(compute.end(), p.compute_s.begin(), p.compute_s.end());
      const std::string base = std::string(kModeName[k]) + "_" + kJoint[static_cast<std::size_t>(j)];
      r.metric(base + "_mean_abs_error_steps_rad_s", s.mean_abs_error);
      r.metric(base + "_mean_abs_error_periodic_rad_s", p.mean_abs_error);
      r.metric(base + "_steps_transient_error_rad_s", s.transient_error);
      static constexpr std::array<const char*, 3> kPaper{"0.141 / 0.111", "0.070 / 0.093", "0.051 / 0.052"};
      t.rows.push_back({kJoint[static_cast<std::size_t>(j)], kModeName[k], fmt(s.mean_abs_error),
                        fmt(p.mean_abs_error), j == 1 ? kPaper[k] : "-"});
    }
  }
  r.tables.push_back(t);
  return c;
}

// What no causal controller beats on this plant (bounds.hpp, docs/CONTROL.md "Bounds"): the
// same demands, sampled as the runs sample them, beside the FF-PID figures.
void bound_figures(Result& r, const Options& o, const core::MachineConfig& m, const ModeComparison& c) {
  const auto& steps = c.steps;
  const auto& periodic = c.periodic;
  Table tb;
  tb.header = {"joint", "signal", "FF-PID [rad/s]", "bound [rad/s]", "FF-PID / bound"};
  for (int j = 0; j < 3; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const double w = kAmplitude[jj];
    const double dt = static_cast<double>(machine_period_ns(o.machine_file)) * 1e-9;
    std::vector<double> sd, pd;
    for (int i = 0; i < static_cast<int>(4 * kStepS / dt); ++i) sd.push_back(step_demand(i * dt, w));
    for (int i = 0; i < static_cast<int>(2 * kPeriodS / dt); ++i)
      pd.push_back(w * std::sin(2.0 * M_PI * i * dt / kPeriodS));
    const JointBound jb = joint_bound(m, j);
    const double bs = velocity_tracking_bound(sd, dt, jb, false);
    const double bp = velocity_tracking_bound(pd, dt, jb, true);
    const std::string base = std::string("ffpid_") + kJoint[jj];
    r.metric(base + "_mean_abs_error_steps_rad_s_bound", bs);
    r.metric(base + "_mean_abs_error_periodic_rad_s_bound", bp);
    tb.rows.push_back({kJoint[jj], "steps", fmt(steps[jj][2]), fmt_bound(bs), fmt_ratio(steps[jj][2], bs)});
    tb.rows.push_back(
        {kJoint[jj], "periodic", fmt(periodic[jj][2]), fmt_bound(bp), fmt_ratio(periodic[jj][2], bp)});
  }
  r.tables.push_back(tb);
  r.notes.push_back(
      "Bounds (`*_bound`; docs/CONTROL.md \"Bounds\"): from the machine file's identified valves. A step the "
      "controller is not told of in advance cannot be followed before the frame that answers it has passed "
      "the valve: the identified dead time (command frame -> motion seen by the inclinometers) less the "
      "sensing share (twice the slowest sensor period plus one loop period, an overestimate of what sensing "
      "adds); then the spool opens or closes at its lag's full rate (target at full opening, the fastest "
      "posture's speed) until the new demand is reached. Summed over the four changes, sampled on the loop's "
      "grid as the figure is. The periodic demand is smooth: after its start a causal controller can predict "
      "it from its past, so the only unavoidable error is its start's dead time; its bound is near zero and "
      "the periodic figure is not limited by the plant's timing.");
}

// Beyond the paper: the same signals with the feedforward's gain adapted online, and with the
// cycle started by the sensor group; then the sensor-to-command ages of timer against trigger.
void variant_figures(Result& r, const Options& o, const core::MachineConfig& m, const ModeComparison& mc) {
  const auto& steps = mc.steps;
  const auto& periodic = mc.periodic;
  const Run& timer_ages_steps = mc.timer_ages_steps;
  const Run& timer_ages_periodic = mc.timer_ages_periodic;
  // Beyond the paper (adapt_*: FF and FF-PID with the online adaptation of k_s) and the cycle
  // started on the sensor group's arrival (trigger_*: FF-PID), the same signals.
  Table tv;
  tv.header = {"joint", "variant", "steps [rad/s]", "periodic [rad/s]", "shipped (timer, no adaptation)"};
  std::vector<double> age_timer_old, age_timer_new, age_trig_old, age_trig_new;
  for (int j = 0; j < 3; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const double w = kAmplitude[jj];
    struct Case {
      const char* name;
      control::VelocityControlMode mode;
      Variant v;
      std::size_t shipped;
    };
    const Case cases[] = {
        {"adapt_ff", control::VelocityControlMode::kFeedforward, {true, daemon::Trigger::kTimer}, 0},
        {"adapt_ffpid", control::VelocityControlMode::kFfPid, {true, daemon::Trigger::kTimer}, 2},
        {"trigger_ffpid", control::VelocityControlMode::kFfPid, {false, daemon::Trigger::kSensorGroup}, 2}};
    for (const Case& c : cases) {
      const Run s = run_demand(
          o, m, c.mode, j, 4 * kStepS, [w](double tt) { return step_demand(tt, w); }, c.v);
      const Run p = run_demand(
          o, m, c.mode, j, 2 * kPeriodS, [w](double tt) { return w * std::sin(2.0 * M_PI * tt / kPeriodS); },
          c.v);
      const std::string base = std::string(c.name) + "_" + kJoint[jj];
      r.metric(base + "_mean_abs_error_steps_rad_s", s.mean_abs_error);
      r.metric(base + "_mean_abs_error_periodic_rad_s", p.mean_abs_error);
      tv.rows.push_back({kJoint[jj], c.name, fmt(s.mean_abs_error), fmt(p.mean_abs_error),
                         fmt(steps[jj][c.shipped]) + " / " + fmt(periodic[jj][c.shipped])});
      if (c.v.trigger == daemon::Trigger::kSensorGroup) {
        for (const Run* x : {&s, &p}) {
          age_trig_old.insert(age_trig_old.end(), x->age_oldest_s.begin(), x->age_oldest_s.end());
          age_trig_new.insert(age_trig_new.end(), x->age_newest_s.begin(), x->age_newest_s.end());
        }
      }
    }
  }
  r.tables.push_back(tv);
  for (const Run* x : {&timer_ages_steps, &timer_ages_periodic}) {
    age_timer_old.insert(age_timer_old.end(), x->age_oldest_s.begin(), x->age_oldest_s.end());
    age_timer_new.insert(age_timer_new.end(), x->age_newest_s.begin(), x->age_newest_s.end());
  }
  // Sensor-to-command age: how old the inclinometers' newest samples are when the command frame
  // leaves (the oldest of the four sensors' newest, and the youngest), timer against sensor trigger.
  r.metric("sensor_to_command_age_oldest_mean_s", mean(age_timer_old));
  r.metric("sensor_to_command_age_oldest_max_s", quantile(age_timer_old, 1.0));
  r.metric("sensor_to_command_age_newest_mean_s", mean(age_timer_new));
  r.metric("trigger_sensor_to_command_age_oldest_mean_s", mean(age_trig_old));
  r.metric("trigger_sensor_to_command_age_oldest_max_s", quantile(age_trig_old, 1.0));
  r.metric("trigger_sensor_to_command_age_newest_mean_s", mean(age_trig_new));
  Table ta;
  ta.header = {"cycle start", "oldest sample, mean [ms]", "oldest, max [ms]", "newest, mean [ms]"};
  ta.rows.push_back({"timer (shipped)", fmt_ms(mean(age_timer_old), 1),
                     fmt_ms(quantile(age_timer_old, 1.0), 1), fmt_ms(mean(age_timer_new), 1)});
  ta.rows.push_back({"sensor group", fmt_ms(mean(age_trig_old), 1), fmt_ms(quantile(age_trig_old, 1.0), 1),
                     fmt_ms(mean(age_trig_new), 1)});
  r.tables.push_back(ta);
}

/// Table I's stick step: FF-PID and the open-loop FF (their traces go into the result last).
struct StepRuns {
  Run ffpid, ff;
};

// Table I at 0.4 rad/s on the stick, from the preposition towards the farther limit.
StepRuns table_one_step(Result& r, const Options& o, const core::MachineConfig& m) {
  // 1.5 s at 0.4 rad/s is 0.6 rad: inside the stick's range from the preposition (its far end
  // is what the soft limit's slow-down would otherwise put into the steady state).
  constexpr double kLen = 1.5;
  Variant room;
  room.toward_room = true;
  room.preposition = true;
  const Run ffpid = run_demand(
      o, m, control::VelocityControlMode::kFfPid, 1, kLen, [](double) { return 0.4; }, room);
  const Run ff = run_demand(
      o, m, control::VelocityControlMode::kFeedforward, 1, kLen, [](double) { return 0.4; }, room);
  // Towards the farther limit: +0.4 or -0.4 rad/s (the steady-state error is signed like the demand).
  const double w_step = ffpid.w_d.empty() ? 0.4 : ffpid.w_d.back();
  const StepMetrics a = analyse_step(ffpid, w_step, kLen);
  const StepMetrics b = analyse_step(ff, w_step, kLen);
  r.metric("ffpid_stick_rise_time_s", a.rise);
  r.metric("ffpid_stick_settling_time_s", a.settle);
  r.metric("ffpid_stick_steady_state_error_rad_s", a.steady_error);
  r.metric("ff_stick_rise_time_s", b.rise);
  r.metric("ff_stick_settling_time_s", b.settle);
  r.metric("ff_stick_steady_state_error_rad_s", b.steady_error);
  r.paper_value("ffpid_stick_rise_time_s", 0.05);
  r.paper_value("ffpid_stick_settling_time_s", 0.592);
  r.paper_value("ffpid_stick_steady_state_error_rad_s", 0.003);
  Table ti;
  ti.header = {"stick 0.4 rad/s", "t_r [s]", "t_s [s]", "e_ss [rad/s]", "paper t_r / t_s / e_ss"};
  ti.rows.push_back({"FF-PID", fmt(a.rise), fmt(a.settle), fmt(a.steady_error), "0.05 / 0.592 / 0.003"});
  ti.rows.push_back(
      {"FF (open loop)", fmt(b.rise), fmt(b.settle), fmt(b.steady_error), "0.137 / 0.668 / -0.103"});
  r.tables.push_back(ti);

  return {ffpid, ff};
}

// Low speed: the small steps and the slow ramp through the dead zone, FF-PID and FF alone.
void low_speed_figures(Result& r, const Options& o, const core::MachineConfig& m) {
  // Low speed: what line tracking at 0.15 m/s tip speed asks of a joint, 0.01-0.05
  // rad/s, where the feedforward sits at the dead zone's edge. Small steps (+w, 0, -w, 0 at
  // kLowSpeed, 2 s each) and a slow ramp (a triangle through zero, +-kLowRampPeak over 8 s), FF-PID
  // and FF alone; the mean |omega_true - omega_d| over every cycle.
  Table tl;
  tl.header = {"joint", "mode", "steps 0.03 rad/s [rad/s]", "ramp +-0.05 rad/s [rad/s]"};
  Run low_boom;
  for (int j = 0; j < 3; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    for (const std::size_t k : {std::size_t{0}, std::size_t{2}}) {
      const Run s = run_demand(o, m, kModes[k], j, 4 * kLowStepS, [](double tt) {
        const int phase = static_cast<int>(tt / kLowStepS) % 4;
        return phase == 0 ? kLowSpeed : phase == 2 ? -kLowSpeed : 0.0;
      });
      const Run ramp = run_demand(o, m, kModes[k], j, kLowRampS, [](double tt) {
        // 0 -> +peak -> -peak -> 0: two crossings of zero, each through the dead zone.
        const double x = tt / kLowRampS;
        return kLowRampPeak * (x < 0.25 ? 4.0 * x : x < 0.75 ? 2.0 - 4.0 * x : 4.0 * x - 4.0);
      });
      const std::string base = std::string(kModeName[k]) + "_" + kJoint[jj];
      r.metric(base + "_low_speed_mean_abs_error_rad_s", s.mean_abs_error);
      r.metric(base + "_slow_ramp_mean_abs_error_rad_s", ramp.mean_abs_error);
      tl.rows.push_back({kJoint[jj], kModeName[k], fmt(s.mean_abs_error), fmt(ramp.mean_abs_error)});
      if (j == 0 && k == 2) low_boom = s;
    }
  }
  r.tables.push_back(tl);
  Trace tlow;
  tlow.name = "velocity_ffpid_boom_low_speed";
  tlow.column("t_s") = low_boom.t;
  tlow.column("omega_rad_s") = low_boom.w;
  tlow.column("omega_d_rad_s") = low_boom.w_d;
  tlow.column("omega_estimate_rad_s") = low_boom.w_est;
  tlow.column("duty") = low_boom.duty;
  r.traces.push_back(tlow);
}

}  // namespace

Result run_velocity(const Options& o) {
  Result r;
  r.title = "Joint velocity control: FF, PID, FF-PID (Eq. 10-12)";
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  r.summary =
      "The daemon's loop drives each joint through the velocity stage of Eq. (10)-(12) with the three "
      "modes of the paper's comparison, on the plant without soil. Steps: +w, 0, -w, 0 (1.5 s each, w = "
      "0.2 / 0.4 / 0.6 rad/s for boom / stick / bucket); periodic: w sin(2 pi t / 4 s) for 8 s. Errors "
      "are mean |omega_true - omega_d| over every cycle, from the plant's truth. The controllers feed back "
      "the loop's velocity estimate (`velocity_estimate.kind` = " +
      std::string(m.velocity_estimate.kind == core::VelocityEstimatorKind::kKalman ? "kalman" : "slope") +
      "). The machine file is the one printed below: with --plant, the nominal file commissioned on this "
      "plant by the calibration tools (exc-bench commission), so FF alone is the fitted joint model's "
      "feedforward, far better than the paper's (stick steps 0.141 rad/s). `*_steps_transient_error_rad_s` "
      "is the part of the steps figure accumulated within 0.3 s of each change of the demand: what the "
      "valve's dead time and spool lag cost before any feedback can act. FF-PID here adds, beyond the "
      "paper, the spool-lag compensation of the stick and bucket valves (JointVelocityController's "
      "SpoolLead) and, on the boom, the learnt dead-zone edge and the valve-play inverse (DeadZoneEdge); FF "
      "is the "
      "paper's, PID alone the paper's structure with its own machine-file gains (`gains.velocity_pid`). "
      "`*_low_speed_mean_abs_error_rad_s`: steps +-0.03 rad/s (2 s each, what line tracking at 0.15 m/s "
      "asks); `*_slow_ramp_mean_abs_error_rad_s`: a triangle through zero, +-0.05 rad/s over 8 s. Table I's "
      "stick step starts 0.06 rad from the stick's nearer soft limit and runs 1.5 s towards the far one "
      "(from mid-range a 2 s step reached the far limit's slow-down).";
  const ModeComparison c = compare_modes(r, o, m);
  bound_figures(r, o, m, c);
  int ordered = 0;
  for (std::size_t j = 0; j < 3; ++j) {
    if (c.steps[j][2] < c.steps[j][1] && c.steps[j][1] < c.steps[j][0]) ++ordered;
    if (c.periodic[j][2] < c.periodic[j][1] && c.periodic[j][1] < c.periodic[j][0]) ++ordered;
  }
  r.metric("ordering_ffpid_pid_ff_count", ordered);  // of 6 (3 joints x steps / periodic)

  variant_figures(r, o, m, c);
  r.paper_value("ffpid_stick_mean_abs_error_steps_rad_s", 0.051);
  r.paper_value("ffpid_stick_mean_abs_error_periodic_rad_s", 0.052);
  r.paper_value("ff_stick_mean_abs_error_steps_rad_s", 0.141);
  r.paper_value("ff_stick_mean_abs_error_periodic_rad_s", 0.111);
  r.paper_value("pid_stick_mean_abs_error_steps_rad_s", 0.070);
  r.paper_value("pid_stick_mean_abs_error_periodic_rad_s", 0.093);

  // Table I at 0.4 rad/s, stick: FF-PID beside the open-loop FF.
  const StepRuns step = table_one_step(r, o, m);
  const Run& ffpid = step.ffpid;
  const Run& ff = step.ff;
  low_speed_figures(r, o, m);
  r.metric("loop_compute_p99_s", quantile(c.compute, 0.99));
  r.notes.push_back(
      "Goals: FF-PID mean error <= 0.025 (steps) / 0.03 (periodic) rad/s, ordering FF-PID < PID < "
      "FF on every joint, settling <= 0.4 s. `ordering_ffpid_pid_ff_count` counts the joint x signal cases "
      "(of 6) where the ordering holds. `loop_compute_p99_s`: the daemon's cycle() compute time, timed "
      "around the call, over every cycle of this experiment; settling time n/a = not within 5 % "
      "inside the run.");
  Trace tr;
  tr.name = "velocity_ffpid_stick_step";
  tr.column("t_s") = ffpid.t;
  tr.column("omega_ffpid_rad_s") = ffpid.w;
  tr.column("omega_ff_rad_s") = ff.w;
  tr.column("omega_d_rad_s") = ffpid.w_d;
  tr.column("omega_ffpid_estimate_rad_s") = ffpid.w_est;
  tr.column("duty_ffpid") = ffpid.duty;
  r.traces.push_back(tr);
  r.plots.emplace_back("velocity.png",
                       "FF-PID joint rate: demand, truth and the daemon's estimate (Figs. 8, 9)");
  return r;
}

}  // namespace exc::bench
