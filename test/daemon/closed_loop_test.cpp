// The daemon's loop on the simulated excavator, driven through CAN frames as on the machine:
// joint teleop moves the arm, and every safety rule of docs/SAFETY.md takes the valves to neutral
// within one cycle, publishes a reason, and needs an explicit enable afterwards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "exc/control/modes.hpp"
#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

using control::Fault;
using control::Mode;

TEST(StartUp, ComesUpNeutralAndStaysStillWithoutEnable) {
  Harness h;
  const sim::Truth before = h.sim.truth();
  h.commands.teleop({1.0, 1.0, 1.0}, true);  // sticks fully deflected, but no enable
  h.run_s(2.0);
  EXPECT_TRUE(h.neutral());
  EXPECT_FALSE(h.sink.last_state.enabled);
  EXPECT_EQ(h.sink.last_state.fault_code, static_cast<int>(Fault::kNotEnabled));
  const sim::Truth after = h.sim.truth();
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(after.theta_rad[j], before.theta_rad[j], 0.01) << "joint " << j;
  EXPECT_EQ(after.duty[0], 0.0);
  EXPECT_GT(h.loop.counts().frames_rx, 700);
  EXPECT_TRUE(h.loop.estimate().valid);
}

TEST(JointTeleop, EachAxisMovesItsJointTheWayOfTheConvention) {
  for (int joint = 0; joint < 3; ++joint) {
    Harness h;
    h.engage();
    const double theta0 = h.sim.truth().theta_rad[joint];
    std::array<double, 3> axes{0, 0, 0};
    axes[joint] = 0.6;
    h.commands.teleop(axes, true);
    h.run_s(1.0);
    EXPECT_EQ(h.loop.supervision().mode, Mode::kJointTeleop)
        << control::to_string(h.loop.supervision().inhibit);
    EXPECT_GT(h.sink.last_state.duty[joint], 0.2) << "joint " << joint;
    EXPECT_GT(h.sim.truth().theta_rad[joint] - theta0, 0.05) << "joint " << joint;
    // The other valves stay shut.
    for (int k = 0; k < 3; ++k) {
      if (k != joint) {
        EXPECT_EQ(h.sink.last_state.duty[k], 0.0);
      }
    }
    // Sticks released: duty zero at once, the arm stops.
    h.commands.teleop({0, 0, 0}, true);
    h.run(1);
    EXPECT_TRUE(h.neutral());
  }
}

TEST(JointTeleop, EstimateFollowsTheTruthWhileMoving) {
  Harness h;
  h.engage();
  h.commands.teleop({0.5, -0.4, 0.3}, true);
  double worst_theta = 0.0;
  for (int i = 0; i < 150; ++i) {
    h.run(1);
    if (i < 20) continue;  // let the estimator window fill
    const sim::Truth t = h.sim.truth();
    // Eq. (1) with the nominal machine file: off by the uncalibrated sensor offsets, but not more.
    for (int j = 0; j < 3; ++j)
      worst_theta = std::max(worst_theta, std::abs(h.loop.estimate().theta[j] - t.theta_rad[j]));
  }
  EXPECT_LT(worst_theta, 0.15);
  EXPECT_GT(h.loop.counts().cycles_moving, 100);
}

// --- the safety rules, one by one -----------------------------------------------------------

struct FaultCase {
  const char* name;
  void (*inject)(Harness&);
  void (*clear)(Harness&);
  Fault expected;
  /// The rule's own detection time for this fault [s], from the machine file and the plant's
  /// timing: how long after the cause the loop can know of it (docs/SAFETY.md).
  double (*detect_s)(const Harness&);
};

