// The mode manager: switching, bumpless take-over, limits once for every controller, the
// bucket-lock overlay.
#include "exc/control/mode_manager.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "sim_joint.hpp"

namespace exc::control {
namespace {

using testing::test_models;

const core::ArmParameters kArm{};
const core::JointVector kMid(0.2, 1.5, 0.9);

core::EstimatedState at(const core::JointVector& theta,
                        const Eigen::Vector3d& omega = Eigen::Vector3d::Zero()) {
  core::EstimatedState e;
  e.theta = theta;
  e.omega = omega;
  e.valid = true;
  e.pose = core::forward_kinematics(kArm, theta);
  return e;
}

ModeManagerSettings free_space() {
  ModeManagerSettings s;
  s.limits.workspace_enabled = false;
  s.joint_teleop.axis_deadband = 0.0;
  return s;
}

ModeManagerInput input(ControllerKind k, const core::EstimatedState& e, std::int64_t t_ns) {
  ModeManagerInput in;
  in.kind = k;
  in.motion_allowed = true;
  in.control.estimate = &e;
  in.control.time_ns = t_ns;
  in.control.dt_s = 0.01;
  return in;
}

TEST(ModeManager, ControllerForEachSupervisorMode) {
  EXPECT_EQ(controller_for(Mode::kJointTeleop), ControllerKind::kJointTeleop);
  EXPECT_EQ(controller_for(Mode::kCartesianTeleop), ControllerKind::kCartesianTeleop);
  EXPECT_EQ(controller_for(Mode::kTrajectory), ControllerKind::kTrajectory);
  EXPECT_EQ(controller_for(Mode::kNeutral), ControllerKind::kNone);
  EXPECT_EQ(controller_for(Mode::kDig), ControllerKind::kDig);
  EXPECT_EQ(controller_for(Mode::kGrade), ControllerKind::kGrade);
  EXPECT_EQ(controller_for(Mode::kCalibrationSweep), ControllerKind::kCalibrationSweep);
}

TEST(ModeManager, NoMotionAllowedIsZeroDuty) {
  ModeManager m(test_models(), kArm, free_space());
  const core::EstimatedState e = at(kMid);
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
  in.control.command.axes = {1.0, 1.0, 1.0};
  in.motion_allowed = false;
  const ModeManagerOutput o = m.update(in);
  for (double d : o.duty) EXPECT_EQ(d, 0.0);
  EXPECT_EQ(o.active, ControllerKind::kNone);
  EXPECT_STREQ(o.reason, "neutral");
}

TEST(ModeManager, AnInvalidEstimateIsRefused) {
  ModeManager m(test_models(), kArm, free_space());
  core::EstimatedState e = at(kMid);
  e.valid = false;
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
  in.control.command.axes = {1.0, 1.0, 1.0};
  const ModeManagerOutput o = m.update(in);
  for (double d : o.duty) EXPECT_EQ(d, 0.0);
  EXPECT_EQ(o.status, ControllerStatus::kRefused);
}

TEST(ModeManager, InvalidSettingsRefuseEverything) {
  ModeManagerSettings s = free_space();
  s.cartesian.reanchor_period_s = 0.0;
  ModeManager m(test_models(), kArm, s);
  EXPECT_NE(m.config_error(), nullptr);
  const core::EstimatedState e = at(kMid);
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
  in.control.command.axes = {1.0, 1.0, 1.0};
  const ModeManagerOutput o = m.update(in);
  for (double d : o.duty) EXPECT_EQ(d, 0.0);
  EXPECT_EQ(o.status, ControllerStatus::kRefused);
}

TEST(ModeManager, OpenLoopJointTeleopIsTheLinearisedDuty) {
  ModeManager m(test_models(), kArm, free_space());
  const JointTeleop jt(test_models(), kArm, free_space().limits, free_space().joint_teleop);
  const core::EstimatedState e = at(kMid);
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
  in.control.command.axes = {0.5, -0.3, 0.8};
  const ModeManagerOutput o = m.update(in);
  for (int j = 0; j < 3; ++j) {
    EXPECT_DOUBLE_EQ(o.duty[static_cast<std::size_t>(j)], jt.linearised_duty(j, in.control.command.axes[j]));
  }
}

// At a soft limit every controller's push into it is removed, once, by the same limits.
TEST(ModeManager, TheLimitsActOnceForEveryController) {
  ModeManagerSettings s = free_space();
  core::JointVector theta = kMid;
  theta[0] = s.limits.joints.upper[0];  // boom at its upper soft limit
  const core::EstimatedState e = at(theta);
  {
    ModeManager m(test_models(), kArm, s);
    ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
    in.control.command.axes = {1.0, 0.5, 0.0};
    const ModeManagerOutput o = m.update(in);
    EXPECT_EQ(o.duty[0], 0.0);
    EXPECT_NE(o.duty[1], 0.0);
    EXPECT_NE(o.limits & limit_bit::joint_upper(0), 0u);
  }
  {
    ModeManager m(test_models(), kArm, s);
    ModeManagerInput in = input(ControllerKind::kJointVelocity, e, 0);
    in.control.command.omega = {0.3, 0.3, 0.0};
    const ModeManagerOutput o = m.update(in);
    EXPECT_EQ(o.duty[0], 0.0);
    EXPECT_GT(o.duty[1], 0.0);
    const LimitResult once = limit_joint_velocity(kArm, s.limits, theta, o.omega_unlimited);
    EXPECT_EQ(o.omega_demand, once.omega);
  }
  {
    ModeManager m(test_models(), kArm, s);
    ModeManagerInput in = input(ControllerKind::kCartesianTeleop, e, 0);
    in.control.command.axes = {0.0, 1.0, 0.0};  // tip up
    const ModeManagerOutput o = m.update(in);
    EXPECT_GT(o.omega_unlimited[0], 0.0);
    EXPECT_EQ(o.omega_demand[0], 0.0);
    EXPECT_EQ(o.duty[0], 0.0);
  }
}

TEST(ModeManager, SwitchingFromOpenLoopToVelocityControlIsBumpless) {
  ModeManager m(test_models(), kArm, free_space());
  const core::EstimatedState e = at(kMid, Eigen::Vector3d(0.0, 0.25, 0.0));
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
  in.control.command.axes = {0.0, 0.5, 0.0};
  ModeManagerOutput o;
  for (int i = 0; i < 20; ++i) {
    in.control.time_ns = i * 10'000'000LL;
    o = m.update(in);
  }
  const double before = o.duty[1];
  ASSERT_GT(before, 0.2);
  ModeManagerInput v = input(ControllerKind::kJointVelocity, e, 200'000'000);
  v.control.command.omega = {0.0, 0.5, 0.0};  // a different demand than the stick gave
  const ModeManagerOutput after = m.update(v);
  EXPECT_TRUE(after.switched);
  // No jump: the outgoing duty's speed plus this cycle's integral step on the (small) normalised
  // error, through v_n^-1 (the FF-PID's PID corrects the normalised demand).
  const core::JointModel jm = test_models()[1];  // a copy: the array is a temporary
  const double wm = jm.omega_m(kMid[1], 1.0);
  const double e_n = (0.5 - 0.25) / wm;
  const double expected = jm.feedforward_duty(
      kMid[1], jm.velocity(kMid[1], before) + JointVelocityGains{}.pid.ki * e_n * 0.01 * wm);
  EXPECT_NEAR(after.duty[1], expected, 1e-9);
  EXPECT_NEAR(after.duty[1], before, 0.02) << "one cycle's integral step away";
  EXPECT_NE(test_models()[1].feedforward_duty(kMid[1], 0.5), before)
      << "the feedforward alone would have jumped";
  // And from there the velocity loop takes over.
  v.control.time_ns += 10'000'000;
  EXPECT_NE(m.update(v).duty[1], before);
}

// A switch between two velocity controllers (joint velocity demands -> Cartesian teleop) while the
// stick moves: the incoming controller's first duty starts from the outgoing one's, not from its
// own feedforward.
TEST(ModeManager, SwitchingBetweenTwoVelocityControllersIsBumpless) {
  ModeManager m(test_models(), kArm, free_space());
  const core::EstimatedState e = at(kMid, Eigen::Vector3d(0.0, 0.3, 0.0));
  ModeManagerInput v = input(ControllerKind::kJointVelocity, e, 0);
  v.control.command.omega = {0.0, 0.3, 0.0};
  ModeManagerOutput o;
  for (int i = 0; i < 30; ++i) {
    v.control.time_ns = i * 10'000'000LL;
    o = m.update(v);
  }
  const std::array<double, 3> before = o.duty;
  ASSERT_GT(before[1], 0.2);
  ModeManagerInput c = input(ControllerKind::kCartesianTeleop, e, 300'000'000);
  c.control.command.axes = {0.5, 0.0, 0.0};  // the tip out: a different stick demand
  const ModeManagerOutput after = m.update(c);
  EXPECT_TRUE(after.switched);
  EXPECT_NE(after.omega_demand[1], 0.3);
  const core::JointModel jm = test_models()[1];
  EXPECT_GT(std::abs(jm.feedforward_duty(kMid[1], after.omega_demand[1]) - before[1]), 0.03)
      << "the feedforward alone would have jumped";
  EXPECT_NEAR(after.duty[1], before[1], 0.03) << "one cycle's integral step away";
}

// A joint the soft limit stopped stays stopped towards it while its demand points there, and moves
// again once the demand has been released (limits.hpp step 2; docs/SAFETY.md).
TEST(ModeManager, AJointTheSoftLimitStoppedStaysStoppedUntilItsDemandIsReleased) {
  ModeManagerSettings s = free_space();
  ModeManager m(test_models(), kArm, s);
  core::JointVector theta = kMid;
  theta[1] = s.limits.joints.upper[1] - 0.1;
  // Estimated at 0.8 rad/s towards the limit 0.1 rad away: it can only just stop, nothing is allowed.
  core::EstimatedState e = at(theta, Eigen::Vector3d(0.0, 0.8, 0.0));
  ModeManagerInput v = input(ControllerKind::kJointVelocity, e, 0);
  v.control.command.omega = {0.0, 0.5, 0.0};
  ModeManagerOutput o = m.update(v);
  EXPECT_EQ(o.omega_demand[1], 0.0);
  EXPECT_NE(o.limits & limit_bit::joint_upper(1), 0u);
  // At rest now, where the band alone would let it in again: still stopped, the demand held.
  e = at(theta);
  v.control.time_ns = 10'000'000;
  o = m.update(v);
  EXPECT_EQ(o.omega_demand[1], 0.0);
  EXPECT_EQ(o.duty[1], 0.0);
  EXPECT_GT(limit_joint_velocity(kArm, s.limits, theta, o.omega_unlimited).omega[1], 0.2)
      << "the band allows it";
  // Motion away is never held; the other joints are untouched.
  v.control.command.omega = {0.2, -0.3, 0.0};
  v.control.time_ns = 20'000'000;
  o = m.update(v);
  EXPECT_EQ(o.omega_demand[1], -0.3);
  EXPECT_EQ(o.omega_demand[0], 0.2);
  // Released (turned away) and pushed again: the band lets it approach.
  v.control.command.omega = {0.0, 0.5, 0.0};
  v.control.time_ns = 30'000'000;
  o = m.update(v);
  EXPECT_GT(o.omega_demand[1], 0.2);
}

TEST(ModeManager, StartingFromRestJumpsStraightToTheFeedforward) {
  ModeManager m(test_models(), kArm, free_space());
  const core::EstimatedState e = at(kMid);
  ModeManagerInput v = input(ControllerKind::kJointVelocity, e, 0);
  v.control.command.omega = {0.0, 0.3, 0.0};
  const ModeManagerOutput o = m.update(v);
  EXPECT_NEAR(o.duty[1], o.velocity.feedforward[1] + o.velocity.feedback[1], 1e-12);
  EXPECT_GT(o.duty[1], test_models()[1].positive.deadzone);
}

TEST(ModeManager, BucketLockOverlaysJointTeleop) {
  ModeManager m(test_models(), kArm, free_space());
  core::EstimatedState e0 = at(kMid);
  e0.omega[0] = 0.3;  // the boom is rising (estimated)
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e0, 0);
  in.control.command.axes = {0.6, 0.0, 0.0};  // boom up, bucket axis centred
  in.bucket_lock = true;
  ModeManagerOutput o = m.update(in);
  EXPECT_TRUE(o.bucket_locked);
  // The boom is duty-driven (open-loop joint teleop): the bucket is asked to follow its estimated
  // speed (Eq. 15's feedforward), not Eq. (9)'s prediction for the duty.
  EXPECT_NEAR(o.omega_unlimited[2], 0.3, 1e-9);
  EXPECT_NE(o.omega_unlimited[2], test_models()[0].velocity(kMid[0], o.duty[0]));
  EXPECT_GT(o.duty[2], 0.0);
  // Released: the bucket axis (centred) rules again.
  in.bucket_lock = false;
  in.control.time_ns = 10'000'000;
  o = m.update(in);
  EXPECT_FALSE(o.bucket_locked);
  EXPECT_EQ(o.duty[2], 0.0);
}

TEST(ModeManager, TheLockSwitchDoesNotOverrideADigOrGradesPlannedBucket) {
  // A dig or grade plans its bucket (the curl, the grade's locked rake): the operator's lock
  // switch must not take it over, whichever of the two runs.
  for (const ControllerKind kind : {ControllerKind::kDig, ControllerKind::kGrade}) {
    ModeManager m(test_models(), kArm, free_space());
    ModeManagerInput in = input(kind, at(kMid), 0);
    in.bucket_lock = true;
    const ModeManagerOutput o = m.update(in);
    EXPECT_FALSE(o.bucket_locked) << static_cast<int>(kind);
    EXPECT_FALSE(m.bucket_lock().locked());
  }
}

TEST(ModeManager, AStopReleasesTheLockAndAResumeRelocksAtTheNewAngle) {
  ModeManager m(test_models(), kArm, free_space());
  const core::EstimatedState e0 = at(kMid);
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e0, 0);
  in.bucket_lock = true;
  (void)m.update(in);
  in.motion_allowed = false;
  EXPECT_FALSE(m.update(in).bucket_locked);
  const core::JointVector moved(0.4, 1.3, 1.2);
  const core::EstimatedState e1 = at(moved);
  ModeManagerInput resume = input(ControllerKind::kJointTeleop, e1, 20'000'000);
  resume.bucket_lock = true;
  EXPECT_TRUE(m.update(resume).bucket_locked);
  EXPECT_DOUBLE_EQ(m.bucket_lock().locked_bucket_angle(), core::bucket_angle(moved));
}

