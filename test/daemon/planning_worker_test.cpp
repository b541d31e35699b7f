// Planning off the loop thread (exc/planning/plan_worker.hpp, task_runner.hpp): a two-cycle dig on
// the plant with the hand-off the daemon uses when paced in real time (PlanHandoff::kAsync). The
// plans (the first cycle's, and the second's, planned from where the first ended) are computed on
// the worker thread while the loop keeps cycling; the cycles that accept the dig and that end its
// first cycle take no longer than any other, though a plan takes milliseconds. The same check
// with the lock-step hand-off (kWait, where the loop thread waits for the plan) does see the plan
// in the accepting cycle: the measurement can tell. The dig itself is judged by the plant's truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <thread>
#include <vector>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

inline constexpr const char* kCommissionedFile = EXC_SOURCE_DIR "/test/daemon/data/ze205e.commissioned.yaml";

struct Rig : Harness {
  Rig()
      : Harness(42, [](const sim::SimBus& bus) {
          core::MachineConfig m = load_machine(kDefaultMachineFile, 0);
          m.arm = bus.true_arm_parameters();
          m.joint_model = core::load_machine_config(kCommissionedFile).joint_model;
          return m;
        }) {}
};

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// CPU time of the calling thread: what the loop thread itself computed, whatever else the machine
// (2 cores shared) runs meanwhile.
std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Timing {
  // Wall time of cycle() [ns]:
  std::int64_t accept_cycle_ns = 0;  // the cycle the task command was read in
  std::int64_t replan_cycle_ns = 0;  // the cycle the first dig cycle finished in (its re-plan posted)
  std::int64_t median_ns = 0;        // of every cycle
  // The loop thread's CPU time in cycle() [ns]:
  std::int64_t accept_cycle_cpu_ns = 0;
  std::int64_t replan_cycle_cpu_ns = 0;
  std::int64_t planning_cycle_cpu_max_ns = 0;  // the most of any cycle while a plan was computed
  int planning_cycles = 0;                     // cycles that ran while a plan was being computed
  int cycles_at_end = 0;
  double lowest_tip_z = 1e9;
};

// Engages, sends a 2-cycle dig (or a grade) and runs until it ends, timing every cycle() on this
// (the loop's) thread.
Timing run_task(Rig& h, PlanHandoff handoff, bool grade = false) {
  h.loop.set_plan_handoff(handoff);
  h.engage();
  h.commands.teleop({0, 0, 0}, true);
  const double z = h.sim.truth().soil_surface_z_m;
  if (grade) {
    h.commands.task(lcm::TaskKind::kGrade, {7.0, z - 0.05, 0.0, 3.0});
  } else {
    h.commands.task(lcm::TaskKind::kDig, {6.5, z, 0.3, 6.5, z, 2.0});
  }
  Timing t;
  std::vector<std::int64_t> all;
  all.reserve(8000);
  bool first = true;
  const int limit = static_cast<int>(80.0 / h.period_s());
  for (int i = 0; i < limit && (first || h.loop.task_running()); ++i) {
    const int cycle_before = h.loop.task_cycle();
    const bool planning_before = h.loop.tasks().planning();
    const std::int64_t c0 = thread_cpu_ns();
    const std::int64_t t0 = wall_ns();
    h.runner.cycle();
    const std::int64_t dt = wall_ns() - t0;
    const std::int64_t cpu = thread_cpu_ns() - c0;
    h.runner.finish_period();
    all.push_back(dt);
    if (first) {
      t.accept_cycle_ns = dt;
      t.accept_cycle_cpu_ns = cpu;
    }
    first = false;
    if (!planning_before && h.loop.tasks().planning() && cycle_before == 0 && h.loop.task_cycle() == 0 &&
        t.replan_cycle_ns == 0 && i > 0) {
      t.replan_cycle_ns = dt;
      t.replan_cycle_cpu_ns = cpu;
    }
    if (planning_before || h.loop.tasks().planning()) {
      ++t.planning_cycles;
      t.planning_cycle_cpu_max_ns = std::max(t.planning_cycle_cpu_max_ns, cpu);
    }
    t.lowest_tip_z = std::min(t.lowest_tip_z, h.sim.truth().tip_m[1]);
  }
  std::sort(all.begin(), all.end());
  t.median_ns = all[all.size() / 2];
  t.cycles_at_end = h.loop.task_cycle();
  return t;
}