// The rules' detection times. A sensor fault is seen in the first frame after it (one sensor
// period, the frame already in flight counted), a stale sensor after safety.sensor_stale_periods
// periods without a frame after the last one that arrived, a frozen one after frozen_time_s; the
// PLC's e-stop and cab-lever flags in its next status frame; bus-off after two refused command
// frames (one per cycle); the PLC command-deadline rule in the cycle that finds its last frame too old.
double sensor_period_s(const Harness& h) {
  return h.machine.sensors.sensor[0].period_s;
}
double next_frame_s(const Harness& h) {
  return 2.0 * sensor_period_s(h);
}
double stale_s(const Harness& h) {
  return (h.machine.safety.sensor_stale_periods + 1.0) * sensor_period_s(h);
}
double frozen_s(const Harness& h) {
  return h.machine.safety.frozen_time_s + sensor_period_s(h);
}
double plc_status_s(const Harness& h) {
  return 1e-3 * h.sim.plant().config().plc_status_period_ms;
}
double bus_off_s(const Harness& h) {
  return 2.0 * h.period_s();
}
double at_once_s(const Harness&) {
  return 0.0;
}

class SafetyRule : public ::testing::TestWithParam<FaultCase> {};

TEST_P(SafetyRule, NeutralWithinOneCycleThenOnlyAnExplicitEnableRestarts) {
  const FaultCase& c = GetParam();
  Harness h;
  h.engage();
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run(30);
  ASSERT_FALSE(h.neutral()) << "the arm must be moving before the fault";
  c.inject(h);
  // Within the detection time of the rule, then neutral in the cycle that detects it: the
  // published duty is zero no later than the first cycle after the detection time has passed.
  const int bound = static_cast<int>(std::ceil(c.detect_s(h) / h.period_s() - 1e-9)) + 1;
  int cycles = 0;
  while (!h.neutral() && cycles < 200) {
    h.run(1);
    ++cycles;
  }
  ASSERT_TRUE(h.neutral()) << c.name;
  EXPECT_LE(cycles, bound) << c.name << ": neutral " << cycles
                           << " cycles after the fault; the rule's detection time " << c.detect_s(h)
                           << " s allows " << bound;
  EXPECT_EQ(h.loop.supervision().fault, c.expected)
      << c.name << ": latched " << control::to_string(h.loop.supervision().fault);
  EXPECT_EQ(h.sink.last_state.fault_code, static_cast<int>(c.expected));
  EXPECT_STRNE(h.sink.last_state.fault_text.data(), "");
  EXPECT_EQ(int{h.sink.last_state.mode}, int{exc::arm_state_t::MODE_FAULT});
  // The PLC applies neutral when the frame arrives, or (bus-off: nothing arrives) when its own
  // 50 ms watchdog trips.
  h.run(6);
  EXPECT_EQ(h.sim.truth().duty[0], 0.0) << c.name;

  // Clearing the cause is not enough: no motion until an explicit enable.
  c.clear(h);
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run(50);
  EXPECT_TRUE(h.neutral()) << c.name;
  h.commands.teleop({0.0, 0.0, 0.0}, false);
  h.run(3);
  h.commands.teleop({0.0, 0.0, 0.0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  h.run(10);
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run(10);
  EXPECT_FALSE(h.neutral()) << c.name
                            << ": re-enable failed: " << control::to_string(h.loop.supervision().inhibit)
                            << " / " << control::to_string(h.loop.supervision().enable_blocker);
}

const FaultCase kFaultCases[] = {
    {"stale boom sensor", [](Harness& h) { h.sim.set_sensor_fault(0, sim::SensorFault::kStopped); },
     [](Harness& h) { h.sim.set_sensor_fault(0, sim::SensorFault::kNone); }, Fault::kSensorStale, stale_s},
    {"frozen stick sensor", [](Harness& h) { h.sim.set_sensor_fault(1, sim::SensorFault::kFrozen); },
     [](Harness& h) { h.sim.set_sensor_fault(1, sim::SensorFault::kNone); }, Fault::kSensorFrozen, frozen_s},
    {"bucket sensor error", [](Harness& h) { h.sim.set_sensor_fault(2, sim::SensorFault::kError); },
     [](Harness& h) { h.sim.set_sensor_fault(2, sim::SensorFault::kNone); }, Fault::kSensorError,
     next_frame_s},
    {"jumping boom sensor", [](Harness& h) { h.sim.add_sensor_jump(0, 0.4); }, [](Harness&) {},
     Fault::kSensorJump, next_frame_s},
    {"PLC e-stop", [](Harness& h) { h.sim.set_plc_estop(true); },
     [](Harness& h) { h.sim.set_plc_estop(false); }, Fault::kPlcEStop, plc_status_s},
    {"operator moves a cab lever", [](Harness& h) { h.sim.set_operator_lever(true); },
     [](Harness& h) { h.sim.set_operator_lever(false); }, Fault::kOperatorOverride, plc_status_s},
    {"CAN bus-off", [](Harness& h) { h.sim.set_bus_off(true); }, [](Harness& h) { h.sim.set_bus_off(false); },
     Fault::kBusOff, bus_off_s},
    {"command deadline missed", [](Harness& h) { h.runner.force_stall(60'000'000); },
     [](Harness& h) { h.runner.force_stall(0); }, Fault::kOverrun, at_once_s},
};

INSTANTIATE_TEST_SUITE_P(Daemon, SafetyRule, ::testing::ValuesIn(kFaultCases),
                         [](const ::testing::TestParamInfo<FaultCase>& i) {
                           std::string n = i.param.name;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

TEST(Teleop, AnEnableWithTheStickHeldOverDoesNotStartTheArm) {
  Harness h;
  h.run(30);
  h.commands.teleop({0.6, 0.0, 0.0}, true);  // deflected before and during the enable
  h.commands.task(lcm::TaskKind::kEnable);
  h.run(50);
  EXPECT_TRUE(h.neutral());
  EXPECT_EQ(h.loop.supervision().inhibit, Fault::kSticksNotCentred);
  h.commands.teleop({0.0, 0.0, 0.0}, true);  // centred: armed
  h.run(2);
  h.commands.teleop({0.6, 0.0, 0.0}, true);
  h.run(5);
  EXPECT_FALSE(h.neutral());
}

TEST(CartesianTeleop, MovesTheTipInTheCommandedDirection) {
  // Axes (xdot, zdot, Thetadot): out, then up; the tip goes that way, the other coordinate stays.
  const std::array<std::array<double, 3>, 2> commands{{{0.3, 0.0, 0.0}, {0.0, 0.3, 0.0}}};
  for (std::size_t k = 0; k < 2; ++k) {
    Harness h;
    h.engage();
    const sim::Truth a = h.sim.truth();
    h.commands.teleop(commands[k], true, true, lcm::TeleopMode::kCartesian);
    h.run_s(1.5);
    EXPECT_EQ(h.loop.supervision().mode, Mode::kCartesianTeleop)
        << control::to_string(h.loop.supervision().inhibit);
    const sim::Truth b = h.sim.truth();
    const double along = b.tip_m[k] - a.tip_m[k];
    const double across = b.tip_m[1 - k] - a.tip_m[1 - k];
    // 0.3 of the 0.5 m/s full scale for 1.5 s would be 0.22 m; the uncalibrated machine file's
    // slow joints and the valves' start take part of it. Loose, physical: clearly that way.
    EXPECT_GT(along, 0.05) << "axis " << k;
    EXPECT_LT(std::abs(across), 0.6 * along) << "axis " << k;
    h.commands.teleop({0, 0, 0}, true, true, lcm::TeleopMode::kCartesian);
    h.run(1);
    EXPECT_EQ(int{h.sink.last_state.mode}, int{exc::arm_state_t::MODE_CARTESIAN_TELEOP});
  }
}

TEST(BucketLock, HoldsTheBucketAngleWhileTheBoomMoves) {
  Harness h;
  h.engage();
  h.commands.teleop({0.0, 0.0, 0.0}, true, true, lcm::TeleopMode::kJoint, true);
  h.run(5);
  const double locked = h.sim.truth().bucket_angle_rad;
  const double boom0 = h.sim.truth().theta_rad[0];
  h.commands.teleop({0.5, 0.0, 0.0}, true, true, lcm::TeleopMode::kJoint, true);
  double worst = 0.0;
  for (int i = 0; i < 150; ++i) {
    h.run(1);
    worst = std::max(worst, std::abs(h.sim.truth().bucket_angle_rad - locked));
    if (i > 20) {
      EXPECT_TRUE(h.sink.last_state.bucket_lock);
    }
  }
  const double boom_moved = h.sim.truth().theta_rad[0] - boom0;
  EXPECT_GT(boom_moved, 0.1) << "the boom must move for the test to mean anything";
  // Without the lock Theta would follow the boom one to one; held within a few degrees on the
  // shipped (uncalibrated) machine file (the fused inclinometers, docs/SENSORS.md: ~4 deg at worst).
  EXPECT_LT(worst, 0.35 * boom_moved);
  EXPECT_LT(worst, 0.1);
  // Switch off: no longer claimed.
  h.commands.teleop({0.0, 0.0, 0.0}, true);
  h.run(2);
  EXPECT_FALSE(h.sink.last_state.bucket_lock);
}

// A stick step (down) well inside what the ze205e plant's stick can do at the start pose (about
// 0.35 rad/s downwards at full duty there; exc-bench velocity measures the paper's 0.4 rad/s).
constexpr double kStep = 0.25;

// Mean |omega - omega_d| of the stick over the last second of a 2.5 s velocity step, by the truth.
double stick_step_error(control::VelocityControlMode mode, double* settled_after_s) {
  Harness h;
  h.loop.set_velocity_mode(mode);
  h.engage();
  h.loop.command_joint_velocity(Eigen::Vector3d(0.0, -kStep, 0.0));
  double sum = 0.0;
  int n = 0;
  const int cycles = static_cast<int>(2.5 / h.period_s());
  int last_outside = 0;
  for (int i = 0; i < cycles; ++i) {
    h.run(1);
    const double e = std::abs(h.sim.truth().omega_rad_s[1] + kStep);
    if (e > 0.1 * kStep) last_outside = i;
    if (i >= cycles - static_cast<int>(1.0 / h.period_s())) {
      sum += e;
      ++n;
    }
  }
  if (settled_after_s != nullptr) *settled_after_s = (last_outside + 1) * h.period_s();
  return sum / n;
}

TEST(JointVelocity, FfPidStepSettlesAndBeatsFeedforward) {
  double settled = 0.0;
  const double ffpid = stick_step_error(control::VelocityControlMode::kFfPid, &settled);
  const double ff = stick_step_error(control::VelocityControlMode::kFeedforward, nullptr);
  std::printf(
      "stick 0.25 rad/s step, mean |error| over the last second: FF-PID %.4f, FF %.4f rad/s; "
      "FF-PID within 10 %% after %.2f s\n",
      ffpid, ff, settled);
  // Settled (loosely: the shipped machine file is not calibrated to the plant, and the estimate is
  // fed by inclinometers that feel the arm's accelerations) and far better than FF alone, whose
  // model is off the plant's stick by a factor of four here.
  EXPECT_LT(ffpid, 0.4 * kStep);
  EXPECT_LT(ffpid, ff);
}

// A 3 s trajectory from the current pose: boom up 0.15 rad, stick out 0.2 rad.
control::JointTrajectory small_move(const core::JointVector& start) {
  control::JointTrajectory t;
  control::TrajectoryPoint p;
  p.time_s = 0.0;
  p.theta = start;
  p.omega.setZero();
  t.push(p);
  p.time_s = 3.0;
  p.theta = start + core::JointVector(0.15, -0.2, 0.0);
  t.push(p);
  return t;
}

TEST(Trajectory, StaysInsideItsToleranceAndSucceeds) {
  Harness h;
  h.engage();
  const control::JointTrajectory t = small_move(h.loop.estimate().theta);
  ASSERT_EQ(h.loop.start_trajectory(t), nullptr);
  std::int64_t t0 = -1;
  double worst = 0.0;
  for (int i = 0; i < 600 && h.loop.trajectory_running(); ++i) {
    h.run(1);
    if (t0 < 0 && h.loop.control_output().active == control::ControllerKind::kTrajectory)
      t0 = h.sim.truth().time_ns;
    if (t0 < 0) continue;
    core::JointVector want;
    Eigen::Vector3d omega;
    t.sample(static_cast<double>(h.sim.truth().time_ns - t0) * 1e-9, want, omega);
    for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(h.sim.truth().theta_rad[j] - want[j]));
  }
  EXPECT_FALSE(h.loop.trajectory_running());
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  std::printf("trajectory: worst |theta_true - theta_d| %.4f rad\n", worst);
  EXPECT_LT(worst, 0.08);  // the path tolerance, judged by the truth
  for (int j = 0; j < 3; ++j) {
    // The goal tolerance (0.02 rad) is judged on the estimate; the truth adds the inclinometers'
    // error on the moving plant.
    EXPECT_NEAR(h.sim.truth().theta_rad[j], t.points[1].theta[j], 0.06) << "joint " << j;
  }
}

TEST(Trajectory, ACabLeverMidTrajectoryStopsItWithinOneCycle) {
  Harness h;
  h.engage();
  ASSERT_EQ(h.loop.start_trajectory(small_move(h.loop.estimate().theta)), nullptr);
  h.run_s(1.0);
  ASSERT_FALSE(h.neutral());
  ASSERT_TRUE(h.loop.trajectory_running());
  h.sim.set_operator_lever(true);
  // The lever reaches the daemon in the PLC's next status frame; from then, one cycle.
  int cycles = 0;
  while (!h.loop.plc().status().operator_lever && cycles < 20) {
    h.run(1);
    ++cycles;
  }
  ASSERT_TRUE(h.loop.plc().status().operator_lever);
  EXPECT_LE(cycles, static_cast<int>(std::ceil(plc_status_s(h) / h.period_s() - 1e-9)))
      << "the lever must arrive in the PLC's next status frame";
  EXPECT_TRUE(h.neutral());
  EXPECT_FALSE(h.loop.trajectory_running());
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_FAILED});
  EXPECT_STREQ(h.sink.last_status.message.data(), control::to_string(Fault::kOperatorOverride));
}

TEST(Trajectory, ATrajectoryAwayFromThePoseIsRejectedWithItsReason) {
  Harness h;
  h.engage();
  control::JointTrajectory t = small_move(h.loop.estimate().theta);
  t.points[0].theta[0] += 0.3;  // starts far from where the arm is
  h.loop.start_trajectory(t);
  h.run(5);
  EXPECT_TRUE(h.neutral());
  EXPECT_FALSE(h.loop.trajectory_running());
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_FAILED});
  EXPECT_STRNE(h.sink.last_status.message.data(), "");
}

