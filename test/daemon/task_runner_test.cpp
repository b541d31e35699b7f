// The daemon's task state machine on its own (src/daemon/task_runner.hpp), without the plant: its
// rules — one task at a time, a refusal that never overwrites the running task's status, a
// cancel that decelerates (or ends a sweep at once), a supervisor stop that ends the task with its
// reason — and the mapping of its states to task_status_t (loop_mapping.hpp). The same rules on
// the plant through CAN frames and signed LCM are task_test, trajectory_wire_test,
// calibration_sweep_test and pause_resume_wire_test.
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <string>
#include <thread>

#include "exc/core/machine_config.hpp"
#include "loop_mapping.hpp"
#include "task_runner.hpp"

namespace exc::daemon {
namespace {

core::MachineConfig machine() {
  return core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
}

struct Rig {
  core::MachineConfig m = machine();
  control::ModeManager modes{m.joint_model, m.arm, mode_manager_settings(m)};
  std::int64_t accepted = 0;
  std::int64_t rejected = 0;
  TaskRunner tasks{m, modes, accepted, rejected};
  core::EstimatedState est;
  std::array<double, 3> duty{};

  Rig() {
    est.valid = true;
    est.theta = core::JointVector(0.3, 1.7, 1.2);
  }
  [[nodiscard]] std::string message() const { return tasks.status().message.data(); }
};

control::JointTrajectory short_move(const core::JointVector& from) {
  control::JointTrajectory t;
  t.derive_velocities = true;
  control::TrajectoryPoint a;
  a.time_s = 0.0;
  a.theta = from;
  control::TrajectoryPoint b = a;
  b.time_s = 2.0;
  b.theta.x() += 0.05;
  EXPECT_TRUE(t.push(a));
  EXPECT_TRUE(t.push(b));
  return t;
}

TEST(TaskRunner, StartsIdleAndTurnsAnEnableIntoThisCyclesEventOnly) {
  Rig r;
  EXPECT_EQ(r.tasks.status().state, TaskState::kIdle);
  EXPECT_EQ(r.message(), "idle");
  EXPECT_TRUE(r.tasks.dirty()) << "the first cycle publishes the idle status";
  r.tasks.request_enable(7);
  EXPECT_TRUE(r.tasks.input().enable);
  EXPECT_EQ(r.tasks.status().state, TaskState::kAccepted);
  EXPECT_EQ(r.tasks.status().seq, 7);
  control::SupervisorOutput sup;
  sup.enable_refused = true;
  sup.enable_blocker = control::Fault::kOperatorOverride;
  r.tasks.note_enable(sup);
  EXPECT_EQ(r.tasks.status().state, TaskState::kRejected);
  EXPECT_EQ(r.message(), control::to_string(control::Fault::kOperatorOverride));
  r.tasks.begin_cycle();
  EXPECT_FALSE(r.tasks.input().enable) << "an enable is an event of one cycle, not a level";
  EXPECT_EQ(r.accepted, 1);
}

TEST(TaskRunner, ASecondTaskIsRefusedWithoutOverwritingTheRunningOnesStatus) {
  Rig r;
  ASSERT_EQ(r.tasks.start_trajectory(short_move(r.est.theta), nullptr, 1), nullptr);
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kTrajectory);
  r.tasks.clear_dirty();
  planning::DigRequest dig;
  dig.point = Eigen::Vector2d(7.0, -2.0);
  dig.depth_m = 0.3;
  EXPECT_STREQ(r.tasks.start_dig(dig, r.est, 2), "rejected: a task is already running");
  // The running trajectory's status stands; the refusal goes out once, on its own.
  EXPECT_EQ(r.tasks.status().seq, 1);
  EXPECT_EQ(r.tasks.status().type, CommandKind::kTrajectory);
  EXPECT_EQ(r.tasks.status().state, TaskState::kAccepted);
  TaskStatus refused;
  ASSERT_TRUE(r.tasks.take_rejection(refused));
  EXPECT_EQ(refused.seq, 2);
  EXPECT_EQ(refused.type, CommandKind::kDig);
  EXPECT_EQ(refused.state, TaskState::kRejected);
  EXPECT_FALSE(r.tasks.take_rejection(refused)) << "published once";
  EXPECT_TRUE(r.tasks.dirty()) << "the running task's status follows";
  EXPECT_EQ(r.accepted, 2);
  EXPECT_EQ(r.rejected, 1);
  EXPECT_STREQ(r.tasks.start_trajectory(short_move(r.est.theta), nullptr, 3),
               "rejected: a trajectory is already running");
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kTrajectory) << "the first one still runs";
}

