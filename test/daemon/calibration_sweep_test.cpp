// The calibration sweep task (task_cmd_t KIND_CALIBRATION_SWEEP) on the simulated excavator,
// through CAN frames in lock-step: a run at constant duty ends SUCCEEDED before the soft limit by
// the plant's truth; every stop (cancel, stale sensor, cab lever, deadman) is neutral within one
// cycle of being detected and ends the task with its reason; bad parameters are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "exc/control/modes.hpp"
#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

using control::Fault;

constexpr auto kSweep = lcm::TaskKind::kCalibrationSweep;

// A sweep engaged with the deadman streaming and the sticks centred, as the collect tool does.
struct SweepRig {
  Harness h;
  SweepRig() { h.engage(); }
  [[nodiscard]] std::int8_t state() const { return h.sink.last_status.state; }
  [[nodiscard]] const char* message() const { return h.sink.last_status.message.data(); }
  /// Runs the sweep `cycles` cycles and checks that only `joint` moves, at `duty`.
  void run_moving(int joint, double duty, int cycles) {
    for (int i = 0; i < cycles; ++i) {
      h.run(1);
      ASSERT_TRUE(h.loop.sweep_running()) << message();
      const auto& d = h.sink.last_state.duty;
      if (h.loop.control_output().active != control::ControllerKind::kCalibrationSweep) continue;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(d[static_cast<std::size_t>(k)], k == joint ? duty : 0.0) << "joint " << k << " cycle " << i;
      }
    }
  }
};

TEST(CalibrationSweepTask, RunsAtConstantDutyAndSucceedsBeforeTheSoftLimit) {
  for (const double duty : {0.6, -0.6}) {
    SweepRig r;
    const int joint = 1;  // stick: the joint with the widest range
    const double upper = r.h.machine.limits.joints.upper[joint];
    const double lower = r.h.machine.limits.joints.lower[joint];
    const double margin = r.h.loop.modes().sweep().margin_rad(joint, duty);
    const double stop = duty > 0 ? upper - margin - 0.005 : lower + margin + 0.005;
    const double theta0 = r.h.sim.truth().theta_rad[joint];
    ASSERT_TRUE(duty > 0 ? theta0 < stop : theta0 > stop);
    r.h.commands.task(kSweep, {static_cast<double>(joint), duty, stop});
    r.h.run(2);
    ASSERT_TRUE(r.h.loop.sweep_running()) << r.message();
    EXPECT_EQ(r.h.loop.supervision().mode, control::Mode::kCalibrationSweep);
    EXPECT_EQ(int{r.h.sink.last_state.mode}, int{exc::arm_state_t::MODE_CALIBRATION});
    EXPECT_EQ(int{r.h.sink.last_status.kind}, int{exc::task_cmd_t::KIND_CALIBRATION_SWEEP});
    double extreme = theta0;
    int cycles = 0;
    for (; cycles < 6000 && r.h.loop.sweep_running(); ++cycles) {
      r.h.run(1);
      const double th = r.h.sim.truth().theta_rad[joint];
      extreme = duty > 0 ? std::max(extreme, th) : std::min(extreme, th);
      if (r.h.loop.sweep_running() &&
          r.h.loop.control_output().active == control::ControllerKind::kCalibrationSweep) {
        ASSERT_EQ(r.h.sink.last_state.duty[joint], duty);
        EXPECT_EQ(r.h.sink.last_state.duty[0], 0.0);
        EXPECT_EQ(r.h.sink.last_state.duty[2], 0.0);
      }
    }
    ASSERT_FALSE(r.h.loop.sweep_running());
    EXPECT_EQ(int{r.state()}, int{exc::task_status_t::STATE_SUCCEEDED}) << r.message();
    EXPECT_STREQ(r.message(), "theta_stop passed: valves neutral");
    EXPECT_DOUBLE_EQ(r.h.sink.last_status.progress, 1.0);
    EXPECT_TRUE(r.h.neutral());
    // The arm coasts to rest after the valves close; by the truth it never reaches the soft limit.
    r.h.run_s(1.0);
    const double rest = r.h.sim.truth().theta_rad[joint];
    extreme = duty > 0 ? std::max(extreme, rest) : std::min(extreme, rest);
    std::printf("sweep duty %+.2f: theta_stop %.3f, truth came to %.3f, soft limit %.3f (margin %.3f)\n",
                duty, stop, extreme, duty > 0 ? upper : lower, margin);
    EXPECT_TRUE(duty > 0 ? extreme < upper : extreme > lower);
    // It passed theta_stop by the estimate, so the truth got near it (the estimate's bias is small).
    EXPECT_NEAR(extreme, stop, 0.1);
  }
}

