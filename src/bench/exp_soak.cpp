// soak: the daemon's ControlLoop on the plant in lock-step for simulated hours (default 2 h,
// --duration S), joint teleop streaming slow sinusoids every cycle as an operator would, so the
// estimator, supervisor, controllers and CAN codecs run the whole time with the arm moving.
// Reported at the start and at the end of the run (the first and the last simulated minute): the
// compute time of loop.cycle() (mean, p99, max: CLOCK_MONOTONIC around the cycle alone) and the
// process's resident memory (VmRSS, /proc/self/status); over the whole run: faults latched (each
// re-enabled as an operator would: deadman released, pressed, enable), cycles moving, wall time.
// What a soak can show in lock-step: growth (memory, compute time) and false trips; real-time
// behaviour (jitter, overruns) is the paced daemon's and needs the machine.
// In air (plant_without_soil, as the other teleop experiments): blind sinusoids over the whole
// range of every joint are not digging, and with the soil they drove the bucket into the soil's
// near edge (S0 x = x_min), where Soil::deposit finds no cell for material pushed towards the
// cab and stacks it as a ~225 m column on cell 0; its bearing force (1.3 MN) threw the bucket at
// 27 rad/s, which the supervisor rightly latched as an inclinometer jump / implausible rate (the
// "250 false faults" were true ones, of the plant). Digging is dig/grade's bench.
#include <array>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "teleop_run.hpp"

namespace exc::bench {
namespace {

/// VmRSS of this process [bytes]; NaN if /proc is not readable.
double resident_bytes() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = NAN;
      in >> kb;
      return kb * 1024.0;
    }
    std::getline(in, key);
  }
  return NAN;
}

struct Window {
  std::vector<double> cycle_s;
  double rss_bytes = NAN;
};

}  // namespace

Result run_soak(const Options& o) {
  Result r;
  r.title = "Soak: simulated hours of joint teleop in lock-step";
  const double sim_s = o.duration_s.value_or(7200.0);
  const double period_s = static_cast<double>(machine_period_ns(o.machine_file)) * 1e-9;
  const auto cycles = static_cast<std::int64_t>(std::llround(sim_s / period_s));
  const std::int64_t window = std::min<std::int64_t>(std::llround(60.0 / period_s), cycles / 2);

  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  LockstepRig rig(plant_without_soil(o.plant_file), machine, o.seed);
  const bool engaged = rig.engage();
  Window start, end;
  start.cycle_s.reserve(static_cast<std::size_t>(window));
  end.cycle_s.reserve(static_cast<std::size_t>(window));
  start.rss_bytes = resident_bytes();
  // Periods of 40, 30 and 25 s: the whole range of each joint, slowly, for hours.
  const TeleopRunResult run = run_teleop_sines(rig, cycles, period_s, {{0.35, 0.35, 0.4}, {40.0, 30.0, 25.0}},
                                               [&](std::int64_t i, double c) {
                                                 if (i < window) start.cycle_s.push_back(c);
                                                 if (i >= cycles - window) end.cycle_s.push_back(c);
                                               });
  const double wall_s = run.wall_s;
  const int faults = run.faults;
  end.rss_bytes = resident_bytes();
  const double moving_fraction = static_cast<double>(run.moving_cycles) / static_cast<double>(cycles);

  r.metric("soak_simulated_s", sim_s);
  r.metric("soak_wall_s", wall_s);
  r.metric("soak_realtime_factor", sim_s / wall_s);
  r.metric("soak_moving_cycle_fraction", moving_fraction);
  r.metric("soak_faults", faults);
  r.metric("soak_rss_start_bytes", start.rss_bytes);
  r.metric("soak_rss_end_bytes", end.rss_bytes);
  r.metric("soak_cycle_mean_start_s", mean(start.cycle_s));
  r.metric("soak_cycle_mean_end_s", mean(end.cycle_s));
  r.metric("soak_cycle_p99_start_s", quantile(start.cycle_s, 0.99));
  r.metric("soak_cycle_p99_end_s", quantile(end.cycle_s, 0.99));
  r.metric("soak_cycle_max_start_s", quantile(start.cycle_s, 1.0));
  r.metric("soak_cycle_max_end_s", quantile(end.cycle_s, 1.0));

  r.summary = fmt(sim_s / 3600.0, 2) + " simulated hours (" + fmt(wall_s, 0) +
              " s wall) of the daemon's ControlLoop on the plant (in air: no soil) in lock-step, joint "
              "teleop streaming "
              "sinusoids every cycle (the arm moved in " +
              fmt(100.0 * moving_fraction, 0) +
              " % of the cycles). Start = the first, end = the last simulated minute. Compute time is "
              "CLOCK_MONOTONIC around loop.cycle() alone; memory is the whole process's VmRSS (plant "
              "included). Lock-step cannot show jitter or overruns: those are the paced daemon's.";
  Table t;
  t.header = {"measure", "start", "end"};
  t.rows.push_back(
      {"loop.cycle() mean [us]", fmt(mean(start.cycle_s) * 1e6, 1), fmt(mean(end.cycle_s) * 1e6, 1)});
  t.rows.push_back({"loop.cycle() p99 [us]", fmt(quantile(start.cycle_s, 0.99) * 1e6, 1),
                    fmt(quantile(end.cycle_s, 0.99) * 1e6, 1)});
  t.rows.push_back({"loop.cycle() max [us]", fmt(quantile(start.cycle_s, 1.0) * 1e6, 1),
                    fmt(quantile(end.cycle_s, 1.0) * 1e6, 1)});
  t.rows.push_back({"resident memory VmRSS [MiB]", fmt(start.rss_bytes / 1048576.0, 1),
                    fmt(end.rss_bytes / 1048576.0, 1)});
  t.rows.push_back({"faults latched (whole run)", "", std::to_string(faults)});
  r.tables.push_back(t);
  if (faults > 0)
    r.notes.push_back("**Finding:** " + std::to_string(faults) + " fault(s) latched with nothing injected (" +
                      fault_list(run.reasons) + "); the bench re-enabled each time as an operator would.");
  if (!engaged)
    r.notes.push_back("**Warning:** the daemon did not engage joint teleop; the soak ran a neutral loop.");
  return r;
}

}  // namespace exc::bench