TEST(Teleop, CommandOlderThan200msStopsTheArm) {
  Harness h;
  h.engage();
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run(30);
  ASSERT_FALSE(h.neutral());
  h.commands.silence();  // the radio link drops
  int cycles = 0;
  while (!h.neutral()) {
    h.run(1);
    ++cycles;
    ASSERT_LT(cycles, 40);
  }
  // The last sample was read at most one cycle after it arrived; stop when 200 ms old.
  EXPECT_GE(cycles, 19);
  EXPECT_LE(cycles, 22);
  EXPECT_EQ(h.loop.supervision().inhibit, Fault::kTeleopTimeout);
}

TEST(Teleop, DeadmanReleaseStopsWithinOneCycle) {
  Harness h;
  h.engage();
  h.commands.teleop({0.0, 0.6, 0.0}, true);
  h.run(30);
  ASSERT_FALSE(h.neutral());
  h.commands.teleop({0.0, 0.6, 0.0}, false);
  h.run(1);
  EXPECT_TRUE(h.neutral());
  EXPECT_EQ(h.loop.supervision().inhibit, Fault::kDeadmanReleased);
}

TEST(Limits, BoomStopsAtItsSoftLimit) {
  Harness h;
  h.engage();
  h.commands.teleop({1.0, 0.0, 0.0}, true);
  h.run_s(8.0);  // longer than a full boom stroke
  const double upper = h.machine.limits.joints.upper[0];
  EXPECT_LT(h.loop.estimate().theta[0], upper + 0.02);
  EXPECT_TRUE(h.neutral() || h.sink.last_state.duty[0] < 0.3);
}

