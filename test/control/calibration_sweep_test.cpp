// The calibration sweep controller: constant duty on one joint, neutral on the others, a stop at
// theta_stop, the reversing margin before the soft limit, cancel, stall, refused parameters.
#include "exc/control/calibration_sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string_view>

#include "exc/control/mode_manager.hpp"
#include "sim_joint.hpp"

namespace exc::control {
namespace {

using testing::test_models;

LimitSettings limits() {
  LimitSettings l;
  l.workspace_enabled = false;
  return l;  // joints: boom [-0.75, 1.08], stick [0.52, 2.51], bucket [-0.6, 2.4] rad
}

core::EstimatedState at(const core::JointVector& theta,
                        const Eigen::Vector3d& omega = Eigen::Vector3d::Zero()) {
  core::EstimatedState e;
  e.theta = theta;
  e.omega = omega;
  e.valid = true;
  return e;
}

ControlInput input(const core::EstimatedState& e, std::int64_t t_ns, bool cancel = false) {
  ControlInput in;
  in.estimate = &e;
  in.time_ns = t_ns;
  in.dt_s = 0.01;
  in.command.cancel = cancel;
  return in;
}

TEST(CalibrationSweep, DrivesOneJointAtConstantDutyAndTheOthersNeutral) {
  CalibrationSweepController c(test_models(), limits(), {});
  ASSERT_EQ(c.set_sweep({1, -0.45, 0.9}, 1.8), nullptr);
  core::EstimatedState e = at({0.2, 1.8, 0.9});
  c.activate(e, 0);
  for (int i = 0; i < 50; ++i) {
    e.theta[1] -= 0.004;
    e.omega[1] = -0.4;
    const ControlOutput o = c.update(input(e, i * 10'000'000LL));
    ASSERT_EQ(o.status, ControllerStatus::kOk) << o.reason;
    for (int j = 0; j < 3; ++j) EXPECT_EQ(o.kind[static_cast<std::size_t>(j)], DemandKind::kDuty);
    EXPECT_EQ(o.duty[1], -0.45);
    EXPECT_EQ(o.duty[0], 0.0);
    EXPECT_EQ(o.duty[2], 0.0);
    EXPECT_GT(o.progress, 0.0);
    EXPECT_LT(o.progress, 1.0);
  }
}

TEST(CalibrationSweep, StopsWhenThetaPassesThetaStopAndStaysNeutral) {
  CalibrationSweepController c(test_models(), limits(), {});
  ASSERT_EQ(c.set_sweep({0, 0.6, 0.5}, 0.0), nullptr);
  core::EstimatedState e = at({0.0, 1.5, 0.9}, {0.3, 0, 0});
  c.activate(e, 0);
  std::int64_t t = 0;
  ControlOutput o;
  while (e.theta[0] < 0.5) {
    o = c.update(input(e, t));
    ASSERT_EQ(o.status, ControllerStatus::kOk);
    EXPECT_EQ(o.duty[0], 0.6);
    e.theta[0] += 0.003;
    t += 10'000'000;
  }
  o = c.update(input(e, t));
  EXPECT_EQ(o.status, ControllerStatus::kFinished);
  EXPECT_STREQ(o.reason, "theta_stop passed: valves neutral");
  EXPECT_EQ(o.duty[0], 0.0);
  EXPECT_DOUBLE_EQ(o.progress, 1.0);
  e.theta[0] = 0.3;  // even back before theta_stop: a finished run stays finished
  o = c.update(input(e, t + 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kFinished);
  EXPECT_EQ(o.duty[0], 0.0);
}

TEST(CalibrationSweep, MarginGrowsWithTheDutysSpeedAndKeepsThetaStopOffTheSoftLimit) {
  CalibrationSweepController c(test_models(), limits(), {});
  const double slow = c.margin_rad(2, 0.3), fast = c.margin_rad(2, 1.0);
  EXPECT_GT(slow, CalibrationSweepSettings{}.min_margin_rad);
  EXPECT_GT(fast, slow);
  // Eq. (9) of the bucket model at full duty (omega_m constant), times speed_factor and 0.3 s.
  EXPECT_NEAR(fast, 0.03 + 1.5 * test_models()[2].velocity(0.0, 1.0) * 0.3, 1e-9);
  const double upper = limits().joints.upper[2];
  EXPECT_EQ(c.set_sweep({2, 1.0, upper - fast + 1e-3}, 0.0),
            std::string_view("rejected: theta_stop inside the reversing margin of this duty"));
  EXPECT_FALSE(c.has_sweep());
  EXPECT_EQ(c.set_sweep({2, 1.0, upper - fast - 1e-3}, 0.0), nullptr);
  // The same angle is fine for a slow run.
  EXPECT_EQ(c.set_sweep({2, 0.3, upper - slow - 1e-3}, 0.0), nullptr);
  // Downwards: the lower limit counts.
  const double lower = limits().joints.lower[2];
  EXPECT_NE(c.set_sweep({2, -1.0, lower + 0.02}, 1.0), nullptr);
}

TEST(CalibrationSweep, RuntimeGuardStopsAJointFasterThanTheMarginPlannedFor) {
  CalibrationSweepController c(test_models(), limits(), {});
  const double upper = limits().joints.upper[0];
  const double stop = upper - c.margin_rad(0, 0.5) - 0.001;
  ASSERT_EQ(c.set_sweep({0, 0.5, stop}, 0.0), nullptr);
  // The joint is at theta_stop - 0.05 but four times faster than the model: at rest it would be
  // past the soft limit less min_margin_rad.
  core::EstimatedState e = at({stop - 0.05, 1.5, 0.9}, {2.0, 0, 0});
  c.activate(at({0.0, 1.5, 0.9}), 0);
  const ControlOutput o = c.update(input(e, 10'000'000));
  EXPECT_EQ(o.status, ControllerStatus::kToleranceViolated);
  EXPECT_STREQ(o.reason, "stopped short of the soft limit: faster than the margin allows");
  EXPECT_EQ(o.duty[0], 0.0);
}

TEST(CalibrationSweep, CancelIsNeutralAtOnce) {
  CalibrationSweepController c(test_models(), limits(), {});
  ASSERT_EQ(c.set_sweep({1, 0.6, 2.0}, 1.0), nullptr);
  core::EstimatedState e = at({0.2, 1.0, 0.9}, {0, 0.5, 0});
  c.activate(e, 0);
  EXPECT_EQ(c.update(input(e, 0)).duty[1], 0.6);
  e.theta[1] = 1.01;
  const ControlOutput o = c.update(input(e, 10'000'000, true));
  EXPECT_EQ(o.status, ControllerStatus::kFinished);
  EXPECT_STREQ(o.reason, "cancelled: valves neutral");
  EXPECT_EQ(o.duty[1], 0.0);
}

TEST(CalibrationSweep, AJointThatDoesNotMoveStopsAfterStallTime) {
  CalibrationSweepSettings s;
  s.stall_s = 2.0;
  CalibrationSweepController c(test_models(), limits(), s);
  ASSERT_EQ(c.set_sweep({0, 0.15, 0.8}, 0.0), nullptr);  // inside the dead zone: no motion
  const core::EstimatedState e = at({0.0, 1.5, 0.9});
  c.activate(e, 0);
  ControlOutput o;
  int cycles = 0;
  for (; cycles < 400; ++cycles) {
    o = c.update(input(e, cycles * 10'000'000LL));
    if (o.status != ControllerStatus::kOk) break;
  }
  EXPECT_EQ(cycles, 200);
  EXPECT_EQ(o.status, ControllerStatus::kToleranceViolated);
  EXPECT_EQ(o.duty[0], 0.0);
}

// A duty far inside the dead zone cannot move the joint: refused with the numbers. The
// calibration's own probes below the file's dead zone (exc-fit-joints collect's levels from 0.1)
// are still accepted: they measure where motion starts.
TEST(CalibrationSweep, RefusesADutyFarInsideTheDeadZoneAndKeepsTheCalibrationsProbes) {
  CalibrationSweepController c(test_models(), limits(), {});  // dead zone 0.2 both ways
  EXPECT_STREQ(c.set_sweep({1, -1e-300, 0.9}, 1.8), "rejected: |duty| 1e-300 < 0.067 (stick dead zone 0.20)");
  EXPECT_FALSE(c.has_sweep());
  EXPECT_STREQ(c.set_sweep({0, 0.06, 0.8}, 0.0), "rejected: |duty| 0.06 < 0.067 (boom dead zone 0.20)");
  EXPECT_EQ(c.set_sweep({0, 0.1, 0.8}, 0.0), nullptr);  // collect's lowest level
  EXPECT_EQ(c.set_sweep({1, -0.1, 0.9}, 1.8), nullptr);
  // A joint model without a dead zone still refuses what the PLC frame cannot tell from 0.
  core::JointModels models = test_models();
  models[2].positive.deadzone = 0.0;
  CalibrationSweepController none(models, limits(), {});
  EXPECT_STREQ(none.set_sweep({2, 0.005, 2.0}, 0.0), "rejected: |duty| 0.005 < 0.01 (bucket dead zone 0.00)");
  EXPECT_EQ(none.set_sweep({2, 0.01, 2.0}, 0.0), nullptr);
}

TEST(CalibrationSweep, RefusesBadParameters) {
  CalibrationSweepController c(test_models(), limits(), {});
  EXPECT_NE(c.set_sweep({3, 0.5, 0.5}, 0.0), nullptr);
  EXPECT_NE(c.set_sweep({-1, 0.5, 0.5}, 0.0), nullptr);
  EXPECT_NE(c.set_sweep({0, 0.0, 0.5}, 0.0), nullptr);
  EXPECT_NE(c.set_sweep({0, 1.2, 0.5}, 0.0), nullptr);
  EXPECT_NE(c.set_sweep({0, NAN, 0.5}, 0.0), nullptr);
  EXPECT_NE(c.set_sweep({0, 0.5, NAN}, 0.0), nullptr);
  EXPECT_NE(c.set_sweep({0, 0.5, 5.0}, 0.0), nullptr);    // beyond the soft limit
  EXPECT_NE(c.set_sweep({0, -0.5, -5.0}, 0.0), nullptr);  // below it
  // Already past theta_stop for the direction.
  EXPECT_STREQ(c.set_sweep({0, 0.5, 0.3}, 0.4), "rejected: the joint is already past theta_stop");
  EXPECT_NE(c.set_sweep({0, -0.5, 0.3}, 0.2), nullptr);
  EXPECT_FALSE(c.has_sweep());
  // Without a sweep: refused, neutral.
  const core::EstimatedState e = at({0.0, 1.5, 0.9});
  const ControlOutput o = c.update(input(e, 0));
  EXPECT_EQ(o.status, ControllerStatus::kRefused);
  EXPECT_EQ(o.duty[0], 0.0);
  // A speed above the joint's max_speed at that duty.
  LimitSettings l = limits();
  l.max_speed_rad_s[0] = 0.3;
  CalibrationSweepController slow(test_models(), l, {});
  EXPECT_STREQ(slow.set_sweep({0, 1.0, 0.0}, -0.5),
               "rejected: predicted speed at this duty exceeds max_speed");
}

TEST(CalibrationSweep, TheModeManagerDrivesItWithoutTheBucketLock) {
  ModeManagerSettings s;
  s.limits.workspace_enabled = false;
  ModeManager m(test_models(), core::ArmParameters{}, s);
  ASSERT_EQ(controller_for(Mode::kCalibrationSweep), ControllerKind::kCalibrationSweep);
  ASSERT_EQ(m.load_sweep({2, 0.5, 1.6}, 0.9), nullptr);
  const core::EstimatedState e = at({0.2, 1.5, 0.9}, {0, 0, 0.4});
  ModeManagerInput in;
  in.kind = ControllerKind::kCalibrationSweep;
  in.motion_allowed = true;
  in.bucket_lock = true;  // the operator's switch is on: ignored during a sweep
  in.control.estimate = &e;
  in.control.dt_s = 0.01;
  const ModeManagerOutput o = m.update(in);
  EXPECT_EQ(o.active, ControllerKind::kCalibrationSweep);
  EXPECT_FALSE(o.bucket_locked);
  EXPECT_EQ(o.duty[2], 0.5);
  EXPECT_EQ(o.duty[0], 0.0);
  EXPECT_EQ(o.duty[1], 0.0);
  in.motion_allowed = false;
  EXPECT_EQ(m.update(in).duty[2], 0.0);
}

}  // namespace
}  // namespace exc::control

namespace exc::control {
namespace {

// The timed profile of the valve-timing excitations: a staircase through the dead zone (the joint
// may stay still for seconds: no stall stop), levels up then down, finished at its end.
TEST(CalibrationSweepProfile, ClimbsAndDescendsTheStaircaseThenFinishesWithoutAStallStop) {
  CalibrationSweepController c(test_models(), limits(), {});
  CalibrationSweep s{0, 0.08, 0.9, 0.01, 0.25, 10};
  ASSERT_EQ(c.set_sweep(s, 0.0), nullptr);
  core::EstimatedState e = at({0.0, 1.5, 0.9});  // never moves: the whole profile in a dead zone
  c.activate(e, 0);
  ControlOutput o;
  std::int64_t t = 0;
  for (; t < 5'250'000'000LL; t += 10'000'000) {
    o = c.update(input(e, t));
    ASSERT_EQ(o.status, ControllerStatus::kOk) << o.reason << " at " << t;
    const double k = std::floor(static_cast<double>(t) * 1e-9 / 0.25 + 1e-9);
    EXPECT_NEAR(o.duty[0], 0.08 + 0.01 * std::min(k, 20.0 - k), 1e-12) << t;
    EXPECT_EQ(c.duty_now(), o.duty[0]);
  }
  o = c.update(input(e, t));
  EXPECT_EQ(o.status, ControllerStatus::kFinished);
  EXPECT_STREQ(o.reason, "profile done: valves neutral");
  EXPECT_EQ(o.duty[0], 0.0);
}

TEST(CalibrationSweepProfile, AStepFromRestLastsStepS) {
  CalibrationSweepController c(test_models(), limits(), {});
  ASSERT_EQ(c.set_sweep({1, -0.5, 0.9, 0.0, 0.7, 0}, 1.8), nullptr);
  core::EstimatedState e = at({0.2, 1.8, 0.9});
  c.activate(e, 0);
  EXPECT_EQ(c.update(input(e, 690'000'000)).duty[1], -0.5);
  EXPECT_EQ(c.update(input(e, 700'000'000)).status, ControllerStatus::kFinished);
}

TEST(CalibrationSweepProfile, RefusesABadProfileWithItsReason) {
  CalibrationSweepController c(test_models(), limits(), {});
  EXPECT_STREQ(c.set_sweep({0, 0.5, 0.9, 0.02, 0.0, 3}, 0.0),
               "rejected: profile step_s must be within (0, 10] s");
  EXPECT_STREQ(c.set_sweep({0, 0.5, 0.9, 0.02, 0.25, 41}, 0.0),
               "rejected: profile steps must be within 0..40");
  EXPECT_STREQ(c.set_sweep({0, 0.5, 0.9, 0.0, 0.25, 3}, 0.0),
               "rejected: profile step_duty must be > 0 (>= 0 with no steps)");
  EXPECT_STREQ(c.set_sweep({0, 0.9, 0.9, 0.02, 0.25, 10}, 0.0), "rejected: profile peak |duty| exceeds 1");
  EXPECT_STREQ(c.set_sweep({0, 0.2, 0.9, 0.01, 10.0, 10}, 0.0),
               "rejected: profile longer than max_duration_s");
  EXPECT_FALSE(c.has_sweep());
  // The margin is the peak duty's: a theta_stop fine for 0.3 is too close for a staircase to 0.7.
  const double hi = limits().joints.upper[0];
  const double stop = hi - c.margin_rad(0, 0.3);
  ASSERT_EQ(c.set_sweep({0, 0.3, stop}, 0.0), nullptr);
  EXPECT_STREQ(c.set_sweep({0, 0.3, stop, 0.02, 0.25, 20}, 0.0),
               "rejected: theta_stop inside the reversing margin of this duty");
}

}  // namespace
}  // namespace exc::control
