// joint_teleop_step: steps of one joint-teleop axis, the daemon in joint teleop (open-loop
// feedforward through the linearised PWM of Section IV; joint teleop has no velocity feedback). The axis is
// chosen so that the machine file's joint model (Eq. 9) predicts the target joint rate; the rate
// the plant then reaches, how fast (rise 10-90 %, settling to 5 %) and how far from the prediction
// (steady-state error) is the feedforward's quality. The paper's Table I "FF" row (Eq. 10 alone,
// stick) is the nearest published comparison; its FF-PID row is measured by `velocity`.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/control/joint_teleop.hpp"
#include "exc/control/modes.hpp"

namespace exc::bench {
namespace {

constexpr std::array<const char*, 3> kJoint{"boom", "stick", "bucket"};
constexpr std::array<double, 3> kTargets{0.2, 0.4, 0.6};
// The paper's Table I, FF row (stick): rise time, settling time [s], steady-state error [rad/s].
constexpr std::array<std::array<double, 3>, 3> kPaperFf{
    {{0.096, 0.537, -0.056}, {0.137, 0.668, -0.103}, {0.245, 0.701, -0.093}}};
constexpr double kStepS = 1.5;  // step length; steady state = mean over its last 0.5 s

struct StepMetrics {
  double steady = NAN, rise = NAN, settle = NAN, mean_abs_err = NAN;
};

/// Step metrics of a response w(t) (times t from the step, signed rates), target w_d.
StepMetrics analyse(const std::vector<double>& t, const std::vector<double>& w, double w_d) {
  StepMetrics m;
  std::vector<double> tail, abs_err;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= kStepS - 0.5) tail.push_back(w[i]);
    abs_err.push_back(std::abs(w[i] - w_d));
  }
  m.steady = mean(tail);
  m.mean_abs_err = mean(abs_err);
  const double s = m.steady;
  if (!std::isfinite(s) || std::abs(s) < 1e-6) return m;
  double t10 = NAN, t90 = NAN, last_out = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double f = w[i] / s;  // fraction of the final value
    if (!std::isfinite(t10) && f >= 0.1) t10 = t[i];
    if (!std::isfinite(t90) && f >= 0.9) t90 = t[i];
    if (std::abs(w[i] - s) > 0.05 * std::abs(s)) last_out = t[i];
  }
  m.rise = t90 - t10;
  // Still outside the band inside the averaging window: the ripple exceeds 5 % of the final
  // value, so the response never settles in the sense of the definition.
  m.settle = last_out < kStepS - 0.5 ? last_out : NAN;
  return m;
}

struct StepRun {
  double axis = 0, w_pred = 0, duty = 0;
  std::vector<double> tt, wt, te, we;  // truth every 1 ms, estimate every cycle
  std::string stopped_by;              // who changed the feedforward duty, and when ("" none)
};

/// What every step shares: the machine file, the plant in air, a JointTeleop built as the daemon
/// builds its own.
struct StepBench {
  const core::MachineConfig& machine;
  const sim::PlantConfig& no_soil;
  const control::JointTeleop& teleop;
};