TEST(Limits, TheBucketTipStopsAtTheDepthFloor) {
  Harness h;
  h.run(30);
  // 0.5 m below the tip: its 0.3 m slow-down band starts within the ~0.33 m the tip sinks before
  // the soil stalls it. (At 0.8 m the tip never came near the floor; only the first dynamic-sensor model
  // inclinometer, misreading the soil impact by ~0.2 m, made it look as if it had.)
  const double floor = h.loop.estimate().pose.bucket_tip_m.y() - 0.5;
  h.machine.limits.workspace.z_min_m = floor;
  ControlLoop loop(h.machine, h.sim, h.commands, h.sink);  // the same daemon with that floor
  LoopRunner runner(loop, control_period_ns(h.machine), h.sim, Pacing::kLockstep);
  auto run = [&](int n) { runner.run(n); };
  run(30);
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  run(10);
  h.commands.teleop({-0.6, 0.0, 0.0}, true);  // boom down: the tip sinks towards the floor
  double lowest = 1e9;
  for (int i = 0; i < 400; ++i) {
    run(1);
    lowest = std::min(lowest, loop.estimate().pose.bucket_tip_m.y());
  }
  EXPECT_GT(lowest, floor - 0.05) << "the tip went " << floor - lowest << " m below the floor";
  EXPECT_LT(lowest, floor + 0.3) << "the boom never came near the floor";
  EXPECT_EQ(loop.supervision().fault, Fault::kNone);
}

