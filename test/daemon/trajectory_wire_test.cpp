// KIND_TRAJECTORY over the wire: signed task_cmd_t and teleop_cmd_t through the real
// CommandReceiver (its CommandGate: MAC, session, daemon time, seq, control) over memq:// into the
// daemon's ControlLoop on the simulated excavator, in lock-step. The receiver's clock is the
// simulation's, so the gate and the loop judge ages in one clock domain, as on the machine.
// Judged by the plant's truth and by the PLC command frames on the bus (a tap on the SimBus).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"

namespace exc::daemon {
namespace {

using rig::WireRig;

struct Rig : WireRig {
  Rig()
      : WireRig(7, [](const sim::SimBus&) {
          return core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
        }) {}
  /// Waypoints (t, theta) as the wire's params.
  static std::vector<double> params(const std::vector<std::array<double, 4>>& pts) {
    std::vector<double> p;
    for (const auto& q : pts) p.insert(p.end(), q.begin(), q.end());
    return p;
  }
};

// Two waypoints away from the pose the arm is in (boom up, stick in, a second one back).
std::vector<double> a_move(const core::JointVector& th) {
  return Rig::params(
      {{1.5, th[0] + 0.12, th[1] - 0.15, th[2] + 0.1}, {3.0, th[0] + 0.05, th[1] - 0.25, th[2] + 0.1}});
}

TEST(TrajectoryWire, ASignedTrajectoryIsFollowedByThePlantAndSucceeds) {
  Rig r;
  r.engage();
  ASSERT_TRUE(r.io.state.enabled) << r.io.status.message.data();
  const core::JointVector th0 = r.loop.estimate().theta;
  const std::array<double, 3> truth0 = r.sim.truth().theta_rad;
  const std::vector<double> p = a_move(th0);
  r.task(exc::task_cmd_t::KIND_TRAJECTORY, p);
  double worst_final = 0.0;
  bool moved = false;
  const auto ended = [&r] {
    return r.io.status.kind == exc::task_cmd_t::KIND_TRAJECTORY &&
           (r.io.status.state == exc::task_status_t::STATE_SUCCEEDED ||
            r.io.status.state == exc::task_status_t::STATE_FAILED);
  };
  for (int i = 0; i < 600 && !ended(); ++i) {
    r.cycle();
    if (!r.tap.neutral()) moved = true;
  }
  EXPECT_TRUE(moved);
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_SUCCEEDED}) << r.io.status.message.data();
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_TRAJECTORY});
  for (std::size_t j = 0; j < 3; ++j) {
    // The move as the plant made it against the move the waypoints ask for: the uncalibrated
    // machine file's sensor offsets (2-3 deg on this plant) cancel out of the displacement.
    const double e =
        std::abs((r.sim.truth().theta_rad[j] - truth0[j]) - (p[5 + j] - th0[static_cast<int>(j)]));
    worst_final = std::max(worst_final, e);
  }
  std::printf("wire trajectory: worst |true move - waypoint move| %.4f rad\n", worst_final);
  // The goal tolerance (0.02 / 0.02 / 0.03 rad) is judged on the estimate; the truth adds the
  // inclinometers' error on the moving plant.
  EXPECT_LT(worst_final, 0.04);
  r.cycles(20);
  EXPECT_TRUE(r.tap.neutral());  // holding: valves closed
}

TEST(TrajectoryWire, ACabLeverMidTrajectoryStopsTheDutyFramesWithinOneCycle) {
  Rig r;
  r.engage();
  r.task(exc::task_cmd_t::KIND_TRAJECTORY, a_move(r.loop.estimate().theta));
  r.cycles(100);
  ASSERT_FALSE(r.tap.neutral());
  ASSERT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING}) << r.io.status.message.data();
  r.sim.set_operator_lever(true);
  // The lever reaches the daemon in the PLC's next status frame; the command frame of that very
  // cycle must already be neutral.
  int waited = 0;
  while (!r.loop.plc().status().operator_lever && waited < 20) {
    ASSERT_FALSE(r.tap.neutral()) << "stopped before the lever was heard";
    r.cycle();
    ++waited;
  }
  ASSERT_TRUE(r.loop.plc().status().operator_lever);
  EXPECT_TRUE(r.tap.neutral()) << r.tap.last_duty[0] << " " << r.tap.last_duty[1] << " "
                               << r.tap.last_duty[2];
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_FAILED});
  EXPECT_STREQ(r.io.status.message.data(), control::to_string(control::Fault::kOperatorOverride));
}