// One step of joint j towards sgn at |target| rad/s from `pose` (its joint j entry is replaced
// by a start well inside the soft limits, outside their slow-down band, on the side the step
// moves away from). In air: the soil's forces are off, so this is the no-load response.
StepRun run_step(const StepBench& b, int j, int sgn, double target, std::array<double, 3> pose,
                 std::uint64_t seed) {
  const core::MachineConfig& machine = b.machine;
  const core::JointLimits& soft = machine.limits.joints;
  const control::JointTeleop& teleop = b.teleop;
  const auto ju = static_cast<std::size_t>(j);
  const double w_d = sgn * target;
  StepRun s;
  LockstepRig rig(b.no_soil, machine, seed);
  const double margin = 0.3;
  pose[ju] = sgn > 0 ? soft.lower[j] + margin : soft.upper[j] - margin;
  rig.sim.set_pose(pose);
  if (!rig.engage()) throw std::runtime_error("joint_teleop_step: the daemon did not engage joint teleop");

  // The axis whose linearised duty the machine file's joint model says gives w_d at this angle
  // (Eq. 9), found on a JointTeleop built exactly as the daemon builds its own.
  const core::JointModel& jm = machine.joint_model[ju];
  const double theta0 = rig.loop.estimate().theta[j];
  auto predicted = [&](double a) { return jm.velocity(theta0, teleop.linearised_duty(j, a)); };
  double a_lo = 0.0, a_hi = sgn;
  for (int it = 0; it < 60; ++it) {
    const double a_mid = 0.5 * (a_lo + a_hi);
    (std::abs(predicted(a_mid)) < std::abs(w_d) ? a_lo : a_hi) = a_mid;
  }
  s.axis = a_hi;
  s.w_pred = predicted(s.axis);
  std::array<double, 3> axes{0, 0, 0};
  axes[ju] = s.axis;
  rig.commands.teleop(axes, true);

  const std::int64_t t0 = rig.sim.now_ns();
  const auto n_cycles = static_cast<int>(rig.runner.cycles_in(kStepS));
  for (int c = 0; c < n_cycles; ++c) {
    rig.cycle_only();
    if (c == 5) s.duty = rig.sink.last_state.duty[ju];
    // The step is meant to be pure feedforward: note when a limit or the supervisor changed the
    // duty the linearisation gives, and why.
    if (std::abs(rig.sink.last_state.duty[ju] - teleop.linearised_duty(j, s.axis)) > 1e-9 &&
        s.stopped_by.empty()) {
      const control::SupervisorOutput& sup = rig.loop.supervision();
      s.stopped_by = !sup.motion_allowed
                         ? control::to_string(sup.fault != control::Fault::kNone ? sup.fault : sup.inhibit)
                         : "a soft or workspace limit";
      if (!sup.motion_allowed && sup.fault_joint >= 0 && sup.fault_joint < 4) {
        constexpr std::array<const char*, 4> kSensorName{"boom", "stick", "bucket", "cab"};
        s.stopped_by +=
            std::string(" [") + kSensorName[static_cast<std::size_t>(sup.fault_joint)] + " sensor]";
      }
      s.stopped_by += " at " + fmt(static_cast<double>(c) * rig.period_s(), 2) + " s";
    }
    s.te.push_back(static_cast<double>(rig.sim.now_ns() - t0) * 1e-9);
    s.we.push_back(rig.loop.estimate().omega[j]);
    for (int ms = 0; ms < rig.substeps_per_cycle(); ++ms) {
      s.tt.push_back(static_cast<double>(rig.sim.now_ns() - t0) * 1e-9);
      s.wt.push_back(rig.sim.truth().omega_rad_s[ju]);
      rig.substep();
    }
  }
  return s;
}

/// The step table (every joint, both ways, each target), the stick's trace, and what it counted.
struct StepTable {
  Table t;
  Trace tr;
  std::vector<double> stick_abs_err;
  int limited = 0;
};