TEST(ModeManager, TrajectoriesAreLoadedThenRun) {
  ModeManager m(test_models(), kArm, free_space());
  JointTrajectory bad;
  EXPECT_STREQ(m.load_trajectory(bad), "trajectory: no points or too many");
  JointTrajectory t;
  TrajectoryPoint p;
  p.time_s = 2.0;
  p.theta = kMid + core::JointVector(0.1, 0.1, 0.1);
  t.push(p);
  EXPECT_EQ(m.load_trajectory(t), nullptr);
  const core::EstimatedState e = at(kMid);
  ModeManagerOutput o = m.update(input(ControllerKind::kTrajectory, e, 0));
  o = m.update(input(ControllerKind::kTrajectory, e, 500'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kOk);
  EXPECT_STREQ(o.reason, "tracking");
  EXPECT_GT(o.duty[0], 0.0);
  EXPECT_GT(o.progress, 0.2);
}

TEST(ModeManager, ClosedLoopJointTeleopGoesThroughTheVelocityStage) {
  ModeManagerSettings s = free_space();
  s.joint_teleop_closed_loop = true;
  ModeManager m(test_models(), kArm, s);
  const core::EstimatedState e = at(kMid);
  ModeManagerInput in = input(ControllerKind::kJointTeleop, e, 0);
  in.control.command.axes = {0.0, 0.5, 0.0};
  const ModeManagerOutput o = m.update(in);
  const JointTeleop jt(test_models(), kArm, s.limits, s.joint_teleop);
  EXPECT_NEAR(o.omega_demand[1], test_models()[1].velocity(kMid[1], jt.linearised_duty(1, 0.5)), 1e-12);
  EXPECT_NEAR(o.duty[1], o.velocity.feedforward[1] + o.velocity.feedback[1], 1e-12);
}

}  // namespace
}  // namespace exc::control