TEST(TrajectoryWire, ACancelDeceleratesAndEndsCancelled) {
  Rig r;
  r.engage();
  r.task(exc::task_cmd_t::KIND_TRAJECTORY, a_move(r.loop.estimate().theta));
  r.cycles(90);
  ASSERT_FALSE(r.tap.neutral());
  r.task(exc::task_cmd_t::KIND_CANCEL);
  r.cycle();
  EXPECT_FALSE(r.tap.neutral()) << "a cancel decelerates, it does not slam the valves shut";
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING});
  for (int i = 0; i < 200 && r.io.status.state == exc::task_status_t::STATE_RUNNING; ++i) r.cycle();
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_CANCELLED}) << r.io.status.message.data();
  r.cycle();
  EXPECT_TRUE(r.tap.neutral());
}

struct BadCase {
  const char* name;
  std::vector<double> (*make)(const core::JointVector& th, const core::MachineConfig& m);
  const char* reason;
};

const BadCase kBad[] = {
    {"OutsideTheJointLimits",
     [](const core::JointVector& th, const core::MachineConfig& m) {
       return Rig::params({{2.0, m.limits.joints.upper[0] + 0.05, th[1], th[2]}});
     },
     "trajectory: a point outside the soft joint limits"},
    {"TooFastToReach",
     [](const core::JointVector& th, const core::MachineConfig&) {
       return Rig::params({{0.3, th[0], th[1] - 0.6, th[2]}});  // 0.6 rad in 0.3 s: 3 rad/s peak
     },
     "trajectory: not reachable: faster than the joint speed limits"},
    {"NotStartingAtThePose",
     [](const core::JointVector& th, const core::MachineConfig&) {
       return Rig::params({{0.0, th[0] + 0.3, th[1], th[2]}, {2.0, th[0] + 0.3, th[1], th[2]}});
     },
     "trajectory does not start at the current pose"},
};

class TrajectoryWireRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(TrajectoryWireRejects, WithItsReasonAndNoMotion) {
  Rig r;
  r.engage();
  const std::int64_t rejected = r.loop.counts().tasks_rejected;
  r.task(exc::task_cmd_t::KIND_TRAJECTORY, GetParam().make(r.loop.estimate().theta, r.machine));
  r.cycles(3);
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.io.status.message.data(), GetParam().reason);
  EXPECT_EQ(r.loop.counts().tasks_rejected, rejected + 1);
  EXPECT_FALSE(r.loop.trajectory_running());
  r.cycles(20);
  EXPECT_TRUE(r.tap.neutral());
}

INSTANTIATE_TEST_SUITE_P(Daemon, TrajectoryWireRejects, ::testing::ValuesIn(kBad),
                         [](const ::testing::TestParamInfo<BadCase>& i) {
                           return std::string(i.param.name);
                         });

TEST(TrajectoryWire, AnUnsignedTrajectoryNeverReachesTheLoop) {
  Rig r;
  r.engage();
  exc::task_cmd_t m{};
  m.seq = r.next_seq();
  m.client_id = "station";
  m.session_id = r.rx.session_id();
  m.daemon_time_ns = r.io.state.time_ns;
  m.kind = exc::task_cmd_t::KIND_TRAJECTORY;
  m.params = a_move(r.loop.estimate().theta);
  m.num_params = static_cast<std::int16_t>(m.params.size());
  m.auth = exc::task_cmd_t::AUTH_NONE;
  ASSERT_TRUE(lcm::publish_message(r.transport, lcm::kTaskChannel, m));
  const std::int64_t accepted = r.loop.counts().tasks_accepted;
  r.cycles(50);
  EXPECT_EQ(r.loop.counts().tasks_accepted, accepted);
  EXPECT_FALSE(r.loop.trajectory_running());
  EXPECT_TRUE(r.tap.neutral());
}

}  // namespace
}  // namespace exc::daemon