TEST(PlanningWorker, PlansOffTheLoopThreadAndTheLoopsCycleTimeStaysFlat) {
  Rig h;
  const double z = h.sim.truth().soil_surface_z_m;
  const Timing t = run_task(h, PlanHandoff::kAsync);
  const PlanStats& ps = h.loop.tasks().plan_stats();
  std::printf(
      "async dig: plans %lld, planning max %.3f ms, last %.3f ms; cycles (wall / loop-thread CPU): "
      "accepting %.3f / %.3f ms, re-planning %.3f / %.3f ms, median %.3f ms; %d cycles while "
      "planning, their CPU at most %.3f ms\n",
      static_cast<long long>(ps.plans), static_cast<double>(ps.max_ns) * 1e-6,
      static_cast<double>(ps.last_ns) * 1e-6, static_cast<double>(t.accept_cycle_ns) * 1e-6,
      static_cast<double>(t.accept_cycle_cpu_ns) * 1e-6, static_cast<double>(t.replan_cycle_ns) * 1e-6,
      static_cast<double>(t.replan_cycle_cpu_ns) * 1e-6, static_cast<double>(t.median_ns) * 1e-6,
      t.planning_cycles, static_cast<double>(t.planning_cycle_cpu_max_ns) * 1e-6);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  EXPECT_EQ(t.cycles_at_end, 1) << "both dig cycles ran";
  EXPECT_LT(t.lowest_tip_z, z - 0.15) << "the bucket never cut";
  ASSERT_EQ(ps.plans, 2) << "the first cycle's plan and the second's";
  EXPECT_NE(h.loop.tasks().last_plan_thread(), std::this_thread::get_id()) << "planned on the loop thread";
  EXPECT_EQ(h.loop.tasks().last_plan_thread(), h.loop.tasks().planner_thread());
  EXPECT_GE(t.planning_cycles, 2) << "the loop cycled on while the plans were computed";
  ASSERT_GT(t.replan_cycle_ns, 0) << "no re-planning cycle seen";
  // The cycles that post a plan, and every cycle while one is computed, cost the loop thread what
  // any cycle costs; a plan costs far more. Judged on the loop thread's CPU time, which a busy
  // machine's preemption does not inflate (a plan computed inline would be in it).
  const std::int64_t plan_ns = ps.max_ns;
  ASSERT_GT(plan_ns, 4 * t.median_ns) << "a plan this cheap shows nothing";
  EXPECT_LT(t.accept_cycle_cpu_ns, plan_ns / 2);
  EXPECT_LT(t.replan_cycle_cpu_ns, plan_ns / 2);
  EXPECT_LT(t.planning_cycle_cpu_max_ns, plan_ns / 2);
}

TEST(PlanningWorker, AGradeIsPlannedOnTheWorkerToo) {
  Rig h;
  const Timing t = run_task(h, PlanHandoff::kAsync, true);
  const PlanStats& ps = h.loop.tasks().plan_stats();
  std::printf(
      "async grade: planning %.3f ms; accepting cycle (wall / loop-thread CPU) %.3f / %.3f ms, "
      "median %.3f ms, %d cycles while planning\n",
      static_cast<double>(ps.max_ns) * 1e-6, static_cast<double>(t.accept_cycle_ns) * 1e-6,
      static_cast<double>(t.accept_cycle_cpu_ns) * 1e-6, static_cast<double>(t.median_ns) * 1e-6,
      t.planning_cycles);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  ASSERT_EQ(ps.plans, 1);
  EXPECT_EQ(h.loop.tasks().last_plan_thread(), h.loop.tasks().planner_thread());
  EXPECT_NE(h.loop.tasks().last_plan_thread(), std::this_thread::get_id());
  EXPECT_LT(t.accept_cycle_cpu_ns, ps.max_ns / 2);
  EXPECT_LT(t.planning_cycle_cpu_max_ns, ps.max_ns / 2);
}

TEST(PlanningWorker, TheLockStepHandOffWaitsForThePlanInsideTheCycle) {
  // The check above can fail: with the lock-step hand-off the loop thread waits for the worker in
  // the accepting cycle, and that cycle is longer by the plan's time.
  Rig h;
  const Timing t = run_task(h, PlanHandoff::kWait);
  const PlanStats& ps = h.loop.tasks().plan_stats();
  std::printf("wait: planning max %.2f ms; accepting cycle %.3f ms, median %.3f ms\n",
              static_cast<double>(ps.max_ns) * 1e-6, static_cast<double>(t.accept_cycle_ns) * 1e-6,
              static_cast<double>(t.median_ns) * 1e-6);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  ASSERT_EQ(ps.plans, 2);
  EXPECT_EQ(t.planning_cycles, 0) << "lock-step: no cycle ever waits for a plan";
  EXPECT_NE(h.loop.tasks().last_plan_thread(), std::this_thread::get_id());
  EXPECT_GE(t.accept_cycle_ns, ps.last_ns / 2) << "the wait did not show in the accepting cycle";
}

}  // namespace
}  // namespace exc::daemon::testing