namespace exc::control {
namespace {

// The lifecycle (controller.hpp): configured at construction, then exactly one controller active
// at a time, the outgoing one deactivated by the same switch that activates the incoming one.
TEST(ModeManagerLifecycle, TheSwitchDeactivatesTheOutgoingAndActivatesTheIncomingController) {
  ModeManager m(test_models(), kArm, free_space());
  EXPECT_EQ(m.lifecycle(ControllerKind::kNone), Lifecycle::kUnconfigured) << "no controller to configure";
  for (const ControllerEntry& e : kControllers) {
    if (e.kind != ControllerKind::kNone) {
      EXPECT_EQ(m.lifecycle(e.kind), Lifecycle::kInactive) << e.name;
    }
  }
  const core::EstimatedState est = at(kMid);
  std::int64_t t = 0;
  for (const ControllerEntry& a : kControllers) {
    for (const ControllerEntry& b : kControllers) {
      if (a.kind == ControllerKind::kNone || b.kind == ControllerKind::kNone || a.kind == b.kind) continue;
      (void)m.update(input(a.kind, est, t += 10'000'000));
      ASSERT_EQ(m.active(), a.kind) << a.name;
      EXPECT_EQ(m.lifecycle(a.kind), Lifecycle::kActive) << a.name;
      (void)m.update(input(b.kind, est, t += 10'000'000));
      EXPECT_EQ(m.active(), b.kind) << a.name << " -> " << b.name;
      EXPECT_EQ(m.lifecycle(b.kind), Lifecycle::kActive) << a.name << " -> " << b.name;
      for (const ControllerEntry& c : kControllers) {
        if (c.kind != b.kind && c.kind != ControllerKind::kNone) {
          EXPECT_EQ(m.lifecycle(c.kind), Lifecycle::kInactive)
              << a.name << " -> " << b.name << ": " << c.name;
        }
      }
      ModeManagerInput stop = input(b.kind, est, t += 10'000'000);
      stop.motion_allowed = false;
      (void)m.update(stop);
      EXPECT_EQ(m.active(), ControllerKind::kNone);
      EXPECT_EQ(m.lifecycle(b.kind), Lifecycle::kInactive) << "neutral deactivates " << b.name;
    }
  }
}

TEST(ModeManagerLifecycle, ARefusedConfigurationLeavesEveryCycleNeutral) {
  ModeManagerSettings s = free_space();
  s.cartesian.reanchor_period_s = 0.0;
  ModeManager m(test_models(), kArm, s);
  const core::EstimatedState est = at(kMid);
  (void)m.update(input(ControllerKind::kTrajectory, est, 0));
  EXPECT_EQ(m.active(), ControllerKind::kNone);
  EXPECT_EQ(m.lifecycle(ControllerKind::kTrajectory), Lifecycle::kInactive);
}

// Registration: one row per kind, from which the mode mapping, the names, the modes the supervisor
// may grant and the bucket-lock rule are read.
TEST(ModeManagerRegistry, EveryRowNamesItsKindModeAndRules) {
  std::uint32_t expected = 0;
  for (const ControllerEntry& e : kControllers) {
    EXPECT_STREQ(to_string(e.kind), e.name);
    if (e.mode == Mode::kNeutral) continue;
    EXPECT_EQ(controller_for(e.mode), e.kind) << e.name;
    expected |= 1u << static_cast<unsigned>(e.mode);
  }
  EXPECT_EQ(drivable_modes(), expected);
  EXPECT_EQ(drivable_modes() & (1u << static_cast<unsigned>(Mode::kNeutral)), 0u);
  for (Mode mode : {Mode::kJointTeleop, Mode::kCartesianTeleop, Mode::kTrajectory, Mode::kDig, Mode::kGrade,
                    Mode::kCalibrationSweep}) {
    EXPECT_NE(drivable_modes() & (1u << static_cast<unsigned>(mode)), 0u) << to_string(mode);
  }
  EXPECT_FALSE(kControllers[static_cast<std::size_t>(ControllerKind::kDig)].bucket_lock);
  EXPECT_TRUE(kControllers[static_cast<std::size_t>(ControllerKind::kTrajectory)].bucket_lock);
}

// The chain each controller declares: open-loop duty only where the controller says so.
TEST(ModeManagerRegistry, EachControllerDeclaresTheStagesItFeeds) {
  ModeManager m(test_models(), kArm, free_space());
  EXPECT_EQ(m.trajectory().output_chain(), ControlChain::kVelocityStage);
  EXPECT_EQ(m.cartesian().output_chain(), ControlChain::kVelocityStage);
  EXPECT_EQ(m.task().output_chain(), ControlChain::kVelocityStage);
  EXPECT_EQ(m.sweep().output_chain(), ControlChain::kDutyOrVelocity);
  // Joint teleop open loop: its duties pass the limits straight to the PWM stage.
  const core::EstimatedState est = at(kMid);
  ModeManagerInput in = input(ControllerKind::kJointTeleop, est, 0);
  in.control.command.axes = {0.5, 0.0, 0.0};
  const ModeManagerOutput o = m.update(in);
  EXPECT_EQ(o.status, ControllerStatus::kOk) << o.reason;
  EXPECT_NE(o.duty[0], 0.0);
}

// The boom's play inverse (gains.velocity_edge.boom.hysteresis) acts where the arm follows a plan
// (joint velocity, trajectory, dig, grade) and not in Cartesian teleop, where it doubled the
// rectangle's tip error on commissioned plants: there the duty is the stage's own.
TEST(ModeManager, TheBoomsPlayInverseIsOffInCartesianTeleopOnly) {
  ModeManagerSettings s;
  s.limits.workspace_enabled = false;
  s.joint_teleop.axis_deadband = 0.0;
  s.velocity.mode = VelocityControlMode::kFfPid;
  s.velocity.joint[0].edge.hysteresis = 0.04;
  core::EstimatedState e;
  e.theta = core::JointVector(0.2, 1.5, 0.9);
  e.omega = Eigen::Vector3d::Zero();
  e.valid = true;
  e.pose = core::forward_kinematics(core::ArmParameters{}, e.theta);
  ModeManagerInput in;
  in.motion_allowed = true;
  in.control.estimate = &e;
  in.control.dt_s = 0.01;
  {
    ModeManager m(testing::test_models(), core::ArmParameters{}, s);
    in.kind = ControllerKind::kCartesianTeleop;
    in.control.command.axes = {0.0, 1.0, 0.0};  // tip up: the boom opens from the centre
    const ModeManagerOutput o = m.update(in);
    ASSERT_GT(std::abs(o.velocity.duty[0]), 0.0);
    EXPECT_NEAR(o.velocity.duty[0], o.velocity.feedforward[0] + o.velocity.feedback[0], 1e-12)
        << "Cartesian teleop: no h/2 beyond the stage's duty";
  }
  {
    ModeManager m(testing::test_models(), core::ArmParameters{}, s);
    in.kind = ControllerKind::kJointVelocity;
    in.control.command.omega = {0.2, 0.0, 0.0};
    const ModeManagerOutput o = m.update(in);
    ASSERT_GT(o.velocity.duty[0], 0.0);
    EXPECT_NEAR(o.velocity.duty[0], o.velocity.feedforward[0] + o.velocity.feedback[0] + 0.02, 1e-12)
        << "joint velocity: the inverse sends h/2 beyond";
  }
}

}  // namespace
}  // namespace exc::control
