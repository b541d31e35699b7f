// Proves the loop allocates nothing: malloc, calloc, realloc and operator new are counted while
// the guard is armed, around thousands of control cycles on the simulated excavator (teleop,
// faults, re-enable). The guard covers each whole lock-step step (the runner, the loop and the
// simulated bus's advance, which steps the plant): stricter than the daemon alone, so a count
// above zero may also be the plant's, and the test then says so by failing.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "harness.hpp"

#include "../support/malloc_counter.hpp"

namespace exc::daemon::testing {
namespace {

struct Guard {
  Guard() { g_armed = true; }
  ~Guard() { g_armed = false; }
};

TEST(NoAllocation, TheGuardSeesAnAllocation) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  long before = g_allocations;
  {
    Guard g;
    void* p = std::malloc(16);  // NOLINT: this is the allocation the guard must see
    std::free(p);
  }
  EXPECT_EQ(g_allocations - before, 1);
}

TEST(NoAllocation, ThousandsOfCyclesAllocateNothing) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  Harness h;
  control::JointTrajectory trajectory;  // built outside the guard (a plain value, 10 kB)
  auto cycles = [&h](int n) {
    for (int i = 0; i < n; ++i) {
      Guard g;  // the whole lock-step step: the runner, the loop and the simulated bus's advance
      h.runner.step();
    }
  };
  cycles(100);  // start-up (the sensors' first frames, the estimate filling): run, not counted
  const long before = g_allocations;
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  cycles(20);
  // A trajectory to its end, from the start-up pose.
  control::TrajectoryPoint p;
  p.theta = h.loop.estimate().theta;
  trajectory.push(p);
  p.time_s = 1.5;
  for (int j = 0; j < 3; ++j) {  // 0.1 rad towards the middle of the soft limits
    const double mid = 0.5 * (h.machine.limits.joints.lower(j) + h.machine.limits.joints.upper(j));
    p.theta[j] += p.theta[j] < mid ? 0.1 : -0.1;
  }
  trajectory.push(p);
  const char* refused = nullptr;
  {
    Guard g;
    refused = h.loop.start_trajectory(trajectory);
  }
  EXPECT_EQ(refused, nullptr) << refused;
  cycles(300);
  EXPECT_FALSE(h.loop.trajectory_running());
  h.commands.teleop({0.5, -0.3, 0.4}, true);
  cycles(1000);
  // Every controller: joint teleop with the bucket lock, Cartesian teleop with and without it,
  // joint velocity demands (FF-PID stage), a trajectory to its end.
  h.commands.teleop({-0.4, 0.0, 0.0}, true, true, lcm::TeleopMode::kJoint, true);
  cycles(200);
  h.commands.teleop({0.3, -0.2, 0.0}, true, true, lcm::TeleopMode::kCartesian);
  cycles(200);
  h.commands.teleop({-0.3, 0.2, 0.0}, true, true, lcm::TeleopMode::kCartesian, true);
  cycles(200);
  h.commands.teleop({0.0, 0.0, 0.0}, true);
  h.loop.command_joint_velocity(Eigen::Vector3d(0.1, -0.3, 0.2));
  cycles(200);
  h.loop.clear_joint_velocity();
  // Calibration sweeps (the wire task): one to theta_stop, one refused, one cancelled, and one
  // that the fault below ends.
  h.commands.teleop({0.0, 0.0, 0.0}, true);
  auto sweep_towards_middle = [&h](int j, double distance) {
    const double th = h.loop.estimate().theta[j];
    const double mid = 0.5 * (h.machine.limits.joints.lower(j) + h.machine.limits.joints.upper(j));
    const double sign = th < mid ? 1.0 : -1.0;
    h.commands.task(lcm::TaskKind::kCalibrationSweep,
                    {static_cast<double>(j), 0.5 * sign, th + sign * distance});
  };
  sweep_towards_middle(2, 0.2);
  cycles(150);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  h.commands.task(lcm::TaskKind::kCalibrationSweep, {0.0, 1.0, 50.0});
  cycles(5);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_REJECTED});
  sweep_towards_middle(1, 0.3);
  cycles(40);
  h.commands.task(lcm::TaskKind::kCancel);
  cycles(5);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_CANCELLED});
  sweep_towards_middle(0, 0.3);
  cycles(30);
  EXPECT_TRUE(h.loop.sweep_running());
  h.sim.set_sensor_fault(1, sim::SensorFault::kStopped);  // a fault path
  cycles(50);
  h.sim.set_sensor_fault(1, sim::SensorFault::kNone);
  h.commands.task(lcm::TaskKind::kDig);  // a refused task path
  h.commands.task(lcm::TaskKind::kEnable);
  cycles(500);
  // A trajectory from the wire (KIND_TRAJECTORY: waypoints, velocities derived, checked from the
  // pose), then a cancel; and a refused one (too fast to reach).
  h.commands.task(lcm::TaskKind::kEnable);  // the sensor fault above is latched until an enable
  cycles(20);
  const core::JointVector th = h.loop.estimate().theta;
  core::JointVector towards_mid;  // +-1 per joint: the way to the middle of the soft limits
  for (int j = 0; j < 3; ++j) {
    const double mid = 0.5 * (h.machine.limits.joints.lower(j) + h.machine.limits.joints.upper(j));
    towards_mid[j] = th[j] < mid ? 1.0 : -1.0;
  }
  const core::JointVector a = th + 0.05 * towards_mid, b = th + 0.1 * towards_mid;
  h.commands.task(lcm::TaskKind::kTrajectory, {1.0, a[0], a[1], a[2], 2.0, b[0], b[1], b[2]});
  cycles(100);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_RUNNING})
      << h.sink.last_status.message.data();
  h.commands.task(lcm::TaskKind::kPause);  // refused (a trajectory is only cancelled), published at once
  cycles(2);
  h.commands.task(lcm::TaskKind::kCancel);
  cycles(100);
  h.commands.task(lcm::TaskKind::kTrajectory, {0.1, th[0] + 0.3 * towards_mid[0], th[1], th[2]});
  cycles(10);
  // The sensor-group trigger (LoopRunner): the poll between cycles.
  h.runner.set_trigger(Trigger::kSensorGroup);
  h.commands.teleop({0.3, 0.0, 0.0}, true);
  cycles(200);
  h.runner.set_trigger(Trigger::kTimer);
  // Dig and grade: planned in the loop on arrival (exc_planning), played by the task controller,
  // paused, resumed, cancelled; the next dig cycle is planned in the loop too.
  h.commands.teleop({0.0, 0.0, 0.0}, true);
  h.commands.task(lcm::TaskKind::kEnable);  // the sensor fault above latched: enable again
  cycles(20);
  h.commands.task(lcm::TaskKind::kDig, {6.5, -2.0, 0.3, 7.1, -2.0, 2});
  cycles(300);
  const bool dig_ran = h.loop.task_running();
  if (!dig_ran) std::printf("dig: %s\n", h.sink.last_status.message.data());
  h.commands.task(lcm::TaskKind::kPause);  // KIND_PAUSE / KIND_RESUME as from the wire
  cycles(100);
  h.commands.task(lcm::TaskKind::kResume);
  cycles(2500);
  h.commands.task(lcm::TaskKind::kCancel);
  cycles(300);
  h.commands.task(lcm::TaskKind::kGrade, {7.0, -1.9, 0.0, 2.5});
  cycles(300);
  const bool grade_ran = h.loop.task_running();
  cycles(1200);
  h.commands.task(lcm::TaskKind::kDig, {30.0, -2.0, 0.3});  // refused by the planner: unreachable
  cycles(10);
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_TRUE(dig_ran) << "the dig was not accepted: nothing was measured";
  EXPECT_TRUE(grade_ran) << "the grade was not accepted: nothing was measured";
  EXPECT_GT(h.loop.counts().cycles_moving, 1500);
  // The refused sweep, the parameterless dig, the too fast trajectory, the pause during a
  // trajectory and the unreachable dig.
  EXPECT_EQ(h.loop.counts().tasks_rejected, 5);
}

