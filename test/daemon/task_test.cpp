// Dig and grade through the daemon on the simulated plant (closed loop through CAN frames, judged
// by the plant's truth): docs/TASKS.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

using control::TaskPhase;

// The daemon with the arm commissioned: the machine file's arm parameters as the plant's truth
// (what exc-calibrate-arm finds to < 3 cm at the tip, test/calib/sim_calibration_test.cpp), so the
// task is judged on planning and control, not on the nominal file's 0.2 m of calibration error.
struct Rig {
  explicit Rig(std::uint64_t seed = 42)
      : sim(sim::default_plant_path(), seed),
        machine(commissioned(sim)),
        loop(machine, sim, commands, sink),
        runner(loop, control_period_ns(machine), sim, Pacing::kLockstep) {}
  static core::MachineConfig commissioned(const sim::SimBus& bus) {
    core::MachineConfig m = load_machine(kDefaultMachineFile, 0);
    m.arm = bus.true_arm_parameters();
    return m;
  }
  void run(std::int64_t n) { runner.run(n); }
  void run_s(double s) { runner.run_s(s); }
  [[nodiscard]] double period_s() const { return runner.period_s(); }
  void engage() {
    run_s(0.3);
    commands.teleop({0, 0, 0}, true);
    commands.task(lcm::TaskKind::kEnable);
    run_s(0.1);
  }
  [[nodiscard]] bool neutral() const {
    const auto& d = sink.last_state.duty;
    return d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0;
  }
  sim::SimBus sim;
  core::MachineConfig machine;
  FakeCommands commands;
  RecordingSink sink;
  ControlLoop loop;
  LoopRunner runner;
};

struct TaskRun {
  double seconds = 0;
  double lowest_tip_z = 1e9;
  double end_tip_z = 0;
  int phases_seen = 0;  // bit mask of TaskPhase
};

// Runs until the task ends (or `limit_s`), recording what the truth saw.
TaskRun run_task(Rig& h, double limit_s, bool verbose = false) {
  TaskRun r;
  const int n = static_cast<int>(limit_s / h.period_s());
  int last_phase = -1;
  for (int i = 0; i < n && h.loop.task_running(); ++i) {
    h.run(1);
    const sim::Truth t = h.sim.truth();
    r.lowest_tip_z = std::min(r.lowest_tip_z, t.tip_m[1]);
    const int ph = static_cast<int>(h.loop.modes().task().phase());
    r.phases_seen |= 1 << ph;
    if (verbose && ph != last_phase) {
      std::printf("t=%.2f phase %s tip (%.2f, %.2f) est (%.2f, %.2f) Theta %.2f  %s\n", i * h.period_s(),
                  control::to_string(h.loop.modes().task().phase()), t.tip_m[0], t.tip_m[1],
                  h.loop.estimate().pose.bucket_tip_m.x(), h.loop.estimate().pose.bucket_tip_m.y(),
                  t.bucket_angle_rad, h.sink.last_status.message.data());
      last_phase = ph;
    }
    r.seconds = (i + 1) * h.period_s();
  }
  r.end_tip_z = h.sim.truth().tip_m[1];
  return r;
}

TEST(Dig, RunsEveryPhaseAndEndsWithTheBucketOutOfTheGround) {
  Rig h;
  h.engage();
  const sim::Truth t0 = h.sim.truth();
  std::printf("start tip (%.2f, %.2f) Theta %.2f surface %.2f\n", t0.tip_m[0], t0.tip_m[1],
              t0.bucket_angle_rad, t0.soil_surface_z_m);
  h.commands.teleop({0, 0, 0}, true);  // the deadman held: the human in the loop
  h.commands.task(lcm::TaskKind::kDig, {6.5, t0.soil_surface_z_m, 0.3});
  h.run(1);
  ASSERT_TRUE(h.loop.task_running()) << h.sink.last_status.message.data();
  const TaskRun r = run_task(h, 40.0, true);
  EXPECT_FALSE(h.loop.task_running());
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  EXPECT_LT(r.lowest_tip_z, t0.soil_surface_z_m - 0.15) << "the bucket never cut";
  EXPECT_GT(r.end_tip_z, t0.soil_surface_z_m + 0.2) << "the bucket ended in the ground";
  std::printf("dig: %.2f s, lowest tip %.2f\n", r.seconds, r.lowest_tip_z);
}

TEST(Grade, EndsInsideALooseToleranceOfTheDesignLine) {
  Rig h;
  h.engage();
  const sim::Truth t0 = h.sim.truth();
  h.commands.teleop({0, 0, 0}, true);
  const double z = t0.soil_surface_z_m - 0.05;
  h.commands.task(lcm::TaskKind::kGrade, {7.0, z, 0.0, 3.0});
  h.run(1);
  ASSERT_TRUE(h.loop.task_running()) << h.sink.last_status.message.data();
  double worst = 0.0;
  int n = 0;
  const int limit = static_cast<int>(40.0 / h.period_s());
  for (int i = 0; i < limit && h.loop.task_running(); ++i) {
    h.run(1);
    if (h.loop.modes().task().phase() == TaskPhase::kGrade) {
      const sim::Truth t = h.sim.truth();
      if (t.tip_m[0] < 6.9 && t.tip_m[0] > 4.1) {
        worst = std::max(worst, std::abs(t.tip_m[1] - z));
        ++n;
      }
    }
  }
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  EXPECT_GT(n, 50);
  EXPECT_LT(worst, 0.10) << "tip left the design line by " << worst << " m";
  std::printf("grade: worst %.3f m over %d samples, bucket %.2f rad\n", worst, n,
              h.loop.grade_bucket_angle());
}

}  // namespace
}  // namespace exc::daemon::testing