TEST(CalibrationSweepTask, ThetaStopInsideTheMarginIsRejectedWithTheReason) {
  SweepRig r;
  const double upper = r.h.machine.limits.joints.upper[0];
  r.h.commands.task(kSweep, {0.0, 1.0, upper - 0.02});
  r.h.run(2);
  EXPECT_FALSE(r.h.loop.sweep_running());
  EXPECT_EQ(int{r.state()}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.message(), "rejected: theta_stop inside the reversing margin of this duty");
  EXPECT_EQ(r.h.loop.counts().tasks_rejected, 1);
  r.h.run(20);
  EXPECT_TRUE(r.h.neutral());
}

TEST(CalibrationSweepTask, CancelIsNeutralInTheSameCycle) {
  SweepRig r;
  const double theta0 = r.h.loop.estimate().theta[2];
  r.h.commands.task(kSweep, {2.0, 0.5, theta0 + 0.6});
  r.run_moving(2, 0.5, 60);
  ASSERT_FALSE(r.h.neutral());
  r.h.commands.task(lcm::TaskKind::kCancel);
  r.h.run(1);
  EXPECT_TRUE(r.h.neutral());
  EXPECT_FALSE(r.h.loop.sweep_running());
  EXPECT_EQ(int{r.state()}, int{exc::task_status_t::STATE_CANCELLED});
  EXPECT_STREQ(r.message(), "cancelled: valves neutral");
}

struct SweepFault {
  const char* name;
  void (*inject)(Harness&);
  bool (*detected)(const Harness&);  // the daemon has the information (frame arrived, age passed)
  Fault expected;
};

class SweepStop : public ::testing::TestWithParam<SweepFault> {};

TEST_P(SweepStop, NeutralWithinOneCycleAndFailedWithTheReason) {
  const SweepFault& c = GetParam();
  SweepRig r;
  const double theta0 = r.h.loop.estimate().theta[1];
  r.h.commands.task(kSweep, {1.0, -0.5, theta0 - 0.6});
  r.run_moving(1, -0.5, 80);
  ASSERT_FALSE(r.h.neutral());
  c.inject(r.h);
  int cycles = 0;
  while (!c.detected(r.h) && cycles < 60) {
    r.h.run(1);
    ++cycles;
  }
  ASSERT_TRUE(c.detected(r.h)) << c.name;
  // The cycle that has the information sends neutral.
  EXPECT_TRUE(r.h.neutral()) << c.name;
  EXPECT_FALSE(r.h.loop.sweep_running());
  EXPECT_EQ(int{r.state()}, int{exc::task_status_t::STATE_FAILED}) << c.name;
  // The reason as the fault text gives it: a sensor fault names the sensor, its age and limit.
  const control::SupervisorOutput& sup = r.h.loop.supervision();
  char reason[64];
  EXPECT_STREQ(r.message(), control::describe_fault(c.expected, sup.fault_joint, sup.fault_value,
                                                    sup.fault_limit, reason, sizeof reason))
      << c.name;
  r.h.run(10);
  EXPECT_TRUE(r.h.neutral());
  EXPECT_EQ(r.h.sim.truth().duty[1], 0.0);
}

const SweepFault kSweepFaults[] = {
    {"stale stick sensor", [](Harness& h) { h.sim.set_sensor_fault(1, sim::SensorFault::kStopped); },
     [](const Harness& h) { return h.loop.supervision().fault == Fault::kSensorStale; }, Fault::kSensorStale},
    {"cab lever", [](Harness& h) { h.sim.set_operator_lever(true); },
     [](const Harness& h) { return h.loop.plc().status().operator_lever; }, Fault::kOperatorOverride},
    {"deadman released",
     [](Harness& h) {
       h.commands.teleop({0, 0, 0}, false);
     },
     [](const Harness& h) {
       return h.loop.counts().teleop_accepted > 0 && !h.loop.supervision().motion_allowed;
     },
     Fault::kDeadmanReleased},
};

