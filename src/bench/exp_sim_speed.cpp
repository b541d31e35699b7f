// sim_speed: how fast the lock-step simulation runs (simulated seconds per wall second), the
// plant alone and with the daemon's loop, and the loop's own compute time per control period (the
// machine file's, 10 ms as shipped).
// The plant is kept busy in both runs (valves moving), so the figure is not that of an idle model.
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "teleop_run.hpp"

namespace exc::bench {

Result run_sim_speed(const Options& o) {
  Result r;
  r.title = "Simulation speed and loop compute time";
  const double sim_s = o.duration_s.value_or(60.0);
  const double period_s = static_cast<double>(machine_period_ns(o.machine_file)) * 1e-9;
  const auto cycles = static_cast<int>(std::lround(sim_s / period_s));
  const double two_pi = 2.0 * std::numbers::pi;

  // A: the SimBus alone, driven open-loop by PLC frames (every valve sinusoidal, full hydraulics).
  double plant_factor = 0.0;
  {
    PlcRig rig(o.plant_file, o.seed, machine_period_ns(o.machine_file));
    rig.enable();
    const std::int64_t t0 = monotonic_ns();
    for (int i = 0; i < cycles; ++i) {
      const double t = static_cast<double>(i) * period_s;
      rig.command({0.6 * std::sin(two_pi * t / 8.0), 0.6 * std::sin(two_pi * t / 6.0),
                   0.6 * std::sin(two_pi * t / 5.0)},
                  true);
      rig.advance_period();
    }
    const double wall = static_cast<double>(monotonic_ns() - t0) * 1e-9;
    plant_factor = sim_s / wall;
  }

  // B: the daemon's loop in lock-step with the plant, joint teleop streaming every cycle.
  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  LockstepRig rig(o.plant_file, machine, o.seed);
  const bool engaged = rig.engage();
  std::vector<double> cycle_s;
  cycle_s.reserve(static_cast<std::size_t>(cycles));
  // A latched fault stops the arm; the operator re-enables so the run keeps the arm moving. Faults
  // are counted: in this normal use there should be none.
  const TeleopRunResult run = run_teleop_sines(rig, cycles, period_s, {{0.4, 0.4, 0.5}, {8.0, 6.0, 5.0}},
                                               [&](std::int64_t, double c) { cycle_s.push_back(c); });
  const double wall = run.wall_s;
  const int faults = run.faults;
  const double daemon_factor = sim_s / wall;
  const double c_mean = mean(cycle_s), c_p99 = quantile(cycle_s, 0.99), c_max = quantile(cycle_s, 1.0);
  const double moving_fraction = static_cast<double>(run.moving_cycles) / static_cast<double>(cycles);

  r.metric("simulated_duration_s", sim_s);
  r.metric("plant_realtime_factor", plant_factor);
  r.metric("daemon_plant_realtime_factor", daemon_factor);
  r.metric("loop_cycle_mean_s", c_mean);
  r.metric("loop_cycle_p99_s", c_p99);
  r.metric("loop_cycle_max_s", c_max);
  r.metric("loop_cycle_budget_fraction_p99", c_p99 / period_s);
  r.metric("moving_cycle_fraction", moving_fraction);
  r.metric("faults_during_run", faults);
  r.paper_value("control_period_s", 0.01);  // "The control frequency of all controllers is set to 100 Hz"

  r.summary = "Lock-step speed over " + fmt(sim_s, 0) +
              " s of simulated time: (A) the `SimBus` alone, its valves driven open-loop by PLC frames; "
              "(B) the daemon's `ControlLoop` plus the plant, joint teleop streaming sinusoidal axes "
              "every cycle (the arm moved in " +
              fmt(100.0 * moving_fraction, 0) +
              " % of the cycles). Compute time per cycle is CLOCK_MONOTONIC around `loop.cycle()` alone "
              "(decode, estimate, supervise, control, encode): the part that must fit the " +
              fmt(period_s * 1e3, 0) +
              " ms period "
              "on the cab PC. Target: at least 50x real time, so that tests and benchmarks of minutes "
              "of machine time run in seconds.";
  Table t;
  t.header = {"measure", "ours", "target / paper"};
  t.rows.push_back({"plant alone [simulated s / wall s]", fmt(plant_factor, 1) + "x", ">= 50x"});
  t.rows.push_back({"daemon loop + plant [simulated s / wall s]", fmt(daemon_factor, 1) + "x", ">= 50x"});
  t.rows.push_back({"loop.cycle() mean [us]", fmt(c_mean * 1e6, 1),
                    "period " + fmt(period_s * 1e6, 0) + " us (paper: 100 Hz)"});
  t.rows.push_back({"loop.cycle() p99 [us]", fmt(c_p99 * 1e6, 1), ""});
  t.rows.push_back({"loop.cycle() max [us]", fmt(c_max * 1e6, 1), ""});
  t.rows.push_back({"p99 share of the " + fmt(period_s * 1e3, 0) + " ms period",
                    fmt(100.0 * c_p99 / period_s, 2) + " %", ""});
  t.rows.push_back({"faults latched during the run", std::to_string(faults), "0"});
  r.tables.push_back(t);
  if (faults > 0)
    r.notes.push_back("**Finding:** the daemon latched " + std::to_string(faults) +
                      " fault(s) during this ordinary sinusoidal joint-teleop run (" +
                      fault_list(run.reasons) +
                      "); the bench re-enabled each time as an operator would. No fault was injected: these "
                      "are false trips of the safety rules, reported to their owners.");
  if (!engaged)
    r.notes.push_back("**Warning:** the daemon did not engage joint teleop; run B measured a neutral loop.");
  r.notes.push_back(
      "The machine is shared (other builds may run at the same time), so wall-clock figures vary "
      "between runs; the maximum cycle time in particular includes scheduler preemption of this "
      "unprivileged, non-real-time process.");
  if (plant_factor < 50.0 || daemon_factor < 50.0) r.notes.push_back("**Below the 50x target on this run.**");
  return r;
}

}  // namespace exc::bench
