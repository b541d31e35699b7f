// The joint fit on data the daemon itself produced: calibration sweep tasks (task_cmd_t
// KIND_CALIBRATION_SWEEP) run by the daemon's loop on the simulated plant through CAN frames, the
// EXC_STATE it publishes turned into rows by sweep_data_from_states, fitted by fit_joints. This is
// the path of `collect` + `exc-fit-joints --from-log`, with the procedure reduced to one joint.
// Loose bounds (the figures are exc-bench's); it prints what it measured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "exc/calib/joint_fit.hpp"
#include "harness.hpp"
#include "state_sample_of.hpp"

namespace exc::calib {
namespace {

using daemon::testing::Harness;

struct Collector {
  Harness h;
  std::vector<StateSample> states;
  double sweep_s = 0.0;  // simulated time spent in sweep tasks

  void step(int n) {
    for (int i = 0; i < n; ++i) {
      h.run(1);
      const lcm::ArmStateSnapshot& s = h.sink.last_state;
      states.push_back(testing::sample_of(s, static_cast<int>(states.size()) + 1));
      if (h.loop.sweep_running()) sweep_s += h.period_s();
    }
  }
  // One run as collect does it: towards `stop` (clamped to the margin), cancelled after max_s.
  void run(int j, double duty, double stop, double max_s) {
    const double margin = h.loop.modes().sweep().margin_rad(j, duty) + 0.01;
    const double lo = h.machine.limits.joints.lower[j] + margin,
                 hi = h.machine.limits.joints.upper[j] - margin;
    stop = std::clamp(stop, lo, hi);
    const double th = h.loop.estimate().theta[j];
    if (duty > 0 ? th >= stop - 0.02 : th <= stop + 0.02) return;
    h.commands.task(lcm::TaskKind::kCalibrationSweep, {static_cast<double>(j), duty, stop});
    step(2);
    const auto n = static_cast<int>(max_s / h.period_s());
    for (int i = 0; i < n && h.loop.sweep_running(); ++i) step(1);
    if (h.loop.sweep_running()) h.commands.task(lcm::TaskKind::kCancel);
    step(40);  // at rest before the next run
  }
};

TEST(DaemonSweepFit, TheDaemonsSweepsFitTheStickWithinTheGoal) {
  Collector c;
  c.step(30);
  c.h.commands.teleop({0, 0, 0}, true);
  c.h.commands.task(lcm::TaskKind::kEnable);
  c.step(10);
  const int j = 1;
  const double lo = c.h.machine.limits.joints.lower[j], hi = c.h.machine.limits.joints.upper[j];
  c.run(j, -0.6, lo, 60.0);  // to the bottom
  c.run(j, 0.6, hi, 60.0);   // p_ref through the range, both ways
  c.run(j, -0.6, lo, 60.0);
  for (const double p : {0.1, 0.18, 0.26, 0.3, 0.34, 0.38, 0.45, 0.52, 0.7, 0.85, 1.0}) {
    const double th = c.h.loop.estimate().theta[j];
    const bool up_first = th < 0.5 * (lo + hi);
    for (const double sign : {up_first ? 1.0 : -1.0, up_first ? -1.0 : 1.0}) {
      c.run(j, sign * p, sign > 0 ? hi : lo, 3.0);
    }
  }
  const SweepData d = sweep_data_from_states(c.states, "daemon", "");
  const core::MachineConfig m = c.h.machine;
  const JointFitResult r = fit_joints(d, m);
  std::printf("%s", format_joint_report(r).c_str());
  std::printf("daemon sweeps: %.1f s of sweep tasks for the stick, %.1f s simulated in all\n", c.sweep_s,
              static_cast<double>(c.states.size()) * c.h.period_s());
  const JointFit& f = r.joints[j];
  ASSERT_TRUE(f.fitted) << format_joint_report(r);
  EXPECT_LT(f.pwm_error_p95, 0.03);
  EXPECT_GT(f.holdout_samples, 100);
  EXPECT_LT(c.sweep_s, 180.0);
  // Both directions and the dead zone come from the data.
  EXPECT_GT(f.model.velocity(0.5 * (lo + hi), 0.6), 0.0);
  EXPECT_LT(f.model.velocity(0.5 * (lo + hi), -0.6), 0.0);
  EXPECT_GT(f.direction[0].deadzone, 0.1);
  EXPECT_GT(f.direction[1].deadzone, 0.1);
  EXPECT_NO_THROW(core::validate_machine_config(apply_joint_fit(m, r, "00", "2026-12-15")));
}

}  // namespace
}  // namespace exc::calib