TEST(TaskRunner, ACancelDeceleratesATrajectoryAndEndsItCancelledAtRest) {
  Rig r;
  ASSERT_EQ(r.tasks.start_trajectory(short_move(r.est.theta), nullptr, 1), nullptr);
  control::SupervisorOutput sup;
  sup.motion_allowed = true;
  sup.engaged = true;
  control::ModeManagerOutput out;
  out.active = control::ControllerKind::kTrajectory;
  out.status = control::ControllerStatus::kOk;
  out.reason = "tracking";
  r.tasks.after_control(sup, out, r.est, r.duty);
  EXPECT_EQ(r.tasks.status().state, TaskState::kRunning);
  r.tasks.cancel(2);
  EXPECT_TRUE(r.tasks.cancel_requested());
  EXPECT_EQ(r.tasks.status().state, TaskState::kRunning);
  EXPECT_EQ(r.message(), "cancelling: decelerating");
  EXPECT_TRUE(r.tasks.trajectory_running()) << "it decelerates on its path first";
  out.status = control::ControllerStatus::kFinished;
  out.reason = "cancelled: at rest";
  r.tasks.after_control(sup, out, r.est, r.duty);
  EXPECT_EQ(r.tasks.status().state, TaskState::kCancelled);
  EXPECT_FALSE(r.tasks.trajectory_running());
  EXPECT_FALSE(r.tasks.cancel_requested());
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kNeutral);
}

TEST(TaskRunner, ASupervisorStopEndsTheTaskFailedWithItsReason) {
  Rig r;
  ASSERT_EQ(r.tasks.start_trajectory(short_move(r.est.theta), nullptr, 1), nullptr);
  control::SupervisorOutput sup;
  sup.abort_task = true;
  sup.inhibit = control::Fault::kOperatorOverride;
  control::ModeManagerOutput out;
  r.tasks.after_control(sup, out, r.est, r.duty);
  EXPECT_EQ(r.tasks.status().state, TaskState::kFailed);
  EXPECT_EQ(r.message(), control::to_string(control::Fault::kOperatorOverride));
  EXPECT_FALSE(r.tasks.automation_running());
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kNeutral);
}

TEST(TaskRunner, ASweepIsCancelledAtOnceAndNothingRunningIsAnswered) {
  Rig r;
  r.tasks.cancel(1);
  EXPECT_EQ(r.tasks.status().state, TaskState::kCancelled);
  EXPECT_EQ(r.message(), "cancelled: no task running");
  r.tasks.pause(true, 2);
  EXPECT_EQ(r.tasks.status().state, TaskState::kRejected);
  EXPECT_EQ(r.message(), "rejected: pause: no dig or grade running");
  control::CalibrationSweep s;
  s.joint = 0;
  s.duty = 0.5;
  s.theta_stop_rad = r.est.theta.x() + 0.3;
  ASSERT_EQ(r.tasks.start_sweep(s, r.est, 3), nullptr) << r.message();
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kCalibrationSweep);
  r.tasks.cancel(4);
  EXPECT_EQ(r.tasks.status().state, TaskState::kCancelled) << "a constant-duty run has no path to slow on";
  EXPECT_FALSE(r.tasks.sweep_running());
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kNeutral);
}