TEST(Tasks, AutomationTaskKindsAreRefusedWithAReason) {
  Harness h;
  h.engage();
  h.commands.task(lcm::TaskKind::kDig);
  h.run(2);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STRNE(h.sink.last_status.message.data(), "");
  EXPECT_EQ(h.loop.counts().tasks_rejected, 1);
}

TEST(Tasks, DisableStopsAtOnce) {
  Harness h;
  h.engage();
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run(20);
  ASSERT_FALSE(h.neutral());
  h.commands.task(lcm::TaskKind::kDisable);
  h.run(1);
  EXPECT_TRUE(h.neutral());
  EXPECT_FALSE(h.sink.last_state.enabled);
}

TEST(BadInput, CorruptedAndLostFramesNeverMoveTheArmUnsupervised) {
  Harness h(7);
  h.engage();
  h.commands.teleop({0.4, 0.0, 0.0}, true);
  h.sim.set_corrupt_probability(sim::FrameDirection::kToDaemon, 0.05);
  h.sim.set_drop_probability(sim::FrameDirection::kToDaemon, 0.05);
  for (int i = 0; i < 300; ++i) {
    h.run(1);
    // Whatever arrives, either the state is valid or the valves are neutral.
    if (!h.loop.estimate().valid) {
      EXPECT_TRUE(h.neutral());
    }
  }
  const SensorFrontendCounts& c = h.loop.sensors().counts();
  EXPECT_GT(c.frames[0], 100u);  // good frames still got through
  EXPECT_GT(h.loop.plc().counts().bad_crc + h.loop.counts().frames_unknown, 0);
}