// Every joint's steps from the usual poses, one table row and a set of metrics each.
StepTable step_table(Result& r, const Options& o, const StepBench& b) {
  StepTable st;
  auto& [t, tr, stick_abs_err, limited] = st;
  const std::array<double, 3> initial = b.no_soil.initial_theta_rad;
  t.header = {"joint",
              "target [rad/s]",
              "axis",
              "duty",
              "steady [rad/s]",
              "e_ss [rad/s]",
              "t_r [s]",
              "t_s [s]",
              "t_r / t_s from estimate [s]",
              "paper FF t_r / t_s / e_ss (stick)",
              "duty changed by"};
  tr.name = "joint_teleop_step";
  tr.attributes = {{"joint", "stick"}, {"omega_unit", "rad/s"}};

  for (int j = 0; j < 3; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    for (int sgn : {+1, -1}) {
      for (std::size_t k = 0; k < kTargets.size(); ++k) {
        const double w_d = sgn * kTargets[k];
        // Boom steps with the stick half in and the bucket half curled; the others with the boom up.
        std::array<double, 3> pose = initial;
        if (j == 0) {
          pose[1] = 1.3;
          pose[2] = 1.2;
        } else {
          pose[0] = 0.7;
        }
        StepRun run = run_step(b, j, sgn, kTargets[k], pose, o.seed + ju * 10 + k);
        const double axis = run.axis, w_pred = run.w_pred, duty = run.duty;
        const std::vector<double>&tt = run.tt, &wt = run.wt, &te = run.te, &we = run.we;
        const std::string& stopped_by = run.stopped_by;
        if (!stopped_by.empty()) ++limited;
        // A step the daemon stopped is not a feedforward response: no figures for it.
        const StepMetrics m = stopped_by.empty() ? analyse(tt, wt, w_d) : StepMetrics{};
        const StepMetrics me = stopped_by.empty() ? analyse(te, we, w_d) : StepMetrics{};
        const double e_ss = (m.steady - w_pred) * sgn;  // < 0: slower than the prediction
        const std::string key =
            std::string(kJoint[ju]) + (sgn > 0 ? "_pos_" : "_neg_") + name_number(kTargets[k], 1);
        r.metric(key + "_axis", axis);
        r.metric(key + "_predicted_rad_s", w_pred);
        r.metric(key + "_duty", duty);
        r.metric(key + "_steady_state_rad_s", m.steady);
        r.metric(key + "_steady_state_error_rad_s", e_ss);
        r.metric(key + "_rise_time_s", m.rise);
        r.metric(key + "_settling_time_s", m.settle);
        r.metric(key + "_rise_time_estimate_s", me.rise);
        r.metric(key + "_settling_time_estimate_s", me.settle);
        std::string paper = "";
        if (j == 1 && sgn > 0) {
          const auto& p = kPaperFf[k];
          paper = fmt(p[0], 3) + " / " + fmt(p[1], 3) + " / " + fmt(p[2], 3);
          stick_abs_err.push_back(m.mean_abs_err);
          for (std::size_t i = 0; i < tt.size(); i += 5) {
            tr.column("target_rad_s").push_back(w_d);
            tr.column("t_s").push_back(tt[i]);
            tr.column("omega_true_rad_s").push_back(wt[i]);
            tr.column("omega_est_rad_s").push_back(we[std::min(i / 10, we.size() - 1)]);
          }
        }
        t.rows.push_back({kJoint[ju], fmt(w_d, 1), fmt(axis, 3), fmt(duty, 3), fmt(m.steady, 3), fmt(e_ss, 3),
                          fmt(m.rise, 3), fmt(m.settle, 3), fmt(me.rise, 3) + " / " + fmt(me.settle, 3),
                          paper, stopped_by});
      }
    }
  }
  return st;
}

// The boom-up steps from a low boom with the arm stretched out (the largest gravity moment): does
// the daemon keep its feedforward, or does a safety rule trip? Returns the stops.
int extended_pose_steps(const Options& o, const StepBench& b, Table& ext) {
  const std::array<double, 3> initial = b.no_soil.initial_theta_rad;
  ext.header = {"boom up from a low pose, stick out (theta2 1.9, theta3 1.6 rad)", "duty", "steady [rad/s]",
                "outcome"};
  int trips = 0;
  for (std::size_t k = 0; k < kTargets.size(); ++k) {
    std::array<double, 3> pose = initial;
    pose[1] = 1.9;
    pose[2] = 1.6;
    const StepRun run = run_step(b, 0, +1, kTargets[k], pose, o.seed + 100 + k);
    const StepMetrics m = analyse(run.tt, run.wt, run.w_pred);
    if (!run.stopped_by.empty()) ++trips;
    ext.rows.push_back({"target " + fmt(kTargets[k], 1) + " rad/s", fmt(run.duty, 3), fmt(m.steady, 3),
                        run.stopped_by.empty() ? "feedforward held" : "stopped: " + run.stopped_by});
  }
  return trips;
}

}  // namespace