TEST(TaskRunner, ADigNeedsAValidEstimateAndATeleopStickTakesOver) {
  Rig r;
  planning::DigRequest dig;
  dig.point = Eigen::Vector2d(7.0, -2.0);
  dig.depth_m = 0.3;
  core::EstimatedState unknown;
  EXPECT_STREQ(r.tasks.start_dig(dig, unknown, 1), "rejected: no valid estimate");
  EXPECT_FALSE(r.tasks.task_running());
  r.tasks.preempt_by_teleop(true, false);  // nothing running: nothing to end
  EXPECT_EQ(r.tasks.status().state, TaskState::kRejected);
}

planning::DigRequest reachable_dig() {
  planning::DigRequest dig;
  dig.point = Eigen::Vector2d(7.0, -2.0);
  dig.depth_m = 0.3;
  return dig;
}

// Cycles (begin_cycle) until the worker's plan has been taken over, at most 5 s.
bool wait_for_plan(Rig& r) {
  for (int i = 0; i < 5000 && r.tasks.planning(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    r.tasks.begin_cycle();
  }
  return !r.tasks.planning();
}

TEST(TaskRunner, TheLockStepHandOffPlansOnTheWorkerWithinTheStartingCall) {
  Rig r;
  ASSERT_EQ(r.tasks.plan_handoff(), PlanHandoff::kWait) << "the default keeps lock-step runs deterministic";
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 1), nullptr) << r.message();
  EXPECT_FALSE(r.tasks.planning());
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kDig);
  EXPECT_EQ(r.tasks.status().state, TaskState::kAccepted);
  EXPECT_EQ(r.message().rfind("dig accepted: planned in ", 0), 0u) << r.message();
  EXPECT_GT(r.tasks.status().planning_time_s, 0.0);
  EXPECT_EQ(r.tasks.plan_stats().plans, 1);
  EXPECT_EQ(r.tasks.last_plan_thread(), r.tasks.planner_thread());
  EXPECT_NE(r.tasks.last_plan_thread(), std::this_thread::get_id());
}

TEST(TaskRunner, AnAsyncPlanIsPublishedAsPlanningAndRequestsNoModeUntilItArrives) {
  Rig r;
  r.tasks.set_plan_handoff(PlanHandoff::kAsync);
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 1), nullptr) << r.message();
  EXPECT_TRUE(r.tasks.task_running());
  EXPECT_EQ(r.tasks.status().state, TaskState::kAccepted);
  EXPECT_EQ(r.message(), "dig: planning");
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kNeutral) << "no mode before the plan";
  // A second start while it plans is refused like any other while a task runs.
  EXPECT_STREQ(r.tasks.start_grade(planning::GradeRequest{}, r.est, 2),
               "rejected: a task is already running");
  r.tasks.clear_dirty();
  ASSERT_TRUE(wait_for_plan(r));
  EXPECT_TRUE(r.tasks.dirty()) << "the plan's arrival is published";
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kDig);
  EXPECT_EQ(r.tasks.status().seq, 1);
  EXPECT_EQ(r.message().rfind("dig accepted: planned in ", 0), 0u) << r.message();
  EXPECT_EQ(r.tasks.plan_stats().plans, 1);
  EXPECT_EQ(r.tasks.plan_stats().max_ns, r.tasks.plan_stats().last_ns);
  EXPECT_NE(r.tasks.last_plan_thread(), std::this_thread::get_id());
}