// --- the period belongs to the runner: the safety timings hold at other periods ----------------
// The rules are written in seconds (teleop_timeout_s, sensor_stale_periods x the sensor's period):
// at a period T the reaction takes about rule / T cycles, i.e. the same time, give or take the
// cycle that notices it. A loop that counted cycles of an assumed 10 ms would be off by 2x here.

class AtPeriod : public ::testing::TestWithParam<double> {};

// Cycles from the fault to the first cycle whose command is neutral, at most `limit`.
int cycles_to_neutral(Harness& h, int limit) {
  int cycles = 0;
  while (!h.neutral() && cycles < limit) {
    h.run(1);
    ++cycles;
  }
  return cycles;
}

TEST_P(AtPeriod, TeleopTimeoutIsJudgedInSecondsNotCycles) {
  const double period = GetParam();
  Harness h(42, kDefaultMachineFile, period);
  ASSERT_EQ(h.runner.period_ns(), std::llround(period * 1e9));
  h.engage();
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run_s(0.3);
  ASSERT_FALSE(h.neutral()) << control::to_string(h.loop.supervision().inhibit);
  h.commands.silence();
  const double timeout = h.machine.safety.teleop_timeout_s;
  const int cycles = cycles_to_neutral(h, static_cast<int>(std::lround(4 * timeout / period)));
  ASSERT_TRUE(h.neutral());
  EXPECT_EQ(h.loop.supervision().inhibit, Fault::kTeleopTimeout);
  // The last sample was read one cycle before the silence began; the cycle in which it is older
  // than the timeout goes neutral.
  const double reaction_s = cycles * period;
  EXPECT_GE(reaction_s, timeout - period - 1e-9) << cycles << " cycles of " << period << " s";
  EXPECT_LE(reaction_s, timeout + period + 1e-9) << cycles << " cycles of " << period << " s";
}

