// bucket_lock: Eq. (15) in the daemon's loop on the plant (the paper's Fig. 12). With the lock
// switch on, the operator moves boom and stick in joint teleop (boom a sin, stick a cos, period
// 4 s, two periods), slow (a = 0.35) and fast (a = 0.8); the bucket is driven by the lock's
// feedforward and position feedback. Error: |Theta_true - Theta at the lock| in degrees.
#include <array>
#include <cmath>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"

namespace exc::bench {
namespace {

struct LockRun {
  double mean_deg = NAN, max_deg = NAN;
  std::vector<double> compute_s;
  Trace trace;  ///< demand (the angle at the lock), truth and the daemon's estimate over time
};

LockRun run_lock(const Options& o, const core::MachineConfig& m, double a) {
  LockRun out;
  LockstepRig rig(plant_without_soil(o.plant_file), m, o.seed);
  if (!rig.engage()) return out;
  rig.commands.teleop({0, 0, 0}, true, true, lcm::TeleopMode::kJoint, true);
  rig.run(3);
  const double locked = rig.sim.truth().bucket_angle_rad;
  out.trace.name = a < 0.5 ? "bucket_lock_slow" : "bucket_lock_fast";
  out.trace.attributes["title"] = "bucket lock, a = " + fmt(a, 2);
  std::vector<double> err;
  const double period = 4.0;
  const int n = static_cast<int>(2 * period / rig.period_s());
  for (int i = 0; i < n; ++i) {
    const double t = i * rig.period_s();
    rig.commands.teleop(
        {a * std::sin(2 * M_PI * t / period), a * std::sin(2 * M_PI * t / period + M_PI / 2), 0.0}, true,
        true, lcm::TeleopMode::kJoint, true);
    // cycle() alone, timed around the call (the snapshot's cycle_time_s ends before the publish).
    const std::int64_t c0 = daemon::monotonic_ns();
    rig.runner.cycle();
    out.compute_s.push_back(static_cast<double>(daemon::monotonic_ns() - c0) * 1e-9);
    rig.runner.finish_period();
    err.push_back(std::abs(rig.sim.truth().bucket_angle_rad - locked) * 180.0 / M_PI);
    out.trace.column("t_s").push_back(t);
    out.trace.column("demand_deg").push_back(locked * 180.0 / M_PI);
    out.trace.column("truth_deg").push_back(rig.sim.truth().bucket_angle_rad * 180.0 / M_PI);
    out.trace.column("estimate_deg").push_back(rig.loop.estimate().pose.bucket_angle_rad * 180.0 / M_PI);
    out.trace.column("boom_omega_true_rad_s").push_back(rig.sim.truth().omega_rad_s[0]);
    out.trace.column("stick_omega_true_rad_s").push_back(rig.sim.truth().omega_rad_s[1]);
  }
  out.mean_deg = mean(err);
  out.max_deg = max_abs(err);
  return out;
}

}  // namespace

Result run_bucket_lock(const Options& o) {
  Result r;
  r.title = "Bucket lock (Eq. 15)";
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  r.summary =
      "Lock on, then boom and stick axes a sin / a cos (period 4 s, 8 s) in joint teleop, slow a = 0.35 and "
      "fast a = 0.8; error |Theta_true - Theta_locked| from the plant's truth. The machine file used "
      "(shipped or commissioned) is named below.";
  const LockRun slow = run_lock(o, m, 0.35);
  const LockRun fast = run_lock(o, m, 0.8);
  r.metric("bucket_lock_slow_mean_error_deg", slow.mean_deg);
  r.metric("bucket_lock_slow_max_error_deg", slow.max_deg);
  r.metric("bucket_lock_fast_mean_error_deg", fast.mean_deg);
  r.metric("bucket_lock_fast_max_error_deg", fast.max_deg);
  // No honest bound (the note below): reported as none (null) rather than a number that is not one.
  r.metric("bucket_lock_slow_mean_error_deg_bound", NAN);
  r.metric("bucket_lock_fast_mean_error_deg_bound", NAN);
  std::vector<double> compute = slow.compute_s;
  compute.insert(compute.end(), fast.compute_s.begin(), fast.compute_s.end());
  r.metric("loop_compute_p99_s", quantile(compute, 0.99));
  r.paper_value("bucket_lock_slow_mean_error_deg", 0.764);
  r.paper_value("bucket_lock_fast_mean_error_deg", 3.274);
  Table t;
  t.header = {"motion", "mean [deg]", "max [deg]", "paper mean [deg]", "goal mean [deg]"};
  t.rows.push_back({"slow", fmt(slow.mean_deg), fmt(slow.max_deg), "0.764", "<= 0.5"});
  t.rows.push_back({"fast", fmt(fast.mean_deg), fmt(fast.max_deg), "3.274", "<= 1.5"});
  r.tables.push_back(t);
  r.notes.push_back(
      "Bound: none (`bucket_lock_*_mean_error_deg_bound` null; docs/CONTROL.md \"Bounds\"). The lock "
      "commands "
      "the bucket's valve in the same cycle as the boom's and the stick's, whose motion it could predict "
      "from the duties it sends itself, and the operator's inputs here are smooth; so neither dead time nor "
      "lag forces an error on a causal controller. The lock as built feeds forward the boom's and stick's "
      "*measured* rates (a joint model can be off by a factor of four at a nominal file), which costs their "
      "rate x the estimate's delay: a price of that choice, not a bound of the plant.");
  r.traces.push_back(slow.trace);
  r.traces.push_back(fast.trace);
  r.plots.emplace_back("bucket_lock.png",
                       "bucket lock: the angle held (demand), the plant's truth and the daemon's estimate");
  return r;
}

}  // namespace exc::bench