TEST(TaskRunner, ACancelWhilePlanningEndsAtRestAndTheLatePlanIsDropped) {
  Rig r;
  r.tasks.set_plan_handoff(PlanHandoff::kAsync);
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 1), nullptr) << r.message();
  r.tasks.cancel(2);
  EXPECT_EQ(r.tasks.status().state, TaskState::kCancelled);
  EXPECT_EQ(r.message(), "cancelled: at rest, while planning");
  EXPECT_FALSE(r.tasks.automation_running());
  // The cancelled task's plan comes in later and is dropped; a new task plans afresh.
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    r.tasks.begin_cycle();
  }
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kNeutral);
  EXPECT_EQ(r.tasks.status().state, TaskState::kCancelled);
  EXPECT_EQ(r.tasks.plan_stats().plans, 0) << "the stale plan was taken over";
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 3), nullptr) << r.message();
  r.tasks.cancel(4);
  // Started again while the first cancelled job may still be in flight: it waits for the worker.
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 5), nullptr) << r.message();
  ASSERT_TRUE(wait_for_plan(r));
  EXPECT_EQ(r.tasks.status().seq, 5);
  EXPECT_EQ(r.tasks.input().automation_mode, control::Mode::kDig);
  EXPECT_EQ(r.tasks.plan_stats().plans, 1);
}

// The task is one goal (exc/control/goal.hpp): its state follows the task's life step by step and
// ends in exactly one outcome with the reason the status publishes; no step is ever refused.
// A dig or grade on a machine the supervisor has not engaged (never enabled, or just disabled) is
// refused in the cycle that asks, with the supervisor's reason: not accepted as "planning" first,
// which a client would read as an accepted task.
TEST(TaskRunner, ADigOnAMachineNotEngagedIsRefusedAtOnceNotAfterItsPlan) {
  Rig r;
  r.tasks.set_plan_handoff(PlanHandoff::kAsync);
  control::SupervisorOutput sup;
  sup.engaged = false;
  sup.inhibit = control::Fault::kNotEnabled;
  control::ModeManagerOutput out;
  r.tasks.after_control(sup, out, r.est, r.duty);
  const char* why = r.tasks.start_dig(reachable_dig(), r.est, 1);
  ASSERT_NE(why, nullptr);
  EXPECT_EQ(r.tasks.status().state, TaskState::kRejected);
  EXPECT_NE(std::string(why).find("enable"), std::string::npos) << why;
  EXPECT_EQ(r.tasks.goal().state(), control::GoalState::kNone) << "no goal was started";
  // Engaged: the same dig is taken, planning on the worker.
  sup.engaged = true;
  sup.motion_allowed = true;
  sup.inhibit = control::Fault::kNone;
  r.tasks.after_control(sup, out, r.est, r.duty);
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 2), nullptr) << r.message();
  EXPECT_EQ(r.tasks.goal().state(), control::GoalState::kPlanning);
}

TEST(TaskRunner, EachTaskIsAGoalThatEndsInExactlyOneOutcome) {
  Rig r;
  using control::GoalState;
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kNone);
  ASSERT_EQ(r.tasks.start_trajectory(short_move(r.est.theta), nullptr, 1), nullptr);
  EXPECT_EQ(r.tasks.goal().kind(), control::GoalKind::kTrajectory);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kAccepted);
  control::SupervisorOutput sup;
  sup.motion_allowed = true;
  sup.engaged = true;
  control::ModeManagerOutput out;
  out.active = control::ControllerKind::kTrajectory;
  out.status = control::ControllerStatus::kOk;
  out.reason = "tracking";
  r.tasks.after_control(sup, out, r.est, r.duty);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kExecuting);
  r.tasks.cancel(2);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kCancelling);
  out.status = control::ControllerStatus::kFinished;
  out.reason = "cancelled: at rest";
  r.tasks.after_control(sup, out, r.est, r.duty);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kCancelled);
  EXPECT_STREQ(r.tasks.goal().reason(), "cancelled: at rest");
  r.tasks.after_control(sup, out, r.est, r.duty);  // nothing live: nothing judged again
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kCancelled);

  // A dig: planned (lock-step: within the start), accepted, then a supervisor stop aborts it.
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 3), nullptr) << r.message();
  EXPECT_EQ(r.tasks.goal().kind(), control::GoalKind::kDig);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kAccepted);
  sup.abort_task = true;
  sup.inhibit = control::Fault::kDeadmanReleased;
  r.tasks.after_control(sup, out, r.est, r.duty);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kAborted);
  EXPECT_EQ(r.tasks.status().state, TaskState::kFailed) << "aborted is FAILED on the wire";

  // Async: planning first; the operator's stick while planning cancels it.
  r.tasks.set_plan_handoff(PlanHandoff::kAsync);
  ASSERT_EQ(r.tasks.start_dig(reachable_dig(), r.est, 4), nullptr) << r.message();
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kPlanning);
  r.tasks.preempt_by_teleop(true, false);
  EXPECT_EQ(r.tasks.goal().state(), GoalState::kCancelled);
  EXPECT_EQ(r.tasks.goal().refused(), 0u) << "a step the goal table refuses";
}