TEST_P(AtPeriod, StaleSensorIsJudgedInSensorPeriodsNotCycles) {
  const double period = GetParam();
  Harness h(42, kDefaultMachineFile, period);
  h.engage();
  h.commands.teleop({0.5, 0.0, 0.0}, true);
  h.run_s(0.3);
  ASSERT_FALSE(h.neutral()) << control::to_string(h.loop.supervision().inhibit);
  h.sim.set_sensor_fault(0, sim::SensorFault::kStopped);
  const double sensor_period = h.machine.sensors.sensor[0].period_s;
  const double stale = h.machine.safety.sensor_stale_periods * sensor_period;
  const double can_delay = h.sim.plant().config().inclinometer.can_delay_s;
  const int cycles = cycles_to_neutral(h, static_cast<int>(std::lround(1.0 / period)));
  ASSERT_TRUE(h.neutral());
  EXPECT_EQ(h.loop.supervision().fault, Fault::kSensorStale)
      << "latched " << control::to_string(h.loop.supervision().fault);
  // The last frame was sent up to one sensor period before the fault and arrives a CAN delay
  // later; stale once older than the rule; seen by the next cycle (the first one runs at once).
  const double reaction_s = (cycles - 1) * period;
  EXPECT_GE(reaction_s, stale - sensor_period - 1e-9) << cycles << " cycles of " << period << " s";
  EXPECT_LE(reaction_s, stale + can_delay + period + 1e-9) << cycles << " cycles of " << period << " s";
}

INSTANTIATE_TEST_SUITE_P(Daemon, AtPeriod, ::testing::Values(0.005, 0.01, 0.02),
                         [](const ::testing::TestParamInfo<double>& i) {
                           return std::to_string(std::lround(i.param * 1000)) + "ms";
                         });

}  // namespace
}  // namespace exc::daemon::testing