INSTANTIATE_TEST_SUITE_P(Daemon, SweepStop, ::testing::ValuesIn(kSweepFaults),
                         [](const ::testing::TestParamInfo<SweepFault>& i) {
                           std::string n = i.param.name;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

TEST(CalibrationSweepTask, NeedsTheDeadmanToStart) {
  Harness h;
  h.engage();
  h.commands.teleop({0, 0, 0}, false);
  h.run(2);
  const double theta0 = h.loop.estimate().theta[0];
  h.commands.task(kSweep, {0.0, 0.5, theta0 + 0.3});
  h.run(50);
  EXPECT_TRUE(h.neutral());
  EXPECT_FALSE(h.loop.sweep_running());  // a stopped automation request is cancelled, not paused
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_FAILED});
  EXPECT_NEAR(h.sim.truth().theta_rad[0], theta0, 0.05);
}

TEST(CalibrationSweepTask, TheWireChecksTheParameterCountAndValues) {
  exc::task_cmd_t m;
  m.seq = 1;
  m.client_id = "test";
  m.kind = exc::task_cmd_t::KIND_CALIBRATION_SWEEP;
  auto with = [&](std::vector<double> p) {
    m.params = std::move(p);
    m.num_params = static_cast<std::int16_t>(m.params.size());
    lcm::TaskCommand out;
    return lcm::to_task_command(m, out);
  };
  EXPECT_EQ(with({1, -0.4, 1.0}), nullptr);
  EXPECT_NE(with({1, -0.4}), nullptr);
  EXPECT_NE(with({1, -0.4, 1.0, 2.0}), nullptr);
  EXPECT_NE(with({3, 0.4, 1.0}), nullptr);
  EXPECT_NE(with({0.5, 0.4, 1.0}), nullptr);
  EXPECT_NE(with({1, 0.0, 1.0}), nullptr);
  EXPECT_NE(with({1, 1.5, 1.0}), nullptr);
  EXPECT_NE(with({1, 0.4, NAN}), nullptr);
}

}  // namespace
}  // namespace exc::daemon::testing

namespace exc::daemon::testing {
namespace {

// The timed profile (six params): the wire takes it, a bad one is refused with its reason by the
// daemon, a good one runs its levels and ends SUCCEEDED, neutral.
TEST(CalibrationSweepTask, TheWireTakesATimedProfileOfSixParams) {
  exc::task_cmd_t m;
  m.seq = 1;
  m.client_id = "test";
  m.kind = exc::task_cmd_t::KIND_CALIBRATION_SWEEP;
  auto with = [&](std::vector<double> p) {
    m.params = std::move(p);
    m.num_params = static_cast<std::int16_t>(m.params.size());
    lcm::TaskCommand out;
    return lcm::to_task_command(m, out);
  };
  EXPECT_EQ(with({1, -0.2, 1.0, 0.01, 0.25, 10}), nullptr);
  EXPECT_STREQ(with({1, -0.2, 1.0, 0.01, 0.25, 2.5}), "calibration sweep steps must be whole");
  EXPECT_NE(with({1, -0.2, 1.0, 0.01, 0.25}), nullptr);
}

TEST(CalibrationSweepTask, AProfileRunsItsLevelsThenSucceedsAndABadOneIsRejected) {
  SweepRig r;
  const double upper = r.h.machine.limits.joints.upper[1];
  r.h.commands.task(kSweep, {1.0, 0.9, upper - 1.0, 0.05, 0.25, 3});  // peak 1.05
  r.h.run(2);
  EXPECT_EQ(int{r.state()}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.message(), "rejected: profile peak |duty| exceeds 1");
  EXPECT_TRUE(r.h.neutral());
  // A step from rest of 0.3 s on the stick: the duty while it runs, neutral and SUCCEEDED after.
  const double lower = r.h.machine.limits.joints.lower[1];
  r.h.commands.task(kSweep, {1.0, -0.3, lower + 0.6, 0.0, 0.3, 0});
  bool seen = false;
  for (int i = 0; i < 60; ++i) {
    r.h.run(1);
    if (r.h.sink.last_state.duty[1] == -0.3) seen = true;
  }
  EXPECT_TRUE(seen);
  EXPECT_EQ(int{r.state()}, int{exc::task_status_t::STATE_SUCCEEDED}) << r.message();
  EXPECT_STREQ(r.message(), "profile done: valves neutral");
  EXPECT_EQ(r.h.sink.last_state.duty[1], 0.0);
}

}  // namespace
}  // namespace exc::daemon::testing
