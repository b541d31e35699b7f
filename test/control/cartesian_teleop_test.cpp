// Cartesian teleoperation (Eq. 14) and bucket locking (Eq. 15).
#include "exc/control/cartesian_teleop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

#include "exc/control/joint_velocity_controller.hpp"
#include "sim_joint.hpp"

namespace exc::control {
namespace {

using testing::SimArm;

const core::ArmParameters kArm{};
const core::JointVector kMid(0.2, 1.5, 0.9);

core::EstimatedState at(const core::JointVector& theta) {
  core::EstimatedState e;
  e.theta = theta;
  e.valid = true;
  return e;
}

ControlInput task(const core::EstimatedState& e, const Eigen::Vector3d& v, std::int64_t t_ns) {
  ControlInput in;
  in.estimate = &e;
  in.command.task_velocity = v;
  in.time_ns = t_ns;
  in.dt_s = 0.01;
  return in;
}

CartesianTeleopSettings direct() {
  CartesianTeleopSettings s;
  s.from_axes = false;
  return s;
}

TEST(CartesianTeleop, AwayFromSingularitiesTheTipMovesAsCommanded) {
  CartesianTeleopController c(kArm, direct());
  const core::EstimatedState e = at(kMid);
  c.activate(e, 0);
  const Eigen::Vector3d v(0.3, -0.2, 0.1);
  const ControlOutput o = c.update(task(e, v, 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kOk);
  EXPECT_STREQ(o.reason, "tracking");
  // First cycle: reference = pose, so omega' = omega_d and J omega_d = v (Eq. 4).
  EXPECT_NEAR((core::task_velocity(kArm, kMid, o.omega) - v).norm(), 0.0, 1e-9);
}

TEST(CartesianTeleop, AxesScaleToTheFullScaleTaskVelocity) {
  CartesianTeleopSettings s;
  s.axis_deadband = 0.0;
  CartesianTeleopController c(kArm, s);
  const core::EstimatedState e = at(kMid);
  c.activate(e, 0);
  ControlInput in = task(e, Eigen::Vector3d::Zero(), 10'000'000);
  in.command.axes = {1.0, -0.5, 0.0};
  const ControlOutput o = c.update(in);
  const Eigen::Vector3d v(s.max_task_velocity[0], -0.5 * s.max_task_velocity[1], 0.0);
  EXPECT_NEAR((core::task_velocity(kArm, kMid, o.omega) - v).norm(), 0.0, 1e-9);
}

TEST(CartesianTeleop, ZeroCommandIsIdleWithZeroDemand) {
  CartesianTeleopController c(kArm, direct());
  const core::EstimatedState e = at(kMid);
  c.activate(e, 0);
  const ControlOutput o = c.update(task(e, Eigen::Vector3d::Zero(), 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kIdle);
  EXPECT_EQ(o.omega, Eigen::Vector3d::Zero());
}

TEST(CartesianTeleop, ApproachingTheStretchedArmSlowsSmoothlyInsteadOfStopping) {
  // theta_2 -> pi: the undamped inverse refuses there; the damped one keeps joint speeds bounded,
  // shrinks them smoothly and never to zero for a reachable command.
  CartesianTeleopSettings s = direct();
  s.joints.upper[1] = 3.3;                 // this test is about the singularity, not the stick's limit
  const Eigen::Vector3d v(0.3, 0.0, 0.0);  // outwards: towards the stretched arm
  double prev_norm = 0.0;
  double max_norm = 0.0;
  for (int i = 0; i <= 40; ++i) {
    const double t2 = std::numbers::pi - 0.5 + i * (0.5 / 40);
    const Eigen::Vector3d w = damped_joint_velocity(kArm, core::JointVector(0.2, t2, 0.9), v,
                                                    s.singular_threshold, s.damping_max_m);
    ASSERT_TRUE(w.allFinite());
    max_norm = std::max(max_norm, w.norm());
    if (i > 0) {
      EXPECT_LT(std::abs(w.norm() - prev_norm), 0.1) << "no jump at theta_2 = " << t2;
    }
    prev_norm = w.norm();
  }
  EXPECT_LT(max_norm, 2.0) << "bounded joint speeds";
  // At the singular pose itself the tip can still move along the arm's tangent.
  const Eigen::Vector3d tangent =
      damped_joint_velocity(kArm, core::JointVector(0.2, std::numbers::pi, 0.9),
                            Eigen::Vector3d(0.0, 0.3, 0.0), s.singular_threshold, s.damping_max_m);
  EXPECT_GT(tangent.norm(), 0.01);
  CartesianTeleopController c(kArm, s);
  const core::EstimatedState e = at(core::JointVector(0.2, std::numbers::pi - 0.05, 0.9));
  c.activate(e, 0);
  EXPECT_STREQ(c.update(task(e, v, 10'000'000)).reason, "slowed near a singular pose");
}

TEST(CartesianTeleop, NearAJointLimitTheWholeMotionSlowsKeepingItsDirection) {
  const CartesianTeleopSettings s = direct();
  CartesianTeleopController c(kArm, s);
  const Eigen::Vector3d v(0.0, 0.3, 0.0);  // up: the boom rises towards its upper limit
  const core::EstimatedState free_e = at(kMid);
  c.activate(free_e, 0);
  const Eigen::Vector3d free_w = c.update(task(free_e, v, 10'000'000)).omega;
  ASSERT_GT(free_w[0], 0.0);
  core::JointVector near = kMid;
  near[0] = s.joints.upper[0] - 0.3 * s.limit_band_rad;
  const core::EstimatedState e = at(near);
  c.activate(e, 0);
  const ControlOutput o = c.update(task(e, v, 10'000'000));
  EXPECT_STREQ(o.reason, "slowed near a joint limit");
  const Eigen::Vector3d unslowed =
      damped_joint_velocity(kArm, near, v, s.singular_threshold, s.damping_max_m);
  const double f = o.omega.norm() / unslowed.norm();
  EXPECT_GT(f, s.limit_floor - 1e-9);
  EXPECT_LT(f, 1.0);
  EXPECT_NEAR(o.omega.normalized().dot(unslowed.normalized()), 1.0, 1e-9) << "same direction";
}

TEST(CartesianTeleop, TheReferenceIsReanchoredEveryPeriod) {
  // A stick that does not move: the reference runs away from the pose (Eq. 14's accumulated
  // error) until j = t re-anchors it, every reanchor_period_s. reanchor_keep = 0: the paper's j = t.
  CartesianTeleopSettings s = direct();
  s.reanchor_period_s = 0.5;
  s.reanchor_keep.setZero();
  CartesianTeleopController c(kArm, s);
  const core::EstimatedState e = at(kMid);  // the arm stays put
  c.activate(e, 0);
  const Eigen::Vector3d v(0.2, 0.0, 0.0);
  double max_err = 0.0;
  std::int64_t t = 0;
  for (int i = 1; i <= 200; ++i) {  // 2 s
    t = i * 10'000'000LL;
    (void)c.update(task(e, v, t));
    const double err = (c.reference() - kMid).cwiseAbs().maxCoeff();
    max_err = std::max(max_err, err);
    if (i % 50 == 0) {
      EXPECT_EQ(c.reference(), kMid) << "re-anchored at " << i * 0.01 << " s";
    }
  }
  EXPECT_EQ(c.reanchor_count(), 4);
  const double per_period = c.omega_desired().cwiseAbs().maxCoeff() * 0.5;
  EXPECT_LE(max_err, per_period + 1e-9) << "the error never exceeds one period's worth";
  EXPECT_GT(max_err, 0.5 * per_period);
}

TEST(CartesianTeleop, AReanchoringKeepsTheTaskErrorUpToTheBound) {
  // The same stalled arm with the default reanchor_keep: at each re-anchoring the reference
  // comes back to the pose plus the task error, bounded by reanchor_keep, not to the pose alone.
  CartesianTeleopSettings s = direct();
  s.reanchor_period_s = 0.5;
  s.reanchor_keep = Eigen::Vector3d(0.05, 0.05, 0.05);
  CartesianTeleopController c(kArm, s);
  const core::EstimatedState e = at(kMid);
  c.activate(e, 0);
  const Eigen::Vector3d v(0.2, 0.0, 0.0);  // 0.1 m per period: more than the bound
  const Eigen::Vector2d g0 = core::stick_end_position(kArm, kMid);
  for (int i = 1; i <= 200; ++i) {
    (void)c.update(task(e, v, i * 10'000'000LL));
    if (i % 50 == 0) {
      // The task reference: 5 cm ahead of the stalled tip in x (the bound), nothing in z / Theta.
      EXPECT_NEAR(c.task_reference().x() - g0.x(), 0.05, 1e-9) << "at " << i * 0.01 << " s";
      EXPECT_NEAR(c.task_reference().y() - g0.y(), 0.0, 1e-9);
      EXPECT_NEAR(c.task_reference().z() - core::bucket_angle(kMid), 0.0, 1e-9);
      // The joint reference: the damped inverse of that error, so its tip is ~5 cm ahead too.
      const Eigen::Vector2d g = core::stick_end_position(kArm, c.reference());
      EXPECT_NEAR(g.x() - g0.x(), 0.05, 0.005);
      EXPECT_NEAR(g.y() - g0.y(), 0.0, 0.005);
    }
  }
  EXPECT_EQ(c.reanchor_count(), 4);
  // Letting go re-anchors at the pose itself: nothing is kept.
  (void)c.update(task(e, Eigen::Vector3d::Zero(), 201 * 10'000'000LL));
  EXPECT_EQ(c.reference(), kMid);
  EXPECT_NEAR((c.task_reference().head<2>() - g0).norm(), 0.0, 1e-12);
}

// A Cartesian line at 0.2 m/s on the simulated arm with every joint 20 % slower than the model:
// the end point's shortfall [m] (the tip's distance to where the integrated command put it).
double slow_arm_line_shortfall(const Eigen::Vector3d& keep) {
  CartesianTeleopSettings s = direct();
  s.reanchor_keep = keep;
  CartesianTeleopController c(kArm, s);
  JointVelocityController vel(testing::test_models(), JointVelocitySettings{});
  std::array<testing::SimJointParams, 3> p{};
  for (auto& j : p) j.gain = 0.68;  // 0.85 * 0.8
  SimArm arm(kMid, p);
  c.activate(arm.estimate(), arm.time_ns());
  const Eigen::Vector2d g0 = core::stick_end_position(kArm, kMid);
  for (int i = 0; i < 300; ++i) {
    const core::EstimatedState e = arm.estimate();
    const ControlOutput o = c.update(task(e, Eigen::Vector3d(0.2, 0.0, 0.0), arm.time_ns() + 10'000'000));
    const JointVelocityResult d = vel.update(o.omega, e.theta, e.omega, 0.01);
    arm.step(d.duty, 0.01);
  }
  const Eigen::Vector2d g = core::stick_end_position(kArm, arm.theta());
  return (g - (g0 + Eigen::Vector2d(0.6, 0.0))).norm();
}

TEST(CartesianTeleop, KeepingTheErrorAtReanchoringsStopsTheDriftOfASlowArm) {
  // With j = t (keep 0) every re-anchoring accepts the error of that moment for good; keeping it
  // lets the position feedback remove it. Judged by the simulated arm's true pose.
  const double paper = slow_arm_line_shortfall(Eigen::Vector3d::Zero());
  const double kept = slow_arm_line_shortfall(Eigen::Vector3d(0.05, 0.05, 0.05));
  std::printf("cartesian line on a 20 %% slow arm, end point shortfall: %.4f m with j = t, %.4f m kept\n",
              paper, kept);
  // What remains kept is the lag of a 20 % slow joint behind a 0.2 m/s reference under kp 2.5
  // (0.04 / 2.5 = 0.016 m) plus the valve delay's share; j = t adds one period's shortfall each time.
  EXPECT_LT(kept, 0.7 * paper);
  EXPECT_LT(kept, 0.025);
}

TEST(CartesianTeleop, ClosedLoopLineKeepsTheTipOnIt) {
  // A horizontal line at 0.2 m/s for 3 s through the FF-PID stage on the simulated arm.
  CartesianTeleopController c(kArm, direct());
  JointVelocityController vel(testing::test_models(), JointVelocitySettings{});
  SimArm arm(kMid);
  c.activate(arm.estimate(), arm.time_ns());
  const double z0 = core::stick_end_position(kArm, kMid).y();
  double max_dz = 0.0;
  for (int i = 0; i < 300; ++i) {
    const core::EstimatedState e = arm.estimate();
    const ControlOutput o = c.update(task(e, Eigen::Vector3d(0.2, 0.0, 0.0), arm.time_ns() + 10'000'000));
    const JointVelocityResult d = vel.update(o.omega, e.theta, e.omega, 0.01);
    arm.step(d.duty, 0.01);
    max_dz = std::max(max_dz, std::abs(core::stick_end_position(kArm, arm.theta()).y() - z0));
  }
  const double dx =
      core::stick_end_position(kArm, arm.theta()).x() - core::stick_end_position(kArm, kMid).x();
  std::printf("cartesian line at 0.2 m/s: max |dz| %.4f m, dx %.4f m\n", max_dz, dx);
  EXPECT_NEAR(dx, 0.6, 0.1);
  EXPECT_LT(max_dz, 0.05);
}

// ---- bucket lock, Eq. (15) --------------------------------------------------------------------

TEST(CartesianTeleop, WithReversalWaitAJointAheadOfTheReferenceStopsInsteadOfReversing) {
  const Eigen::Vector3d v(0.3, 0.0, 0.0);
  const auto demand_when_ahead = [&](double wait_s, int* joint) {
    CartesianTeleopSettings s = direct();
    s.reversal_wait_s = wait_s;
    for (core::PidGains& g : s.position)
      g = {20.0, 0.0, 0.0, -1.0, 1.0, core::AntiWindup::kConditionalIntegration, 0.0};
    CartesianTeleopController c(kArm, s);
    c.activate(at(kMid), 0);
    const core::EstimatedState e0 = at(kMid);
    const Eigen::Vector3d w = c.update(task(e0, v, 10'000'000)).omega;
    int j = 0;
    w.cwiseAbs().maxCoeff(&j);
    *joint = j;
    // The joint has run 0.02 rad ahead of its reference (reached in < wait_s at |w|).
    core::JointVector ahead = kMid;
    ahead[j] += std::copysign(0.02, w[j]);
    EXPECT_GT(std::abs(w[j]) * 0.5, 0.03) << "the test needs a joint that is moving";
    const ControlOutput o = c.update(task(at(ahead), v, 20'000'000));
    return std::make_pair(o.omega[j], w[j]);
  };
  int j = 0;
  const auto [plain, w_plain] = demand_when_ahead(0.0, &j);
  EXPECT_LT(plain * w_plain, 0.0) << "Eq. (14) as printed drives joint " << j << " back";
  const auto [held, w_held] = demand_when_ahead(0.5, &j);
  EXPECT_EQ(held, 0.0) << "joint " << j << " waits for its reference, planned " << w_held;
  CartesianTeleopSettings bad = direct();
  bad.reversal_wait_s = 11.0;
  EXPECT_STREQ(validate(bad), "cartesian teleop: reversal_wait_s in [0, 10]");
  EXPECT_EQ(CartesianTeleopSettings{}.reversal_wait_s, 0.0);  // off by default (measured: docs/CONTROL.md)
}

TEST(BucketLock, TheTargetKeepsTheBucketAngleToTheHorizontal) {
  BucketLock lock;
  lock.lock(kMid);
  const double locked = core::bucket_angle(kMid);
  EXPECT_DOUBLE_EQ(lock.locked_bucket_angle(), locked);
  core::JointVector moved(0.5, 1.2, 0.0);
  moved[2] = lock.target(moved);
  EXPECT_NEAR(core::bucket_angle(moved), locked, 1e-12);
}

TEST(BucketLock, OnTargetTheDemandIsTheFeedforward) {
  BucketLock lock;
  lock.lock(kMid);
  EXPECT_NEAR(lock.update(kMid, 0.2, -0.05, 0.01), 0.15, 1e-12);  // omega_bo + omega_st
  BucketLockSettings s;
  s.feedforward = false;
  BucketLock fb_only(s);
  fb_only.lock(kMid);
  EXPECT_EQ(fb_only.update(kMid, 0.2, -0.05, 0.01), 0.0);
  BucketLock unlocked;
  EXPECT_EQ(unlocked.update(kMid, 0.2, -0.05, 0.01), 0.0);
}

TEST(BucketLock, ARelockTakesTheCurrentAngle) {
  BucketLock lock;
  lock.lock(kMid);
  const core::JointVector other(0.4, 1.3, 1.4);
  lock.lock(other);
  EXPECT_DOUBLE_EQ(lock.locked_bucket_angle(), core::bucket_angle(other));
}

double lock_run(bool feedforward, double speed) {
  // Boom up and stick in at `speed` (joint teleop-like velocity demands), bucket under the lock.
  BucketLockSettings s;
  s.feedforward = feedforward;
  BucketLock lock(s);
  JointVelocityController vel(testing::test_models(), JointVelocitySettings{});
  SimArm arm(kMid);
  lock.lock(arm.theta());
  const double locked = core::bucket_angle(arm.theta());
  double sum = 0.0;
  for (int i = 0; i < 300; ++i) {
    const core::EstimatedState e = arm.estimate();
    const double wbo = speed * 0.5, wst = -speed;
    const double wbu = lock.update(e.theta, wbo, wst, 0.01);
    const JointVelocityResult d = vel.update(Eigen::Vector3d(wbo, wst, wbu), e.theta, e.omega, 0.01);
    arm.step(d.duty, 0.01);
    sum += std::abs(core::bucket_angle(arm.theta()) - locked);
  }
  return sum / 300 * 180.0 / std::numbers::pi;
}

TEST(BucketLock, ClosedLoopTheFeedforwardHoldsTheBucketBetter) {
  const double with = lock_run(true, 0.3);
  const double without = lock_run(false, 0.3);
  std::printf("bucket lock, mean |Theta error| at 0.3 rad/s: %.3f deg with feedforward, %.3f deg without\n",
              with, without);
  EXPECT_LT(with, without);
  EXPECT_LT(with, 1.5);
}

}  // namespace
}  // namespace exc::control
