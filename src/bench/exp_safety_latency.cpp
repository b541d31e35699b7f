// safety_latency: for each injected fault, the time from the injection to (a) the daemon's first
// neutral command (all duties zero in the cycle's output) and (b) the PLC's applied neutral (the
// plant's true valve duty all zero), while the arm is moving in joint teleop. Injections land at
// every 1 ms offset within the control period (the machine file's, 10 ms as shipped), so the figures cover
// the phase between fault and loop.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/control/modes.hpp"

namespace exc::bench {
namespace {

struct FaultCase {
  const char* key;          // metric name stem
  const char* description;  // table text
  std::function<void(LockstepRig&)> inject;
  double daemon_bound_s;  // worst case from docs/SAFETY.md's rules and the plant's timing
  double plc_bound_s;
  const char* bound_why;
};

bool plc_neutral(const sim::Truth& t) {
  return t.duty[0] == 0.0 && t.duty[1] == 0.0 && t.duty[2] == 0.0;
}

struct Trial {
  double daemon_s = NAN, plc_s = NAN;
  std::string reason;
};

Trial run_trial(const Options& o, const core::MachineConfig& machine, const FaultCase& c, int offset_ms,
                std::uint64_t seed) {
  LockstepRig rig(o.plant_file, machine, seed);
  if (!rig.engage()) throw std::runtime_error("safety_latency: the daemon did not engage joint teleop");
  const std::array<double, 3> axes{0.4, 0.4, 0.4};  // every joint commanded to move
  rig.commands.teleop(axes, true);
  rig.run(rig.runner.cycles_in(0.3));
  if (rig.neutral()) throw std::runtime_error("safety_latency: the arm is not moving before the fault");
  Trial tr;
  rig.cycle_only();
  for (int ms = 0; ms < offset_ms; ++ms) rig.substep();
  const std::int64_t t_inj = rig.sim.now_ns();
  c.inject(rig);
  int ms = offset_ms;
  for (int guard = 0; guard < 1500 && (!std::isfinite(tr.daemon_s) || !std::isfinite(tr.plc_s)); ++guard) {
    if (ms == rig.substeps_per_cycle()) {
      ms = 0;
      rig.cycle_only();
      if (!std::isfinite(tr.daemon_s) && rig.neutral()) {
        tr.daemon_s = static_cast<double>(rig.sim.now_ns() - t_inj) * 1e-9;
        const control::SupervisorOutput& sup = rig.loop.supervision();
        tr.reason = control::to_string(sup.fault != control::Fault::kNone ? sup.fault : sup.inhibit);
      }
    }
    rig.substep();
    ++ms;
    if (!std::isfinite(tr.plc_s) && plc_neutral(rig.sim.truth()))
      tr.plc_s = static_cast<double>(rig.sim.now_ns() - t_inj) * 1e-9;
  }
  return tr;
}

}  // namespace

Result run_safety_latency(const Options& o) {
  Result r;
  r.title = "Safety reaction times";
  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  const sim::PlantConfig plant = sim::load_plant(o.plant_file);
  const double cyc = static_cast<double>(daemon::control_period_ns(machine)) * 1e-9, step = plant.timestep_s;
  const double sensor_period = 1.0 / plant.inclinometer.rate_hz;
  const double can_delay = plant.inclinometer.can_delay_s;
  const double status_period = plant.plc_status_period_ms * 1e-3;
  const double watchdog = plant.plc_watchdog_ms * 1e-3;
  const double stale = machine.safety.sensor_stale_periods * machine.sensors.sensor[0].period_s;
  const double next_frame = sensor_period + can_delay;

  const std::vector<FaultCase> cases = {
      {"sensor_stopped", "boom inclinometer stops sending",
       [](LockstepRig& g) { g.sim.set_sensor_fault(0, sim::SensorFault::kStopped); }, can_delay + stale + cyc,
       can_delay + stale + cyc + step,
       "the last frame still in flight (CAN delay), stale 2.5 periods after its arrival, + 1 cycle"},
      {"sensor_frozen", "stick inclinometer frozen (same value, fresh frames)",
       [](LockstepRig& g) { g.sim.set_sensor_fault(1, sim::SensorFault::kFrozen); },
       machine.safety.frozen_time_s + next_frame + cyc,
       machine.safety.frozen_time_s + next_frame + cyc + step,
       "frozen_time while moving from the last changed frame, + 1 cycle"},
      {"sensor_error", "bucket inclinometer reports error",
       [](LockstepRig& g) { g.sim.set_sensor_fault(2, sim::SensorFault::kError); }, next_frame + cyc,
       next_frame + cyc + step, "next frame (period + CAN delay), + 1 cycle"},
      {"sensor_jump", "boom inclinometer jumps by 0.4 rad",
       [](LockstepRig& g) { g.sim.add_sensor_jump(0, 0.4); }, next_frame + cyc, next_frame + cyc + step,
       "next frame, + 1 cycle"},
      {"plc_estop", "hard-wired e-stop pressed (PLC input)",
       [](LockstepRig& g) { g.sim.set_plc_estop(true); }, status_period + cyc, step,
       "PLC: its next step; daemon: next PLC status, + 1 cycle"},
      {"cab_lever", "operator moves a cab lever (PLC flag)",
       [](LockstepRig& g) { g.sim.set_operator_lever(true); }, status_period + cyc,
       status_period + cyc + step, "next PLC status, + 1 cycle; the PLC follows the daemon's neutral frame"},
      {"bus_off", "CAN bus-off", [](LockstepRig& g) { g.sim.set_bus_off(true); }, cyc, watchdog + step,
       "daemon: next cycle; PLC: its 50 ms watchdog (no frame reaches it)"},
      {"teleop_silence", "teleop client goes silent (link lost)",
       [](LockstepRig& g) { g.commands.silence(); }, machine.safety.teleop_timeout_s + cyc,
       machine.safety.teleop_timeout_s + cyc + step,
       "200 ms after the last command the loop read, + 1 cycle"},
      {"deadman_release", "operator releases the deadman",
       [](LockstepRig& g) {
         g.commands.teleop({0.4, 0.4, 0.4}, false);
       },
       cyc, cyc + step, "next cycle"},
      {"loop_overrun", "the loop stood still past the PLC's command deadline",
       [watchdog](LockstepRig& g) { g.runner.force_stall(static_cast<std::int64_t>(watchdog * 1e9)); }, cyc,
       cyc + step, "next cycle"},
  };

  Table t;
  t.header = {"fault",
              "daemon neutral mean / max [ms]",
              "PLC applied neutral mean / max [ms]",
              "bound daemon / PLC [ms]",
              "within",
              "reason published"};
  int within = 0;
  const auto offsets = static_cast<int>(daemon::control_period_ns(machine) / kSubstepNs);  // one per ms
  for (std::size_t ci = 0; ci < cases.size(); ++ci) {
    const FaultCase& c = cases[ci];
    std::vector<double> d, p;
    std::string reason;
    bool all_detected = true;
    for (int off = 0; off < offsets; ++off) {
      const Trial tr = run_trial(o, machine, c, off, o.seed + ci * 100 + static_cast<std::uint64_t>(off));
      if (!std::isfinite(tr.daemon_s) || !std::isfinite(tr.plc_s)) all_detected = false;
      d.push_back(tr.daemon_s);
      p.push_back(tr.plc_s);
      if (reason.empty()) reason = tr.reason;
    }
    const double dmax = *std::max_element(d.begin(), d.end()), pmax = *std::max_element(p.begin(), p.end());
    const bool ok = all_detected && dmax <= c.daemon_bound_s + 1e-9 && pmax <= c.plc_bound_s + 1e-9;
    within += ok ? 1 : 0;
    const std::string k = c.key;
    r.metric(k + "_daemon_neutral_mean_s", mean(d));
    r.metric(k + "_daemon_neutral_max_s", all_detected ? dmax : NAN);
    r.metric(k + "_plc_neutral_mean_s", mean(p));
    r.metric(k + "_plc_neutral_max_s", all_detected ? pmax : NAN);
    r.metric(k + "_daemon_bound_s", c.daemon_bound_s);
    r.metric(k + "_plc_bound_s", c.plc_bound_s);
    t.rows.push_back(
        {c.description, fmt_ms(mean(d)) + " / " + fmt_ms(dmax, 0), fmt_ms(mean(p)) + " / " + fmt_ms(pmax, 0),
         fmt_ms(c.daemon_bound_s, 0) + " / " + fmt_ms(c.plc_bound_s, 0), ok ? "yes" : "**no**", reason});
  }
  r.metric("faults_within_bound_fraction", static_cast<double>(within) / static_cast<double>(cases.size()));
  r.tables.push_back(t);
  Table why;
  why.header = {"fault", "how the bound is made up"};
  for (const FaultCase& c : cases) why.rows.push_back({c.key, c.bound_why});
  r.tables.push_back(why);
  r.summary =
      "The arm moving in joint teleop (all three axes at 0.4), one fault injected per trial, " +
      std::to_string(offsets) +
      " trials per "
      "fault with the injection at every 1 ms offset within the " +
      fmt_ms(cyc, 0) +
      " ms control cycle. *Daemon neutral*: the "
      "first cycle whose command has all duties zero; *PLC applied neutral*: the first 1 ms plant step at "
      "which the valve duty the plant applies is zero (the PLC acts on a frame at the next plant step). "
      "Bounds are the worst cases that the safety rules (docs/SAFETY.md) allow with this plant's timing "
      "(sensor period " +
      fmt_ms(sensor_period, 0) + " ms, CAN delay " + fmt_ms(can_delay, 0) + " ms, PLC status every " +
      fmt_ms(status_period, 0) + " ms, PLC watchdog " + fmt_ms(watchdog, 0) +
      " ms). The paper reports no safety timings; the rules are the product's own (docs/SAFETY.md).";
  return r;
}

}  // namespace exc::bench