Result run_joint_teleop_step(const Options& o) {
  Result r;
  r.title = "Joint-teleop steps (open-loop feedforward)";
  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  const sim::PlantConfig no_soil = plant_without_soil(o.plant_file);
  const control::JointTeleop teleop(machine.joint_model, machine.arm,
                                    control::limit_settings_from(machine.limits));
  const StepBench setup{machine, no_soil, teleop};

  StepTable st = step_table(r, o, setup);
  const std::vector<double>& stick_abs_err = st.stick_abs_err;
  const int limited = st.limited;
  Table ext;
  const int trips = extended_pose_steps(o, setup, ext);
  r.metric("boom_up_extended_pose_stops", trips);
  for (std::size_t k = 0; k < kTargets.size(); ++k) {
    const std::string key = "ff_stick_" + name_number(kTargets[k], 1);
    r.paper_value(key + "_rise_time_s", kPaperFf[k][0]);
    r.paper_value(key + "_settling_time_s", kPaperFf[k][1]);
    r.paper_value(key + "_steady_state_error_rad_s", kPaperFf[k][2]);
  }
  r.paper_value("ff_step_mean_abs_error_rad_s", 0.141);
  r.paper_value("ffpid_step_mean_abs_error_rad_s", 0.051);
  r.metric("stick_pos_step_mean_abs_error_rad_s", mean(stick_abs_err));
  r.metric("steps_changed_by_limits", limited);
  r.tables.push_back(st.t);
  r.tables.push_back(ext);
  r.traces.push_back(st.tr);
  r.plots.emplace_back(
      "joint_teleop_step.png",
      "Stick steps to 0.2 / 0.4 / 0.6 rad/s through joint teleop (open-loop feedforward): true and "
      "estimated joint rate");

  r.summary =
      "The daemon in joint teleop; one axis steps from 0 to the value that the machine file's joint model "
      "(Eq. 9, the linearised PWM of Section IV) predicts gives the target rate, held for " +
      fmt(kStepS, 1) +
      " s, from a pose well inside the soft limits, in air (the soil's forces switched off). This is "
      "open-loop feedforward only: joint teleop has no "
      "velocity feedback (the FF-PID controller of Eq. 10-12 is measured by `velocity`, section 9). "
      "Rise time 10-90 % and settling time (to within 5 % of the final value, from the moment the loop "
      "read the command; *n/a*: the ripple stays above 5 % of the final value) on the plant's true joint "
      "rate sampled every 1 ms; the same from the daemon's "
      "estimate (what the paper could measure) beside. *e_ss* is the steady-state rate minus the target "
      "(negative: slower than the joint model predicts). The paper's Table I gives these figures for its "
      "FF controller on the stick: they are the nearest comparison, labelled as such.";
  r.notes.push_back(
      "The steady-state error here is the error of the machine file's joint model (Eq. 9) against this "
      "plant: with the shipped nominal file (a generic 20 t class model: dead zone 0.2, linear v_n, "
      "constant omega_m) it is the generic model's; with the file the joint-model fit of Section III-B "
      "produced (exc-fit-joints; the machine file line below says which was used) it is the fit's "
      "residual, and the FF-PID loop removes the rest. Mean |omega - target| over the stick's positive "
      "steps: " +
      fmt(mean(stick_abs_err), 3) + " rad/s (paper, over its Fig. 8 steps: FF 0.141, FF-PID 0.051 rad/s).");
  if (limited > 0)
    r.notes.push_back(
        "**Note:** in " + std::to_string(limited) +
        " of the steps above something changed the feedforward duty (last column): those rows are "
        "not pure feedforward.");
  if (trips > 0)
    r.notes.push_back(
        "**Finding:** from a low boom with the arm stretched out, " + std::to_string(trips) + " of " +
        std::to_string(kTargets.size()) +
        " boom-up steps were stopped by the daemon's own safety rule (second table): the arm's acceleration "
        "at "
        "the far end disturbs the bucket inclinometer (it measures specific force) enough for the jump / "
        "rate-plausibility check to fire. That is a false trip in normal operation, reported to the "
        "estimator's owners. The first table's boom rows start from a less stretched pose (stick half in), "
        "where it is rarer; where it still happened the row says so in its last column.");
  return r;
}

}  // namespace exc::bench
