// Joint teleop: the linearised PWM of Section IV and the limits behind it.
#include "exc/control/joint_teleop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace exc::control {
namespace {

const core::ArmParameters kArm{};
const core::JointVector kMid(0.2, 1.5, 1.0);

// Curved v_n like Fig. 3(c) for the boom, nominal linear ones elsewhere.
core::JointModels models() {
  core::JointModels m{core::nominal_joint_model(0.35, 0.35, 0.2, 0.6),
                      core::nominal_joint_model(0.45, 0.45, 0.2, 0.6),
                      core::nominal_joint_model(0.6, 0.6, 0.2, 0.6)};
  core::JointDirectionModel& d = m[0].positive;
  d.v_n.degree = 2;  // v_n(p) = a (p - 0.2) + b (p - 0.2)^2 with v_n(0.6) = 1
  const double a = 1.5, b = (1.0 - a * 0.4) / 0.16;
  d.v_n.c = {-0.2 * a + 0.04 * b, a - 0.4 * b, b};
  return m;
}

LimitSettings free_space() {
  LimitSettings s;
  s.workspace_enabled = false;
  s.max_speed_rad_s = {5, 5, 5};
  return s;
}

JointTeleopSettings no_deadband() {
  JointTeleopSettings t;
  t.axis_deadband = 0.0;
  return t;
}

TEST(JointTeleop, ZeroAxesGiveExactlyZeroDuty) {
  const JointTeleop jt(models(), kArm, LimitSettings{});
  const JointTeleopResult r = jt.update(kMid, {0.0, 0.0, 0.0});
  for (double d : r.duty) EXPECT_EQ(d, 0.0);
  EXPECT_EQ(r.omega_predicted, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.limits, 0u);
}

TEST(JointTeleop, FullAxisIsFullDutyInEitherDirection) {
  const JointTeleop jt(models(), kArm, free_space());
  const JointTeleopResult r = jt.update(kMid, {1.0, -1.0, 1.0});
  EXPECT_NEAR(r.duty[0], 1.0, 1e-9);
  EXPECT_NEAR(r.duty[1], -1.0, 1e-9);
  EXPECT_NEAR(r.duty[2], 1.0, 1e-9);
}

TEST(JointTeleop, CylinderSpeedIsProportionalToTheAxis) {
  // Section IV: the command is proportional to the linear cylinder speed, v_n(p) = a v_n(1),
  // also on the curved boom valve, whose duty is therefore not proportional to the axis.
  const core::JointModels m = models();
  const JointTeleop jt(m, kArm, free_space(), no_deadband());
  const double v_full = m[0].positive.v_n(1.0);
  for (double a : {0.1, 0.3, 0.5, 0.8}) {
    const JointTeleopResult r = jt.update(kMid, {a, -a, 0.0});
    EXPECT_NEAR(m[0].velocity(kMid[0], r.duty[0]) / m[0].omega_m(kMid[0], 1.0), a * v_full, 1e-9) << a;
    EXPECT_NEAR(m[1].velocity(kMid[1], r.duty[1]) / m[1].omega_m(kMid[1], -1.0), a * 2.0, 1e-9) << a;
  }
  EXPECT_GT(std::abs(jt.linearised_duty(0, 0.5) - 0.5), 0.02);  // curved valve: not linear in duty
}

TEST(JointTeleop, SmallAxisOpensTheValveToItsDeadZoneEdgeNotToZero) {
  const JointTeleop jt(models(), kArm, free_space(), no_deadband());
  EXPECT_NEAR(jt.linearised_duty(1, 1e-6), 0.2, 1e-5);
  EXPECT_NEAR(jt.linearised_duty(1, -1e-6), -0.2, 1e-5);
}

TEST(JointTeleop, AxisDeadbandGivesZeroAndIsRescaled) {
  JointTeleopSettings t;
  t.axis_deadband = 0.1;
  const JointTeleop jt(models(), kArm, free_space(), t);
  EXPECT_EQ(jt.linearised_duty(2, 0.09), 0.0);
  EXPECT_EQ(jt.linearised_duty(2, -0.1), 0.0);
  EXPECT_NEAR(jt.linearised_duty(2, 1.0), 1.0, 1e-9);
  // Half-way through the live range is half the full-duty cylinder speed: v_n = 1 -> p_ref.
  EXPECT_NEAR(jt.linearised_duty(2, 0.55), 0.6, 1e-9);
}

TEST(JointTeleop, AxesAreClampedAndNonFiniteAxesReadAsZero) {
  const JointTeleop jt(models(), kArm, free_space());
  JointTeleopResult r = jt.update(kMid, {3.0, -7.0, std::numeric_limits<double>::quiet_NaN()});
  EXPECT_NEAR(r.duty[0], 1.0, 1e-9);
  EXPECT_NEAR(r.duty[1], -1.0, 1e-9);
  EXPECT_EQ(r.duty[2], 0.0);
  EXPECT_TRUE(r.invalid_axis);
  r = jt.update(kMid, {0.5, 0.5, 0.5});
  EXPECT_FALSE(r.invalid_axis);
}

TEST(JointTeleop, AtAJointLimitDutyIntoItIsZeroAndAwayIsKept) {
  LimitSettings s = free_space();
  core::JointVector th = kMid;
  th[0] = s.joints.upper[0];
  const JointTeleop jt(models(), kArm, s);
  JointTeleopResult r = jt.update(th, {0.7, 0.4, 0.0});
  EXPECT_EQ(r.duty[0], 0.0);
  EXPECT_EQ(r.duty[1], jt.linearised_duty(1, 0.4));
  EXPECT_NE(r.limits & limit_bit::joint_upper(0), 0u);
  r = jt.update(th, {-0.7, 0.0, 0.0});
  EXPECT_EQ(r.duty[0], jt.linearised_duty(0, -0.7));
}

TEST(JointTeleop, AtAJointLimitEvenADeadZoneDutyIntoItIsRemoved) {
  LimitSettings s = free_space();
  core::JointVector th = kMid;
  th[2] = s.joints.lower[2];
  const JointTeleop jt(models(), kArm, s, no_deadband());
  const JointTeleopResult r = jt.update(th, {0.0, 0.0, -1e-7});  // model predicts no motion
  EXPECT_EQ(r.duty[2], 0.0);
}

TEST(JointTeleop, InTheSlowDownBandTheDutyGivesTheCappedSpeed) {
  LimitSettings s = free_space();
  s.max_speed_rad_s = {0.8, 1.0, 1.5};
  core::JointVector th = kMid;
  // Cap 0.3 rad/s towards the limit (counted from the limit less its stop margin).
  th[1] = s.joints.upper[1] - s.joint_stop_margin_rad[1] - 0.3 * s.joint_stop_time_s;
  const JointTeleop jt(models(), kArm, s);
  const JointTeleopResult r = jt.update(th, {0.0, 1.0, 0.0});  // asks 0.9 rad/s
  EXPECT_NEAR(r.omega_predicted[1], 0.3, 1e-6);
  EXPECT_GT(r.duty[1], 0.2);
  EXPECT_LT(r.duty[1], 1.0);
}

TEST(JointTeleop, SpeedLimitReducesEveryJointByOneFactor) {
  LimitSettings s = free_space();
  s.max_speed_rad_s = {0.35, 5.0, 5.0};  // boom full duty would be 0.35 * v_n(1) > 0.35
  const JointTeleop jt(models(), kArm, s);
  const core::JointModels m = models();
  const JointTeleopResult r = jt.update(kMid, {1.0, 1.0, 0.0});
  EXPECT_NEAR(r.omega_predicted[0], 0.35, 1e-6);
  const double factor = 0.35 / m[0].velocity(kMid[0], 1.0);
  EXPECT_NEAR(r.omega_predicted[1], factor * m[1].velocity(kMid[1], 1.0), 1e-6);
  EXPECT_NE(r.limits & limit_bit::kSpeed, 0u);
}

TEST(JointTeleop, AtTheDepthFloorBoomDownIsRemoved) {
  LimitSettings s = free_space();
  s.workspace_enabled = true;
  s.workspace.z_min_m = core::forward_kinematics(kArm, kMid).bucket_tip_m.y();
  ASSERT_GT(std::abs(tip_jacobian(kArm, kMid)(1, 0)), 1.0);  // the boom moves the tip vertically
  const JointTeleop jt(models(), kArm, s);
  const double sign_down = tip_jacobian(kArm, kMid)(1, 0) > 0 ? -1.0 : 1.0;
  JointTeleopResult r = jt.update(kMid, {sign_down * 0.8, 0.0, 0.0});
  EXPECT_EQ(r.duty[0], 0.0);
  EXPECT_NE(r.limits & limit_bit::kFloor, 0u);
  r = jt.update(kMid, {-sign_down * 0.8, 0.0, 0.0});
  EXPECT_NE(r.duty[0], 0.0);
}

TEST(JointTeleop, NonFiniteAnglesGiveNoDuty) {
  const JointTeleop jt(models(), kArm, LimitSettings{});
  const JointTeleopResult r = jt.update(core::JointVector(0.1, std::nan(""), 1.0), {0.5, 0.5, 0.5});
  for (double d : r.duty) EXPECT_EQ(d, 0.0);
  EXPECT_EQ(r.limits, limit_bit::kInvalidInput);
}

}  // namespace
}  // namespace exc::control
