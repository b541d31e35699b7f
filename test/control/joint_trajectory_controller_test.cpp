// The joint trajectory controller of Eq. (13): interpolation, tolerances, abort, cancel.
#include "exc/control/joint_trajectory_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "exc/control/joint_velocity_controller.hpp"
#include "exc/control/reversal_guard.hpp"
#include "sim_joint.hpp"

namespace exc::control {
namespace {

using testing::SimArm;

const core::JointVector kStart(0.2, 1.5, 0.9);

TrajectoryPoint point(double t, const core::JointVector& th,
                      const Eigen::Vector3d& w = Eigen::Vector3d::Zero()) {
  TrajectoryPoint p;
  p.time_s = t;
  p.theta = th;
  p.omega = w;
  return p;
}

// From kStart (at t = 0) a smooth move of every joint over 4 s, through a via point.
JointTrajectory move(double scale = 1.0) {
  JointTrajectory t;
  t.push(point(0.0, kStart));
  t.push(point(2.0, kStart + scale * core::JointVector(0.15, 0.2, -0.3),
               scale * Eigen::Vector3d(0.1, 0.12, -0.2)));
  t.push(point(4.0, kStart + scale * core::JointVector(0.3, 0.35, -0.5)));
  return t;
}

core::EstimatedState at(const core::JointVector& theta) {
  core::EstimatedState e;
  e.theta = theta;
  e.valid = true;
  return e;
}

ControlInput input(const core::EstimatedState& e, std::int64_t t_ns, bool cancel = false,
                   bool bucket_locked = false) {
  ControlInput in;
  in.estimate = &e;
  in.time_ns = t_ns;
  in.dt_s = 0.01;
  in.command.cancel = cancel;
  in.command.bucket_locked = bucket_locked;
  return in;
}

TEST(JointTrajectory, CubicPassesThroughThePointsWithTheirVelocities) {
  const JointTrajectory t = move();
  core::JointVector th;
  Eigen::Vector3d w;
  t.sample(2.0, th, w);
  EXPECT_NEAR((th - t.points[1].theta).norm(), 0.0, 1e-12);
  EXPECT_NEAR((w - t.points[1].omega).norm(), 0.0, 1e-12);
  // Velocity is the derivative of position (central difference inside a segment).
  core::JointVector a, b;
  Eigen::Vector3d wa, wb;
  t.sample(1.0 - 1e-5, a, wa);
  t.sample(1.0 + 1e-5, b, wb);
  t.sample(1.0, th, w);
  EXPECT_NEAR(((b - a) / 2e-5 - w).norm(), 0.0, 1e-6);
  // After the end: the last point, at rest.
  t.sample(10.0, th, w);
  EXPECT_EQ(th, t.points[2].theta);
  EXPECT_EQ(w, Eigen::Vector3d::Zero());
}

TEST(JointTrajectory, QuinticMatchesAccelerationsToo) {
  JointTrajectory t = move();
  t.has_accel = true;
  t.points[1].accel = Eigen::Vector3d(0.05, -0.02, 0.1);
  core::JointVector th0, th1, th2;
  Eigen::Vector3d w0, w1, w2;
  const double h = 1e-4;
  t.sample(2.0 - h, th0, w0);
  t.sample(2.0 - 2 * h, th1, w1);
  EXPECT_NEAR(((w0 - w1) / h - t.points[1].accel).norm(), 0.0, 1e-3);
  t.sample(2.0 + h, th2, w2);
  EXPECT_NEAR(((th2 - th0) / (2 * h) - t.points[1].omega).norm(), 0.0, 1e-6);
}

TEST(JointTrajectory, ValidationNamesTheProblem) {
  JointTrajectory t = move();
  EXPECT_EQ(validate(t), nullptr);
  t.points[2].time_s = 2.0;
  EXPECT_STREQ(validate(t), "trajectory: point times must increase strictly");
  t = move();
  t.points[1].theta[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(validate(t), "trajectory: a non-finite time or value");
  EXPECT_STREQ(validate(JointTrajectory{}), "trajectory: no points or too many");
  JointTrajectory full;
  for (int i = 0; i < JointTrajectory::kCapacity; ++i) EXPECT_TRUE(full.push(point(i, kStart)));
  EXPECT_FALSE(full.push(point(1000, kStart)));
}

TEST(JointTrajectoryController, RefusesTrajectoriesOutsideTheLimits) {
  JointTrajectoryController c;
  JointTrajectory t = move();
  t.points[2].theta[1] = 3.0;  // beyond the stick's soft limit
  EXPECT_STREQ(c.set_trajectory(t), "trajectory: a point outside the soft joint limits");
  t = move();
  t.points[1].omega[2] = 5.0;
  EXPECT_STREQ(c.set_trajectory(t), "trajectory: a point faster than the joint speed limits");
}

TEST(JointTrajectoryController, WithoutATrajectoryItRefuses) {
  JointTrajectoryController c;
  const core::EstimatedState e = at(kStart);
  c.activate(e, 0);
  const ControlOutput o = c.update(input(e, 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kRefused);
  EXPECT_STREQ(o.reason, "no trajectory");
  EXPECT_EQ(o.omega, Eigen::Vector3d::Zero());
}

TEST(JointTrajectoryController, RefusesAStartAwayFromThePose) {
  JointTrajectoryController c;
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  const core::EstimatedState e = at(kStart + core::JointVector(0.3, 0, 0));
  c.activate(e, 0);
  const ControlOutput o = c.update(input(e, 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kRefused);
  EXPECT_STREQ(o.reason, "trajectory does not start at the current pose");
}

TEST(JointTrajectoryController, ALaterFirstPointStartsFromThePose) {
  JointTrajectoryController c;
  JointTrajectory t;
  t.push(point(2.0, kStart + core::JointVector(0.2, 0, 0)));
  ASSERT_EQ(c.set_trajectory(t), nullptr);
  const core::EstimatedState e = at(kStart);
  c.activate(e, 0);
  const ControlOutput o = c.update(input(e, 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kOk);
  EXPECT_NEAR((c.reference() - kStart).norm(), 0.0, 1e-3) << "the reference starts at the pose";
}

// The wire's waypoints carry positions only: monotone cubic velocities, zero at the ends and at a
// reversal, and the interpolant never leaves the waypoints' range (no overshoot past a limit).
TEST(JointTrajectory, DerivedVelocitiesAreMonotoneAndStopAtReversals) {
  JointTrajectory t;
  t.derive_velocities = true;
  t.push(point(0.0, kStart));
  t.push(point(1.0, kStart + core::JointVector(0.1, 0.3, 0.0)));
  t.push(point(1.5, kStart + core::JointVector(0.4, 0.4, 0.0)));  // boom speeds up, stick slows
  t.push(point(3.0, kStart + core::JointVector(0.0, 0.5, 0.0)));  // the boom comes back
  derive_velocities(t);
  EXPECT_EQ(t.points[0].omega, Eigen::Vector3d::Zero());
  EXPECT_EQ(t.points[3].omega, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(t.points[2].omega[0], 0.0) << "the boom turns back at point 2";
  EXPECT_GT(t.points[1].omega[0], 0.0);
  EXPECT_GT(t.points[1].omega[1], 0.0);
  EXPECT_DOUBLE_EQ(t.points[1].omega[2], 0.0) << "a joint standing still stays still";
  // Fritsch-Carlson: at most three times the smaller neighbouring slope.
  EXPECT_LE(t.points[1].omega[0], 3.0 * 0.1 + 1e-12);
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i <= 300; ++i) {
    core::JointVector th;
    Eigen::Vector3d w;
    t.sample(i * 0.01, th, w);
    lo = std::min(lo, th[0] - kStart[0]);
    hi = std::max(hi, th[0] - kStart[0]);
  }
  EXPECT_GE(lo, -1e-12);
  EXPECT_LE(hi, 0.4 + 1e-12) << "overshoot past the highest waypoint";
}

TEST(JointTrajectory, PeakSpeedIsTheCubicsMaximumBetweenThePoints) {
  JointTrajectory t;
  t.push(point(0.0, kStart));
  t.push(point(2.0, kStart + core::JointVector(0.3, 0.0, -0.6)));
  // Rest to rest in h: the cubic's peak is 1.5 times the mean speed, at the middle.
  const Eigen::Vector3d peak = peak_speed(t);
  EXPECT_NEAR(peak[0], 1.5 * 0.15, 1e-12);
  EXPECT_NEAR(peak[1], 0.0, 1e-12);
  EXPECT_NEAR(peak[2], 1.5 * 0.3, 1e-12);
  double sampled = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    core::JointVector th;
    Eigen::Vector3d w;
    t.sample(i * 1e-3, th, w);
    sampled = std::max(sampled, std::abs(w[2]));
  }
  EXPECT_NEAR(sampled, peak[2], 1e-6);
}

TEST(JointTrajectoryController, AWaypointTrajectoryTooFastFromThePoseIsNotReachable) {
  JointTrajectoryController c;
  JointTrajectory t;
  t.derive_velocities = true;
  t.push(point(0.5, kStart + core::JointVector(0.0, 0.0, 0.8)));  // 0.8 rad in 0.5 s: 2.4 rad/s peak
  const core::JointVector pose = kStart;
  EXPECT_STREQ(c.set_trajectory(t, &pose), "trajectory: not reachable: faster than the joint speed limits");
  t.points[0].time_s = 1.0;  // 1.2 rad/s peak: within the bucket's 2 rad/s
  EXPECT_EQ(c.set_trajectory(t, &pose), nullptr);
  // A refused load leaves the accepted one in place.
  JointTrajectory bad = t;
  bad.points[0].time_s = 0.2;
  EXPECT_NE(c.set_trajectory(bad, &pose), nullptr);
  const core::EstimatedState e = at(kStart);
  c.activate(e, 0);
  const ControlOutput o = c.update(input(e, 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kOk) << o.reason;
}

TEST(JointTrajectoryController, Eq13IsThePlannedVelocityPlusPositionFeedback) {
  TrajectorySettings s;
  s.feedforward_lead_s = 0.0;  // Eq. (13) as printed
  s.feedback_delay_s = 0.0;
  JointTrajectoryController c(s);
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  c.activate(at(kStart), 0);
  // 1 s in, the arm is 0.02 rad behind on the stick.
  JointTrajectory t = move();
  core::JointVector th;
  Eigen::Vector3d w;
  t.sample(1.0, th, w);
  const core::EstimatedState e = at(th - core::JointVector(0, 0.02, 0));
  const ControlOutput o = c.update(input(e, 1'000'000'000));
  EXPECT_NEAR(o.omega[0], w[0], 1e-12);
  EXPECT_NEAR(o.omega[1], w[1] + s.position[1].kp * 0.02 + s.position[1].ki * 0.02 * 0.01, 1e-12);
  EXPECT_EQ(o.status, ControllerStatus::kOk);
}

TEST(JointTrajectoryController, TheFeedforwardLeadsAndTheFeedbackWaitsForTheEstimate) {
  // feedforward_lead_s: the planned velocity of t + lead; feedback_delay_s: the position error
  // against theta_d(t - delay), so an arm exactly `delay` behind its reference gets no correction.
  TrajectorySettings s;
  s.feedforward_lead_s = 0.1;
  s.feedback_delay_s = 0.05;
  JointTrajectoryController c(s);
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  c.activate(at(kStart), 0);
  const JointTrajectory t = move();
  core::JointVector th_now, th_back, th_unused;
  Eigen::Vector3d w_now, w_ahead, w_unused;
  t.sample(1.0, th_now, w_now);
  t.sample(1.1, th_unused, w_ahead);
  t.sample(0.95, th_back, w_unused);
  ASSERT_GT((w_ahead - w_now).cwiseAbs().maxCoeff(), 1e-3) << "the test needs a changing velocity";
  const ControlOutput o = c.update(input(at(th_back), 1'000'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kOk);
  EXPECT_NEAR((o.omega - w_ahead).cwiseAbs().maxCoeff(), 0.0, 1e-12);
  // The tolerances are still judged against the reference of now.
  EXPECT_NEAR((c.reference() - th_now).norm(), 0.0, 1e-12);
  // Out-of-range settings are refused with the name of the field.
  TrajectorySettings bad;
  bad.feedforward_lead_s = -0.1;
  EXPECT_STREQ(validate(bad), "trajectory: feedforward_lead_s in [0, 1]");
  bad = TrajectorySettings{};
  bad.feedback_delay_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(validate(bad), "trajectory: feedback_delay_s in [0, 1]");
}

TEST(ReversalGuard, AJointAheadOfAMovingReferenceMayStopButNotReverse) {
  const core::PidGains g{4.0, 0.1, 0.0, -0.5, 0.5, core::AntiWindup::kConditionalIntegration, 0.0};
  // Moving up at 0.1 rad/s, 0.02 rad ahead (error < 0), reached in 0.2 s < 0.5 s: the correction
  // may cancel the plan (>= -0.1) but not exceed it.
  core::PidGains h = hold_not_reverse(g, 0.1, -0.02, 0.5);
  EXPECT_DOUBLE_EQ(h.output_min, -0.1);
  EXPECT_DOUBLE_EQ(h.output_max, 0.5);
  // Mirrored for a joint moving down.
  h = hold_not_reverse(g, -0.1, 0.02, 0.5);
  EXPECT_DOUBLE_EQ(h.output_min, -0.5);
  EXPECT_DOUBLE_EQ(h.output_max, 0.1);
  // Unchanged: further ahead than the wait covers (0.06 > 0.1 * 0.5), off, a joint at rest in the
  // plan, a non-finite input.
  for (const core::PidGains& u :
       {hold_not_reverse(g, 0.1, -0.06, 0.5), hold_not_reverse(g, 0.1, -0.02, 0.0),
        hold_not_reverse(g, 0.0, -0.02, 0.5), hold_not_reverse(g, 0.1, std::nan(""), 0.5)}) {
    EXPECT_DOUBLE_EQ(u.output_min, -0.5);
    EXPECT_DOUBLE_EQ(u.output_max, 0.5);
  }
  // A plan faster than the clamp leaves it as it was (the clamp is tighter already).
  h = hold_not_reverse(g, 0.8, -0.02, 0.5);
  EXPECT_DOUBLE_EQ(h.output_min, -0.5);
}

TEST(JointTrajectoryController, AJointAheadOfItsMovingReferenceWaitsForItInsteadOfReversing) {
  TrajectorySettings s;
  s.feedforward_lead_s = 0.0;
  s.feedback_delay_s = 0.0;
  for (core::PidGains& g : s.position) g.kp = 10.0;  // a P term that would reverse the stick
  const JointTrajectory t = move();
  core::JointVector th;
  Eigen::Vector3d w;
  t.sample(1.0, th, w);
  ASSERT_GT(w[1], 0.06) << "the test needs the stick moving up";
  const double ahead = 0.02;  // reached by the reference in 0.02 / w[1] < reversal_wait_s
  const core::EstimatedState e = at(th + core::JointVector(0, ahead, 0));
  {
    TrajectorySettings plain = s;
    plain.reversal_wait_s = 0.0;  // Eq. (13) as printed: driven back
    JointTrajectoryController c(plain);
    ASSERT_EQ(c.set_trajectory(move()), nullptr);
    c.activate(at(kStart), 0);
    EXPECT_LT(c.update(input(e, 1'000'000'000)).omega[1], -0.05);
  }
  JointTrajectoryController c(s);
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  c.activate(at(kStart), 0);
  const ControlOutput o = c.update(input(e, 1'000'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kOk);
  EXPECT_EQ(o.omega[1], 0.0);            // stopped, waiting: not reversed
  EXPECT_NEAR(o.omega[0], w[0], 1e-12);  // the other joints, on their reference, as planned
  // Held for 0.2 s at the same lead, the integral is frozen: once the reference has caught up
  // the demand is the plan's, with nothing wound up.
  std::int64_t t_ns = 1'000'000'000;
  for (int i = 0; i < 20; ++i) {
    t_ns += 10'000'000;
    t.sample(static_cast<double>(t_ns) * 1e-9, th, w);
    EXPECT_EQ(c.update(input(at(th + core::JointVector(0, ahead, 0)), t_ns)).omega[1], 0.0);
  }
  t_ns += 10'000'000;
  t.sample(static_cast<double>(t_ns) * 1e-9, th, w);
  EXPECT_NEAR(c.update(input(at(th), t_ns)).omega[1], w[1], 1e-12);
  // Further ahead than the wait covers, it is driven back (Eq. 13).
  const double far = w[1] * s.reversal_wait_s + 0.01;
  ASSERT_LT(far, s.tolerances.path_rad[1]);
  t_ns += 10'000'000;
  t.sample(static_cast<double>(t_ns) * 1e-9, th, w);
  EXPECT_LT(c.update(input(at(th + core::JointVector(0, far, 0)), t_ns)).omega[1], 0.0);
  TrajectorySettings bad;
  bad.reversal_wait_s = -1.0;
  EXPECT_STREQ(validate(bad), "trajectory: reversal_wait_s in [0, 10]");
}

// Closed loop: trajectory -> FF-PID velocity stage -> simulated arm.
struct RunResult {
  ControllerStatus status = ControllerStatus::kOk;
  const char* reason = "";
  double max_path_error = 0.0;
  double max_decel = 0.0;
  int cycles = 0;
  Eigen::Vector3d omega_at_cancel = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_demand = Eigen::Vector3d::Ones();
};

RunResult run(JointTrajectoryController& c, SimArm& arm, int max_cycles, int cancel_at = -1,
              bool bucket_locked = false) {
  JointVelocityController vel(testing::test_models(), JointVelocitySettings{});
  c.activate(arm.estimate(), arm.time_ns());
  RunResult r;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  for (int i = 0; i < max_cycles; ++i) {
    const core::EstimatedState e = arm.estimate();
    const ControlOutput o =
        c.update(input(e, arm.time_ns() + 10'000'000, i >= cancel_at && cancel_at >= 0, bucket_locked));
    if (i == cancel_at) r.omega_at_cancel = prev;
    if (cancel_at >= 0 && i >= cancel_at) {
      r.max_decel = std::max(r.max_decel, ((o.omega - prev).cwiseAbs().array() / 0.01).maxCoeff());
    }
    prev = o.omega;
    r.last_demand = o.omega;
    if (o.status == ControllerStatus::kOk) {
      r.max_path_error = std::max(r.max_path_error, (c.reference() - e.theta).cwiseAbs().maxCoeff());
    }
    const JointVelocityResult d = vel.update(o.omega, e.theta, e.omega, 0.01);
    arm.step(d.duty, 0.01);
    r.status = o.status;
    r.reason = o.reason;
    r.cycles = i + 1;
    if (o.status != ControllerStatus::kOk) break;
  }
  return r;
}

TEST(JointTrajectoryController, TracksATrajectoryInsideItsTolerancesAndFinishes) {
  JointTrajectoryController c;
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  SimArm arm(kStart);
  const RunResult r = run(c, arm, 700);
  EXPECT_EQ(r.status, ControllerStatus::kFinished);
  EXPECT_STREQ(r.reason, "goal reached");
  EXPECT_LT(r.max_path_error, 0.03);
  EXPECT_LT((arm.theta() - move().points[2].theta).cwiseAbs().maxCoeff(), 0.03);
  EXPECT_EQ(r.last_demand, Eigen::Vector3d::Zero()) << "holding: zero demand";
}

TEST(JointTrajectoryController, AJammedJointAbortsWithTheReasonAndHolds) {
  JointTrajectoryController c;
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  SimArm arm(kStart);
  arm.params(1).stuck = true;
  const RunResult r = run(c, arm, 700);
  EXPECT_EQ(r.status, ControllerStatus::kToleranceViolated);
  EXPECT_STREQ(r.reason, "path tolerance violated: stick");
  EXPECT_EQ(r.last_demand, Eigen::Vector3d::Zero());
  // It stays aborted: the next cycles hold with the same reason.
  const core::EstimatedState e = arm.estimate();
  const ControlOutput o = c.update(input(e, arm.time_ns() + 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kToleranceViolated);
  EXPECT_EQ(o.omega, Eigen::Vector3d::Zero());
}

TEST(JointTrajectoryController, UnderTheBucketLockTheBucketIsNotJudged) {
  // The bucket-lock overlay (Eq. 15) drives the bucket instead of the trajectory: a bucket that does
  // not follow its path is the lock's doing, not a tracking failure. Boom and stick still are.
  for (const bool locked : {false, true}) {
    JointTrajectoryController c;
    ASSERT_EQ(c.set_trajectory(move()), nullptr);
    SimArm arm(kStart);
    arm.params(2).stuck = true;  // the bucket stays where it is, as a lock holding its angle would
    const RunResult r = run(c, arm, 700, -1, locked);
    if (locked) {
      EXPECT_EQ(r.status, ControllerStatus::kFinished) << r.reason;
      EXPECT_STREQ(r.reason, "goal reached");
    } else {
      EXPECT_EQ(r.status, ControllerStatus::kToleranceViolated);
      EXPECT_STREQ(r.reason, "path tolerance violated: bucket");
    }
  }
  // A jammed stick is still a violation with the lock on.
  JointTrajectoryController c;
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  SimArm arm(kStart);
  arm.params(1).stuck = true;
  EXPECT_STREQ(run(c, arm, 700, -1, true).reason, "path tolerance violated: stick");
}

TEST(JointTrajectoryController, AGoalNotReachedInTimeIsAViolation) {
  TrajectorySettings s;
  s.tolerances.path_rad = {1.0, 1.0, 1.0};     // a slow joint is tolerated on the way ...
  s.tolerances.goal_rad = {1e-4, 1e-4, 1e-4};  // ... but this goal is too tight to reach
  s.tolerances.goal_time_s = 0.3;
  JointTrajectoryController c(s);
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  SimArm arm(kStart);
  const RunResult r = run(c, arm, 700);
  EXPECT_EQ(r.status, ControllerStatus::kToleranceViolated);
  EXPECT_STREQ(r.reason, "goal tolerance not reached within the goal time tolerance");
  EXPECT_NEAR(r.cycles * 0.01, 4.3, 0.02);
}

TEST(JointTrajectoryController, ACancelDeceleratesWithinTheLimitsToRest) {
  TrajectorySettings s;
  JointTrajectoryController c(s);
  ASSERT_EQ(c.set_trajectory(move(2.0)), nullptr);  // faster: something to brake
  SimArm arm(kStart);
  const RunResult r = run(c, arm, 700, 150);
  EXPECT_EQ(r.status, ControllerStatus::kFinished);
  EXPECT_STREQ(r.reason, "cancelled: at rest");
  EXPECT_GT(r.omega_at_cancel.cwiseAbs().maxCoeff(), 0.1) << "it was moving";
  EXPECT_LE(r.max_decel, s.max_decel_rad_s2.maxCoeff() + 1e-9);
  EXPECT_GT(r.cycles, 152) << "a ramp, not a stop";
  EXPECT_EQ(r.last_demand, Eigen::Vector3d::Zero());
}

TEST(JointTrajectoryController, AReactivationDoesNotReplayTheOldTrajectory) {
  JointTrajectoryController c;
  ASSERT_EQ(c.set_trajectory(move()), nullptr);
  SimArm arm(kStart);
  (void)run(c, arm, 700);
  c.activate(arm.estimate(), arm.time_ns());
  const core::EstimatedState e = arm.estimate();
  EXPECT_EQ(c.update(input(e, arm.time_ns() + 10'000'000)).status, ControllerStatus::kRefused);
}

}  // namespace
}  // namespace exc::control
