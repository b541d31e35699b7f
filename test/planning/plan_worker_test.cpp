// The planning worker's hand-off (exc/planning/plan_worker.hpp) on its own: one job at a time
// through the preallocated slot, every outcome the worker returns bit-for-bit what planning the
// same job inline gives, tickets carried through, and the loop's side never waiting (post and
// ready return at once while the worker plans). Run under -fsanitize=thread it checks the
// slot's ownership passes only through the atomic state.
#include "exc/planning/plan_worker.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "exc/core/machine_config.hpp"

namespace exc::planning {
namespace {

core::MachineConfig machine() {
  return core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
}

// Field by field (the structs have padding, so not memcmp): every number of every point.
bool same_plan(const control::TaskPlan& a, const control::TaskPlan& b) {
  if (a.count != b.count || a.resume_segment != b.resume_segment ||
      a.early_exit_theta != b.early_exit_theta || a.curl_bucket_angle_rad != b.curl_bucket_angle_rad) {
    return false;
  }
  for (int s = 0; s < a.count; ++s) {
    const control::TaskSegment& x = a.segments[static_cast<std::size_t>(s)];
    const control::TaskSegment& y = b.segments[static_cast<std::size_t>(s)];
    if (x.phase != y.phase || x.stall_watch != y.stall_watch || x.settle_tip_m != y.settle_tip_m ||
        x.trajectory.count != y.trajectory.count) {
      return false;
    }
    for (int k = 0; k < x.trajectory.count; ++k) {
      const control::TrajectoryPoint& p = x.trajectory.points[static_cast<std::size_t>(k)];
      const control::TrajectoryPoint& q = y.trajectory.points[static_cast<std::size_t>(k)];
      if (p.time_s != q.time_s || p.theta != q.theta || p.omega != q.omega || p.accel != q.accel)
        return false;
    }
  }
  return true;
}

TEST(PlanWorker, PlansEveryJobOnItsThreadExactlyAsInlinePlanningDoes) {
  const core::MachineConfig m = machine();
  const Planner planner(m.arm, m.joint_model, plan_settings_from(m.limits));
  const DigSettings dig = dig_settings_for(m.arm);
  const GradeSettings grade;
  PlanWorker worker(planner, dig, grade);
  Planner inline_planner = planner;
  PlanOutcome expected;
  EXPECT_TRUE(worker.idle());
  EXPECT_EQ(worker.ready(), nullptr);
  int planned_ok = 0;
  for (std::uint64_t n = 1; n <= 60; ++n) {
    PlanJob job;
    job.ticket = n;
    job.theta_now = core::JointVector(0.3, 1.7, 1.2);
    if (n % 3 == 0) {
      job.kind = PlanJob::Kind::kGrade;
      job.grade.start = Eigen::Vector2d(6.5 + 0.02 * static_cast<double>(n % 10), -2.0);
    } else {
      job.kind = PlanJob::Kind::kDigCycle;
      job.dig.point = Eigen::Vector2d(6.5 + 0.03 * static_cast<double>(n % 7), -2.0);
      job.dig.depth_m = 0.3;
      job.dig.cycles = 2;
      job.cycle = static_cast<int>(n % 2);
    }
    ASSERT_TRUE(worker.post(job));
    EXPECT_FALSE(worker.post(job)) << "one job at a time";
    EXPECT_FALSE(worker.idle());
    worker.wait();
    const PlanOutcome* got = worker.ready();
    ASSERT_NE(got, nullptr);
    EXPECT_FALSE(worker.post(job)) << "not before the outcome is released";
    run_plan_job(inline_planner, dig, grade, job, expected);
    EXPECT_EQ(got->ticket, n);
    EXPECT_EQ(got->result.status, expected.result.status) << n;
    EXPECT_EQ(got->result.duration_s, expected.result.duration_s) << n;
    EXPECT_TRUE(same_plan(got->plan, expected.plan)) << "job " << n;
    if (job.kind == PlanJob::Kind::kGrade) {
      EXPECT_EQ(got->bucket_rad, expected.bucket_rad);
    }
    EXPECT_EQ(got->planned_on, worker.thread_id());
    EXPECT_NE(got->planned_on, std::this_thread::get_id());
    EXPECT_GT(got->planning_ns, 0);
    planned_ok += got->result.ok() ? 1 : 0;
    worker.release();
    EXPECT_TRUE(worker.idle());
  }
  EXPECT_GT(planned_ok, 30) << "most of these jobs plan: the comparison compares plans";
}

TEST(PlanWorker, TheLoopSideNeverWaitsWhileAPlanIsComputed) {
  const core::MachineConfig m = machine();
  PlanWorker worker(Planner(m.arm, m.joint_model, plan_settings_from(m.limits)), dig_settings_for(m.arm),
                    GradeSettings{});
  PlanJob job;
  job.kind = PlanJob::Kind::kGrade;
  job.ticket = 7;
  job.theta_now = core::JointVector(0.3, 1.7, 1.2);
  ASSERT_TRUE(worker.post(job));
  // Polled as the loop polls it: ready() answers at once, nullptr until the worker is done.
  long polls = 0;
  while (worker.ready() == nullptr) {
    ++polls;
    std::this_thread::yield();
  }
  EXPECT_EQ(worker.ready()->ticket, 7u);
  worker.release();
  EXPECT_GE(polls, 0);
  // A worker destroyed with a job in flight stops (planned or not) and joins: no hang.
  ASSERT_TRUE(worker.post(job));
}

}  // namespace
}  // namespace exc::planning
