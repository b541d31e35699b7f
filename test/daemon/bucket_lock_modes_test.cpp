// The bucket lock (Eq. 15) under Cartesian teleop and under a task (it must hold
// under joint and Cartesian teleop and under tasks), through the daemon on the simulated plant, judged by the
// plant's truth (closed_loop_test.cpp has it under joint teleop). Each test runs the same drive
// with the lock switch off as well: the bucket angle to the horizontal then moves, so the check
// is not vacuous.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

// Cartesian teleop moving the tip out and up and asking the bucket angle to turn (third axis):
// with the lock on, Eq. (15) holds the bucket's angle to the horizontal instead. Returns the worst
// |Theta_true - Theta at the start| [rad] and the tip's travel [m].
std::pair<double, double> cartesian_drive(bool lock) {
  Harness h;
  h.engage();
  h.commands.teleop({0.0, 0.6, 0.0}, true, true, lcm::TeleopMode::kCartesian, lock);  // up, off the ground
  h.run_s(1.0);
  h.commands.teleop({0.0, 0.0, 0.0}, true, true, lcm::TeleopMode::kCartesian, lock);
  h.run_s(0.5);
  const sim::Truth t0 = h.sim.truth();
  h.commands.teleop({0.5, 0.3, 0.5}, true, true, lcm::TeleopMode::kCartesian, lock);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    h.run(1);
    worst = std::max(worst, std::abs(h.sim.truth().bucket_angle_rad - t0.bucket_angle_rad));
    if (i > 20) {
      EXPECT_EQ(bool{h.sink.last_state.bucket_lock}, lock);
      EXPECT_EQ(int{h.sink.last_state.mode}, int{exc::arm_state_t::MODE_CARTESIAN_TELEOP});
    }
  }
  const sim::Truth t1 = h.sim.truth();
  EXPECT_EQ(h.loop.supervision().fault, control::Fault::kNone);
  return {worst, std::hypot(t1.tip_m[0] - t0.tip_m[0], t1.tip_m[1] - t0.tip_m[1])};
}

TEST(BucketLockModes, UnderCartesianTeleopTheLockHoldsTheBucketAngle) {
  const auto [held, travel_locked] = cartesian_drive(true);
  const auto [free, travel_free] = cartesian_drive(false);
  std::printf(
      "cartesian teleop 2 s: Theta moved %.4f rad locked (tip %.3f m), %.4f rad unlocked (tip %.3f m)\n",
      held, travel_locked, free, travel_free);
  EXPECT_GT(travel_locked, 0.3) << "the tip must move for the test to mean anything";
  EXPECT_GT(free, 0.3) << "unlocked, the operator's bucket axis turns the bucket";
  EXPECT_LT(held, 0.1);  // a few degrees, as under joint teleop (closed_loop_test.cpp)
}

// A trajectory of boom and stick (bucket joint constant: its angle to the horizontal would follow
// the boom and stick) while the operator holds the lock switch. Returns the worst |Theta_true -
// Theta at the start| [rad] and the task's end state.
std::pair<double, int> trajectory_drive(bool lock, std::string& message) {
  Harness h;
  h.engage();
  h.commands.teleop({0.0, 0.0, 0.0}, true, true, lcm::TeleopMode::kJoint, lock);
  h.run(5);
  const core::JointVector th0 = h.loop.estimate().theta;
  control::JointTrajectory t;
  t.derive_velocities = true;
  EXPECT_TRUE(t.push({0.0, th0, {}, {}}));
  EXPECT_TRUE(t.push({3.0, th0 + core::JointVector(0.25, 0.15, 0.0), {}, {}}));
  EXPECT_EQ(h.loop.start_trajectory(t), nullptr);
  const double theta0 = h.sim.truth().bucket_angle_rad;
  double worst = 0.0;
  for (int i = 0; i < 500 && h.loop.trajectory_running(); ++i) {
    h.run(1);
    worst = std::max(worst, std::abs(h.sim.truth().bucket_angle_rad - theta0));
  }
  message = h.sink.last_status.message.data();
  return {worst, int{h.sink.last_status.state}};
}

TEST(BucketLockModes, UnderATrajectoryTheLockHoldsTheBucketAngle) {
  std::string msg_locked, msg_free;
  const auto [held, state_locked] = trajectory_drive(true, msg_locked);
  const auto [free, state_free] = trajectory_drive(false, msg_free);
  std::printf("trajectory: Theta moved %.4f rad locked (%s), %.4f rad unlocked (%s)\n", held,
              msg_locked.c_str(), free, msg_free.c_str());
  EXPECT_GT(free, 0.3) << "unlocked, the bucket angle follows boom and stick";
  EXPECT_LT(held, 0.1);
  EXPECT_EQ(state_free, int{exc::task_status_t::STATE_SUCCEEDED}) << msg_free;
  // The lock takes the bucket from the trajectory, which then judges boom and stick alone and ends
  // on their goal (before, it failed on "path tolerance violated: bucket").
  EXPECT_EQ(state_locked, int{exc::task_status_t::STATE_SUCCEEDED}) << msg_locked;
}

}  // namespace
}  // namespace exc::daemon::testing