TEST(TaskRunner, EveryStateAndKindHasItsOwnWireValue) {
  std::set<int> states;
  for (TaskState s : {TaskState::kIdle, TaskState::kAccepted, TaskState::kRunning, TaskState::kSucceeded,
                      TaskState::kFailed, TaskState::kCancelled, TaskState::kRejected}) {
    states.insert(to_wire(s));
  }
  EXPECT_EQ(states.size(), 7u);
  EXPECT_EQ(to_wire(TaskState::kIdle), +exc::task_status_t::STATE_IDLE);
  EXPECT_EQ(to_wire(TaskState::kRejected), +exc::task_status_t::STATE_REJECTED);
  for (lcm::TaskKind k : {lcm::TaskKind::kEnable, lcm::TaskKind::kDisable, lcm::TaskKind::kCancel,
                          lcm::TaskKind::kDig, lcm::TaskKind::kGrade, lcm::TaskKind::kTrajectory,
                          lcm::TaskKind::kCalibrationSweep, lcm::TaskKind::kPause, lcm::TaskKind::kResume}) {
    EXPECT_EQ(to_wire(to_task_type(k)), static_cast<std::int8_t>(k)) << lcm::to_string(k);
  }
  EXPECT_EQ(to_wire(CommandKind::kNone), 0);
}

TEST(TaskRunner, WireParametersAreDecodedOrRefusedWithTheReason) {
  const core::MachineConfig m = machine();
  lcm::TaskCommand t;
  t.kind = lcm::TaskKind::kDig;
  t.num_params = 6;
  t.params[0] = 7.0;
  t.params[1] = -2.0;
  t.params[2] = 0.3;
  t.params[3] = 4.0;
  t.params[4] = 1.0;
  t.params[5] = 2.5;
  planning::DigRequest r;
  EXPECT_STREQ(to_dig_request(t, r), "rejected: dig cycles must be a whole number 1..10");
  t.params[5] = 2.0;
  ASSERT_EQ(to_dig_request(t, r), nullptr);
  EXPECT_EQ(r.cycles, 2);
  EXPECT_TRUE(r.has_dump);
  // A trajectory waypoint whose tip (by the machine file's arm) leaves the workspace box: a box
  // with its ceiling below the floor of the world holds no waypoint at all.
  lcm::TaskCommand w;
  w.kind = lcm::TaskKind::kTrajectory;
  w.num_params = 4;
  w.params[0] = 0.0;
  core::MachineConfig low = m;
  low.limits.workspace.z_max_m = -100.0;
  control::JointTrajectory out;
  w.params[1] = 0.3;
  w.params[2] = 1.7;
  w.params[3] = 1.2;
  EXPECT_STREQ(to_trajectory(w, low, out), "rejected: a waypoint's bucket tip is outside the workspace");
  ASSERT_EQ(to_trajectory(w, m, out), nullptr);
  EXPECT_EQ(out.count, 1);
  EXPECT_TRUE(out.derive_velocities);
}

}  // namespace
}  // namespace exc::daemon