// The sensors' angular-rate frames (ARI): fed from boom, stick and bucket (the machine file says
// so), counted as unexpected from the cab (it says not), a rate stream lost with its sensor (the
// stale path) and back.
TEST(NoAllocation, CyclesWithRateFramesAllocateNothing) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  sim::PlantConfig plant = sim::load_plant(sim::default_plant_path());
  plant.inclinometer.rate_frame = true;
  Harness h(std::move(plant), 42, [](const sim::SimBus&) {
    core::MachineConfig m = load_machine(kDefaultMachineFile, 0);
    for (std::size_t s = 0; s < 3; ++s) m.sensors.sensor[s].rate_frame = true;
    return m;
  });
  auto cycles = [&h](int n) {
    for (int i = 0; i < n; ++i) {
      Guard g;
      h.runner.step();
    }
  };
  cycles(50);
  const long before = g_allocations;
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  cycles(20);
  h.commands.teleop({0.5, -0.3, 0.4}, true);
  cycles(500);
  h.sim.set_sensor_fault(2, sim::SensorFault::kStopped);  // its angles and its rates stop
  cycles(30);
  h.sim.set_sensor_fault(2, sim::SensorFault::kNone);
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  cycles(20);
  h.commands.teleop({-0.4, 0.3, -0.4}, true);
  cycles(300);
  EXPECT_EQ(g_allocations - before, 0);
  const SensorFrontendCounts& c = h.loop.sensors().counts();
  for (std::size_t s = 0; s < 3; ++s) EXPECT_GT(c.rate_frames[s], 500u) << "sensor " << s;
  EXPECT_GT(c.rate_unexpected[3], 500u);
  EXPECT_GT(h.loop.counts().faults, 0);  // the stopped sensor latched its fault
}

}  // namespace
}  // namespace exc::daemon::testing
