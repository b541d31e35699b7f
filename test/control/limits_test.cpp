// Soft joint limits, speed limits and the tip workspace box (exc/control/limits.hpp).
#include "exc/control/limits.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

const core::ArmParameters kArm{};
const core::JointVector kMid(0.2, 1.5, 1.0);

LimitSettings joints_only() {
  LimitSettings s;
  s.workspace_enabled = false;
  return s;
}

Eigen::Vector2d tip(const core::JointVector& theta) {
  return core::forward_kinematics(kArm, theta).bucket_tip_m;
}

// One struct per concept: the limiter's workspace is the machine file's, and a
// default-constructed LimitSettings carries the machine file's defaults, not a second set.
TEST(LimitSettingsDefaults, AreTheMachineFilesDefaults) {
  static_assert(std::is_same_v<Workspace, core::WorkspaceLimits>);
  static_assert(std::is_base_of_v<core::LimitsConfig, LimitSettings>);
  const core::MachineConfig m;
  const LimitSettings from_file = limit_settings_from(m.limits);
  const LimitSettings defaults;
  EXPECT_EQ(from_file.max_speed_rad_s, defaults.max_speed_rad_s);
  EXPECT_EQ(from_file.joints.lower, defaults.joints.lower);
  EXPECT_EQ(from_file.joints.upper, defaults.joints.upper);
  EXPECT_EQ(from_file.workspace.z_min_m, defaults.workspace.z_min_m);
  EXPECT_EQ(from_file.workspace.x_max_m, defaults.workspace.x_max_m);
  EXPECT_EQ(defaults.max_speed_rad_s, Eigen::Vector3d(0.8, 1.0, 2.0));  // the shipped ze205e's
  // A machine file's values reach the limiter field for field.
  core::LimitsConfig c;
  c.max_speed_rad_s = {0.5, 0.6, 0.7};
  c.workspace.z_min_m = -3.0;
  const LimitSettings s = limit_settings_from(c);
  EXPECT_EQ(s.max_speed_rad_s, c.max_speed_rad_s);
  EXPECT_EQ(s.workspace.z_min_m, -3.0);
}

TEST(LimitsValidate, RefusesEmptyRangesAndNonPositiveBands) {
  EXPECT_EQ(validate(LimitSettings{}), nullptr);
  LimitSettings s;
  s.joints.lower[1] = s.joints.upper[1];
  EXPECT_NE(validate(s), nullptr);
  s = {};
  s.workspace.z_min_m = 8.0;
  EXPECT_NE(validate(s), nullptr);
  s = {};
  s.max_speed_rad_s[2] = 0.0;
  EXPECT_NE(validate(s), nullptr);
  s = {};
  s.joint_stop_time_s = std::nan("");
  EXPECT_NE(validate(s), nullptr);
}

TEST(TipJacobian, MatchesFiniteDifferencesOfTheTipPosition) {
  for (const core::JointVector& th :
       {kMid, core::JointVector(-0.5, 0.9, 2.0), core::JointVector(0.9, 2.3, -0.3)}) {
    const Eigen::Matrix<double, 2, 3> j = tip_jacobian(kArm, th);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      core::JointVector a = th, b = th;
      a[k] += h;
      b[k] -= h;
      const Eigen::Vector2d fd = (tip(a) - tip(b)) / (2 * h);
      EXPECT_NEAR(j(0, k), fd.x(), 1e-6);
      EXPECT_NEAR(j(1, k), fd.y(), 1e-6);
    }
  }
}

TEST(Limits, CommandInsideEveryLimitIsUnchanged) {
  const Eigen::Vector3d w(0.3, -0.2, 0.5);
  const LimitResult r = limit_joint_velocity(kArm, LimitSettings{}, kMid, w);
  EXPECT_EQ(r.omega, w);
  EXPECT_EQ(r.active, 0u);
}

TEST(Limits, SpeedIsScaledByOneFactorKeepingDirection) {
  const LimitResult r = limit_joint_velocity(kArm, joints_only(), kMid, Eigen::Vector3d(1.6, 0.5, -0.3));
  EXPECT_NEAR(r.omega[0], 0.8, 1e-12);
  EXPECT_NEAR(r.omega[1], 0.25, 1e-12);
  EXPECT_NEAR(r.omega[2], -0.15, 1e-12);
  EXPECT_EQ(r.active, limit_bit::kSpeed);
}

TEST(Limits, AtAnUpperJointLimitMotionIntoItIsRemovedAndAwayKept) {
  const LimitSettings s = joints_only();
  core::JointVector th = kMid;
  th[1] = s.joints.upper[1];
  LimitResult r = limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0.1, 0.5, 0.1));
  EXPECT_EQ(r.omega[1], 0.0);
  EXPECT_EQ(r.omega[0], 0.1);
  EXPECT_EQ(r.omega[2], 0.1);
  EXPECT_EQ(r.active, limit_bit::joint_upper(1));
  r = limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0.1, -0.5, 0.1));
  EXPECT_EQ(r.omega[1], -0.5);
  EXPECT_EQ(r.active, 0u);
}

TEST(Limits, BeyondALowerJointLimitOnlyMotionAwayRemains) {
  const LimitSettings s = joints_only();
  core::JointVector th = kMid;
  th[0] = s.joints.lower[0] - 0.05;
  LimitResult r = limit_joint_velocity(kArm, s, th, Eigen::Vector3d(-0.4, 0, 0));
  EXPECT_EQ(r.omega[0], 0.0);
  EXPECT_EQ(r.active, limit_bit::joint_lower(0));
  r = limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0.4, 0, 0));
  EXPECT_EQ(r.omega[0], 0.4);
}

TEST(Limits, InsideTheSlowDownBandSpeedTowardsTheLimitFallsLinearly) {
  const LimitSettings s = joints_only();
  core::JointVector th = kMid;
  // A quarter of the band inside the stop margin (the limit less stop_margin_deg).
  th[2] = s.joints.upper[2] - s.joint_stop_margin_rad[2] - 0.25 * s.max_speed_rad_s[2] * s.joint_stop_time_s;
  const LimitResult r = limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0, 0, 1.4));
  EXPECT_NEAR(r.omega[2], 0.25 * s.max_speed_rad_s[2], 1e-12);
  // Slower than the cap passes untouched.
  EXPECT_EQ(limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0, 0, 0.1)).omega[2], 0.1);
}

TEST(Limits, AtTheDepthFloorTheTipCannotGoDownButMayRiseOrSlide) {
  LimitSettings s;
  s.workspace.z_min_m = tip(kMid).y();  // the tip is on the floor
  const Eigen::Matrix<double, 2, 3> jt = tip_jacobian(kArm, kMid);
  // Boom down alone carries the tip into the floor: removed entirely.
  const Eigen::Vector3d down(-0.3, 0, 0);
  ASSERT_LT((jt * down).y(), 0.0);
  LimitResult r = limit_joint_velocity(kArm, s, kMid, down);
  EXPECT_EQ(r.omega, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.active, limit_bit::kFloor);
  // Boom up is untouched.
  r = limit_joint_velocity(kArm, s, kMid, -down);
  EXPECT_EQ(r.omega, -down);
  EXPECT_EQ(r.active, 0u);
  // A mixed command: the joint lifting the tip keeps its speed, the other is slowed until the
  // tip moves along the floor.
  Eigen::Vector3d mixed(0.0, 0.0, 0.0);
  mixed[1] = jt(1, 1) > 0 ? -0.4 : 0.4;  // stick: tip down
  mixed[0] =
      std::copysign(0.5 * std::abs(jt(1, 1) * 0.4) / std::abs(jt(1, 0)), jt(1, 0));  // boom: up, half as fast
  ASSERT_LT((jt * mixed).y(), 0.0);
  r = limit_joint_velocity(kArm, s, kMid, mixed);
  EXPECT_NEAR((jt * r.omega).y(), 0.0, 1e-9);
  EXPECT_EQ(r.omega[0], mixed[0]);
  EXPECT_NEAR(r.omega[1], 0.5 * mixed[1], 1e-12);
}

TEST(Limits, InsideTheWorkspaceBandApproachSpeedIsCappedLinearly) {
  LimitSettings s;
  s.workspace.x_max_m = tip(kMid).x() + 0.5 * s.workspace_band_m;
  const Eigen::Matrix<double, 2, 3> jt = tip_jacobian(kArm, kMid);
  // A fast move of the tip outwards (+x), as one joint direction: scaled to half the approach speed.
  Eigen::Vector3d w = jt.row(0).transpose().normalized() * 0.7;
  ASSERT_GT((jt * w).x(), 0.5 * s.approach_speed_m_s);
  const LimitResult r = limit_joint_velocity(kArm, s, kMid, w);
  EXPECT_NEAR((jt * r.omega).x(), 0.5 * s.approach_speed_m_s, 1e-9);
  EXPECT_NE(r.active & limit_bit::kFarWall, 0u);
}

TEST(Limits, NoLimitIsEverDrivenIntoAndNoJointIsReversedOrStarted) {
  // Random poses and commands with walls placed through the tip (two at a time, the corner case)
  // or just beyond it: after limiting, every wall's approach speed is within its cap and every
  // joint moves no faster than, and the same way as, commanded.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int limited = 0;
  int conflicts = 0;
  int needlessly_stopped = 0;
  for (int n = 0; n < 2000; ++n) {
    LimitSettings s;
    const core::JointVector th(0.15 + 0.8 * u(rng), 1.5 + 0.9 * u(rng), 0.9 + 1.4 * u(rng));
    const Eigen::Vector2d p = tip(th);
    const double off = 0.1 * u(rng);
    if (n % 2 == 0) {
      s.workspace.z_min_m = p.y() + off;
      s.workspace.x_max_m = p.x() + off;
    } else {
      s.workspace.z_max_m = p.y() + off;
      s.workspace.x_min_m = p.x() + off;
    }
    const Eigen::Vector3d w(u(rng), u(rng), 1.5 * u(rng));
    const LimitResult r = limit_joint_velocity(kArm, s, th, w);
    const Eigen::Vector2d v = tip_jacobian(kArm, th) * r.omega;
    const auto cap = [&](double d) {
      return d >= s.workspace_band_m ? 1e9
                                     : s.approach_speed_m_s * std::clamp(d / s.workspace_band_m, 0.0, 1.0);
    };
    const auto feasible = [&](const Eigen::Vector3d& omega) {
      const Eigen::Vector2d vt = tip_jacobian(kArm, th) * omega;
      return vt.y() >= -cap(p.y() - s.workspace.z_min_m) - 1e-8 &&
             vt.y() <= cap(s.workspace.z_max_m - p.y()) + 1e-8 &&
             vt.x() >= -cap(p.x() - s.workspace.x_min_m) - 1e-8 &&
             vt.x() <= cap(s.workspace.x_max_m - p.x()) + 1e-8;
    };
    EXPECT_TRUE(feasible(r.omega)) << n << " tip velocity " << v.transpose();
    if (r.omega.isZero()) {
      // Was there an obvious non-zero answer: one joint alone, as commanded?
      for (int j = 0; j < 3; ++j) {
        Eigen::Vector3d single = Eigen::Vector3d::Zero();
        single[j] = limit_joint_velocity(kArm, s, th, Eigen::Vector3d::Unit(j) * w[j]).omega[j];
        if (single[j] != 0.0 && feasible(single)) {
          ++needlessly_stopped;
          break;
        }
      }
    }
    for (int j = 0; j < 3; ++j) {
      EXPECT_LE(std::abs(r.omega[j]), std::abs(w[j]) + 1e-15) << n;
      EXPECT_GE(r.omega[j] * w[j], 0.0) << n;
      EXPECT_LE(std::abs(r.omega[j]), s.max_speed_rad_s[j] + 1e-12) << n;
    }
    if (r.active != 0) ++limited;
    if ((r.active & limit_bit::kConflict) != 0) ++conflicts;
  }
  EXPECT_GT(limited, 500);  // the walls did act in many of the cases
  // Corners where the walls pull against each other were met (and solved exactly), and no
  // command was stopped outright when one of its joints alone could have moved.
  EXPECT_GT(conflicts, 0);
  EXPECT_EQ(needlessly_stopped, 0);
}

TEST(Limits, DisabledWorkspaceLeavesTipMotionAlone) {
  LimitSettings s = joints_only();
  s.workspace.z_min_m = tip(kMid).y() + 1.0;  // the tip is 1 m below the floor
  const Eigen::Vector3d down(-0.3, 0, 0);
  EXPECT_EQ(limit_joint_velocity(kArm, s, kMid, down).omega, down);
  s.workspace_enabled = true;
  EXPECT_EQ(limit_joint_velocity(kArm, s, kMid, down).omega, Eigen::Vector3d::Zero());
}

TEST(Limits, NonFiniteInputGivesZero) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LimitResult r = limit_joint_velocity(kArm, LimitSettings{}, kMid, Eigen::Vector3d(0.1, nan, 0));
  EXPECT_EQ(r.omega, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.active, limit_bit::kInvalidInput);
  r = limit_joint_velocity(kArm, LimitSettings{}, core::JointVector(nan, 1, 1), Eigen::Vector3d(0.1, 0, 0));
  EXPECT_EQ(r.omega, Eigen::Vector3d::Zero());
}

TEST(Limits, SettingsFromTheMachineFile) {
  core::LimitsConfig c;
  c.joints.upper[2] = 2.0;
  c.max_speed_rad_s[0] = 0.5;
  c.workspace.z_min_m = -4.0;
  c.workspace.x_max_m = 9.0;
  const LimitSettings s = limit_settings_from(c);
  EXPECT_EQ(s.joints.upper[2], 2.0);
  EXPECT_EQ(s.max_speed_rad_s[0], 0.5);
  EXPECT_EQ(s.workspace.z_min_m, -4.0);
  EXPECT_EQ(s.workspace.x_max_m, 9.0);
  EXPECT_EQ(s.workspace.x_min_m, c.workspace.x_min_m);
  EXPECT_EQ(validate(s), nullptr);
}

// ---- the e-fence's approach cap (limits.hpp step 3) ------------------------------------------

// A fence whose floor is `d` below the lower of tip and stick end at theta; every other fence and
// the workspace box far away.
LimitSettings floor_at(const core::JointVector& theta, double d) {
  LimitSettings s;
  const core::ArmPose p = core::forward_kinematics(kArm, theta);
  s.workspace = {-50.0, 50.0, -50.0, 50.0};
  s.efence.enabled = true;
  s.efence.depth_floor_m = std::min(p.bucket_tip_m.y(), p.stick_end_m.y()) - d;
  s.efence.height_ceiling_m = 40.0;
  s.efence.near_wall_m = -40.0;
  s.efence.far_wall_m = 40.0;
  return s;
}

// Boom down: carries the tip (the lower point at kMid) straight at the floor.
const Eigen::Vector3d kBoomDown(-0.8, 0.0, 0.0);

// Approach speed of the tip towards the floor [m/s] for joint velocities w at kMid.
double tip_down_speed(const Eigen::Vector3d& w) {
  return -(tip_jacobian(kArm, kMid) * w).y();
}

double limited_down_speed(const LimitSettings& s, const Eigen::Vector3d& w_est) {
  return tip_down_speed(limit_joint_velocity(kArm, s, kMid, kBoomDown, w_est).omega);
}

TEST(Efence, TheCapIsZeroInsideTheStopMarginAndGrowsSmoothlyWithDistance) {
  ASSERT_LT(tip(kMid).y(), core::forward_kinematics(kArm, kMid).stick_end_m.y());
  ASSERT_GT(tip_down_speed(kBoomDown), 2.0);  // fast enough for the cap to bite everywhere below
  const LimitSettings s0;
  double prev = 0.0;
  for (int mm = 0; mm <= 1500; ++mm) {
    const double d = mm * 1e-3;
    const LimitSettings s = floor_at(kMid, d);
    const double v = limited_down_speed(s, Eigen::Vector3d::Zero());
    if (d <= s0.efence.stop_margin_m - 1e-9) {
      EXPECT_EQ(v, 0.0) << "d " << d;  // within the stop margin nothing approaches
    } else if (d > s0.efence.stop_margin_m + 1e-9) {
      EXPECT_GT(v, 0.0) << "d " << d;
      EXPECT_GE(v, prev - 1e-12) << "d " << d;  // farther never allows less
      // Continuous: the slope is at most the approach gain k = approach speed / band.
      EXPECT_LE(v - prev, 1e-3 * s.approach_speed_m_s / s.efence.band_m + 1e-9) << "d " << d;
      // The demand can stop in the distance left: v T + v^2 / 2a <= d - margin.
      const double stop = v * s.efence_reaction_time_s + v * v / (2.0 * s.efence.deceleration_m_s2);
      EXPECT_LE(stop, d - s.efence.stop_margin_m + 1e-12) << "d " << d;
    }
    EXPECT_NE(limit_joint_velocity(kArm, s, kMid, kBoomDown).active & limit_bit::kEfence, 0u);
    prev = v;
  }
}

TEST(Efence, AnArmMovingFasterThanItWasAskedIsBrakedEarlier) {
  const LimitSettings s = floor_at(kMid, 0.5);
  const double at_rest = limited_down_speed(s, Eigen::Vector3d::Zero());
  ASSERT_GT(at_rest, 0.1);
  // Estimated to be moving towards the floor at 1 m/s (a model that under-predicts, the valve's
  // lag): the cap is judged from where the reaction time and braking carry the arm.
  const double w1 = 1.0 / tip_down_speed(Eigen::Vector3d::UnitX() * -1.0);  // boom rad/s for 1 m/s
  const double coming = limited_down_speed(s, Eigen::Vector3d(-w1, 0, 0));
  EXPECT_LT(coming, at_rest);
  const double d_left = 0.5 - s.efence.stop_margin_m -
                        (1.0 * s.efence_reaction_time_s + 1.0 / (2.0 * s.efence.deceleration_m_s2));
  EXPECT_NEAR(coming, d_left * s.approach_speed_m_s / s.efence.band_m, 1e-9);
  // Fast enough that its stopping distance reaches the fence: no approach at all.
  EXPECT_EQ(limited_down_speed(s, Eigen::Vector3d(-3.0 * w1, 0, 0)), 0.0);
  // Moving away, or estimated at rest: judged on the demand alone.
  EXPECT_EQ(limited_down_speed(s, Eigen::Vector3d(w1, 0, 0)), at_rest);
  // The same for the stick end against the ceiling (the stick end's own Jacobian).
  LimitSettings c = s;
  c.efence.depth_floor_m = -40.0;
  c.efence.height_ceiling_m = core::forward_kinematics(kArm, kMid).stick_end_m.y() + 0.5;
  const Eigen::Vector3d boom_up(0.8, 0.0, 0.0);
  const auto up_speed = [&](const Eigen::Vector3d& w_est) {
    return (core::jacobian(kArm, kMid).topRows<2>() *
            limit_joint_velocity(kArm, c, kMid, boom_up, w_est).omega)
        .y();
  };
  EXPECT_LT(up_speed(Eigen::Vector3d(0.3, 0, 0)), up_speed(Eigen::Vector3d::Zero()));
  EXPECT_GT(up_speed(Eigen::Vector3d::Zero()), 0.0);
}

TEST(Efence, WithNoReactionTimeAndNoBrakingLimitTheCapIsTheExponentialApproach) {
  LimitSettings s = floor_at(kMid, 0.4);
  s.efence_reaction_time_s = 0.0;
  s.efence.deceleration_m_s2 = 1e300;
  const double k = s.approach_speed_m_s / s.efence.band_m;
  EXPECT_NEAR(limited_down_speed(s, Eigen::Vector3d::Zero()), k * (0.4 - s.efence.stop_margin_m), 1e-9);
}

TEST(Efence, NonFiniteEstimateGivesZero) {
  const LimitSettings s = floor_at(kMid, 1.0);
  const LimitResult r = limit_joint_velocity(kArm, s, kMid, kBoomDown, Eigen::Vector3d(0, std::nan(""), 0));
  EXPECT_EQ(r.omega, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.active, limit_bit::kInvalidInput);
}

TEST(Efence, ValidateRefusesABadStopModel) {
  for (int k = 0; k < 5; ++k) {
    LimitSettings s;
    if (k == 0) s.efence.stop_margin_m = -0.01;
    if (k == 1) s.efence_reaction_time_s = -0.1;
    if (k == 2) s.efence_reaction_time_s = std::nan("");
    if (k == 3) s.efence.deceleration_m_s2 = 0.0;
    if (k == 4) s.efence.deceleration_m_s2 = std::nan("");
    EXPECT_NE(validate(s), nullptr) << k;
  }
}

TEST(Efence, TheReactionTimeComesFromTheMachinesValveTimingAndPeriod) {
  core::MachineConfig m;
  m.velocity_estimate.valve[1].dead_time_s = 0.04;
  m.velocity_estimate.valve[1].lag_s = 0.12;
  m.plc.command_period_s = 0.02;
  const LimitSettings s = limit_settings_from(m);
  EXPECT_NEAR(s.efence_reaction_time_s, 0.04 + 0.12 + 0.02 + 0.02,
              1e-12);  // slowest joint + period + estimate lag
  EXPECT_EQ(s.max_speed_rad_s, m.limits.max_speed_rad_s);
}

// The approach profile the cap makes (docs/SAFETY.md quotes it): the allowed approach speed with
// the arm at rest, and where the arm runs at the speed it is allowed (the steady approach, a fixed
// point of the estimate rule). The two rules agree there (the demand's rule is that fixed point),
// and the speed falls with the distance.
TEST(Efence, ApproachProfile) {
  double prev_steady = 1e9;
  for (const double d : {1.5, 1.0, 0.5, 0.3, 0.2, 0.15, 0.13}) {
    const LimitSettings s = floor_at(kMid, d);
    const double rest = limited_down_speed(s, Eigen::Vector3d::Zero());
    double v = rest;  // iterate v <- cap(d, v_est = v)
    const double w_per_m_s = 1.0 / tip_down_speed(Eigen::Vector3d::UnitX() * -1.0);
    for (int i = 0; i < 200; ++i)
      v = 0.5 * v + 0.5 * limited_down_speed(s, Eigen::Vector3d(-v * w_per_m_s, 0, 0));
    std::printf(
        "efence approach at d = %.2f m: at rest %.3f m/s, steady %.3f m/s (exponential cap alone %.3f)\n", d,
        rest, v, (d - s.efence.stop_margin_m) * s.approach_speed_m_s / s.efence.band_m);
    EXPECT_NEAR(v, rest, 1e-9);
    EXPECT_LT(v, prev_steady);
    prev_steady = v;
  }
}

// ---- the soft joint limits' stop model (limits.hpp step 2) ------------------------------------

// The stick (joint 1) `delta` [rad] below its upper soft limit, every other limit far away.
core::JointVector stick_below_upper(const LimitSettings& s, double delta) {
  core::JointVector th = kMid;
  th[1] = s.joints.upper[1] - delta;
  return th;
}

// The stick's allowed speed towards its upper limit for a full-speed demand, estimate w_est.
double stick_allowed(const LimitSettings& s, double delta, double w_est) {
  return limit_joint_velocity(kArm, s, stick_below_upper(s, delta),
                              Eigen::Vector3d(0, s.max_speed_rad_s[1], 0), Eigen::Vector3d(0, w_est, 0))
      .omega[1];
}

double joint_stop_distance(const LimitSettings& s, int j, double w) {
  return w * s.joint_reaction_time_s[j] + w * w / (2.0 * s.joint_deceleration_rad_s2[j]);
}

TEST(JointStop, TheCapIsZeroInsideTheStopMarginAndGrowsSmoothlyWithDistance) {
  const LimitSettings s = joints_only();
  const double m = s.joint_stop_margin_rad[1];
  ASSERT_GT(m, 0.0);
  for (const double w_est : {0.0, 0.3, 0.8}) {
    double prev = 0.0;
    for (int mrad = 0; mrad <= 800; ++mrad) {
      const double delta = mrad * 1e-3;
      const double v = stick_allowed(s, delta, w_est);
      if (delta <= m - 1e-9) {
        EXPECT_EQ(v, 0.0) << "delta " << delta << " w_est " << w_est;  // within the margin nothing approaches
      } else {
        EXPECT_GE(v, prev - 1e-12) << "delta " << delta;  // farther never allows less
        // Continuous: the slope is at most 1 / (joint_stop_time_s - T) (the estimate's judgement).
        EXPECT_LE(v - prev, 1e-3 / (s.joint_stop_time_s - s.joint_reaction_time_s[1]) + 1e-9)
            << "delta " << delta;
        EXPECT_LE(v, s.max_speed_rad_s[1]);
      }
      prev = v;
    }
    EXPECT_EQ(prev, s.max_speed_rad_s[1]) << "far from the limit the demand passes, w_est " << w_est;
  }
}

TEST(JointStop, AJointFasterThanItsDemandIsBrakedEarlierAndStoppedWhereItCanOnlyJustStop) {
  const LimitSettings s = joints_only();
  const double delta = 0.2;
  const double d = delta - s.joint_stop_margin_rad[1];
  const double at_rest = stick_allowed(s, delta, 0.0);
  EXPECT_NEAR(at_rest, std::min(s.max_speed_rad_s[1], d / s.joint_stop_time_s), 1e-12);  // the demand's band
  // Estimated at 0.6 rad/s towards the limit (the commissioned boom's case: 0.6 by the truth on a
  // 0.1 demand): judged from where its stopping distance leaves it.
  const double coming = stick_allowed(s, delta, 0.6);
  EXPECT_LT(coming, at_rest);
  EXPECT_NEAR(coming,
              (d - joint_stop_distance(s, 1, 0.6)) / (s.joint_stop_time_s - s.joint_reaction_time_s[1]),
              1e-12);
  // Fast enough that it can only just stop before the margin: nothing more is asked of it.
  double w_stop = 0.0;
  while (joint_stop_distance(s, 1, w_stop) < d) w_stop += 1e-4;
  EXPECT_EQ(stick_allowed(s, delta, w_stop), 0.0);
  EXPECT_GT(stick_allowed(s, delta, w_stop - 0.01), 0.0);
  // Moving away (estimated), the demand alone judges; motion away from the limit is never reduced;
  // a zero demand is never started, a demand is never reversed.
  EXPECT_EQ(stick_allowed(s, delta, -0.6), at_rest);
  const core::JointVector th = stick_below_upper(s, delta);
  EXPECT_EQ(
      limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0, -0.7, 0), Eigen::Vector3d(0, 5.0, 0)).omega[1],
      -0.7);
  EXPECT_EQ(limit_joint_velocity(kArm, s, th, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 5.0, 0)).omega,
            Eigen::Vector3d::Zero());
  const LimitResult r =
      limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0, 0.5, 0), Eigen::Vector3d(0, 5.0, 0));
  EXPECT_EQ(r.omega[1], 0.0);
  EXPECT_EQ(r.active, limit_bit::joint_upper(1));
  // The lower limit alike (the boom going down, estimated faster than asked).
  core::JointVector low = kMid;
  low[0] = s.joints.lower[0] + 0.15;
  const double down_rest = -limit_joint_velocity(kArm, s, low, Eigen::Vector3d(-0.8, 0, 0)).omega[0];
  const double down_coming =
      -limit_joint_velocity(kArm, s, low, Eigen::Vector3d(-0.8, 0, 0), Eigen::Vector3d(-0.6, 0, 0)).omega[0];
  EXPECT_GT(down_rest, 0.0);
  EXPECT_LT(down_coming, down_rest);
}

TEST(JointStop, WithNoReactionTimeNoBrakingLimitAndNoMarginItIsTheOldLinearBand) {
  LimitSettings s = joints_only();
  s.joint_reaction_time_s.setZero();
  s.joint_deceleration_rad_s2.setConstant(1e300);
  s.joint_stop_margin_rad.setZero();
  for (const double delta : {0.0, 0.05, 0.1, 0.2, 0.29, 0.5}) {
    for (const double w_est : {0.0, 0.5, 1.0}) {
      EXPECT_NEAR(stick_allowed(s, delta, w_est), std::min(s.max_speed_rad_s[1], delta / s.joint_stop_time_s),
                  1e-12)
          << delta << " " << w_est;
    }
  }
}

// A joint that runs 40 % faster than it is asked (a joint model that is off), reacting after its
// valve's delay (the reaction time less the period and the estimate's age, which the rule counts
// besides) and braking at the deceleration of the stop model, driven at full demand at its upper
// limit, the limiter fed its true speed as the estimate every 10 ms. It stops inside the limit; the
// old rule (the demand alone: the estimate passed as zero) runs over. (A memoryless rule has its
// limits: at 1.7 times the demand this one overruns too, by about 0.03 rad; the daemon's figures
// on the plant are test/daemon/soft_limit_test.cpp's.)
double overrun_of_a_fast_joint(const LimitSettings& s, bool use_estimate) {
  const int j = 1;
  const double dt = 0.01, dt_sim = 0.001;
  const double delay = s.joint_reaction_time_s[j] - dt - 0.04;
  const int delay_steps = static_cast<int>(std::lround(delay / dt_sim));
  std::vector<double> pipe(static_cast<std::size_t>(delay_steps) + 1, 0.0);
  core::JointVector th = stick_below_upper(s, 0.8);
  double w = 0.0, demand = 0.0, worst = -1e9;
  for (int k = 0; k < 4000; ++k) {
    if (k % 10 == 0) {
      const Eigen::Vector3d est = use_estimate ? Eigen::Vector3d(0, w, 0) : Eigen::Vector3d::Zero();
      demand = limit_joint_velocity(kArm, s, th, Eigen::Vector3d(0, s.max_speed_rad_s[j], 0), est).omega[j];
    }
    pipe[static_cast<std::size_t>(k) % pipe.size()] = demand;
    const double late = pipe[static_cast<std::size_t>(k + 1) % pipe.size()];  // demand of `delay` ago
    const double target = late > 0.0 ? 1.4 * late : 0.0;
    w = target >= w ? target : std::max(target, w - s.joint_deceleration_rad_s2[j] * dt_sim);
    th[j] += w * dt_sim;
    worst = std::max(worst, th[j] - s.joints.upper[j]);
  }
  return worst;
}

TEST(JointStop, AJointFasterThanItsDemandStopsInsideItsLimitWhereTheOldRuleRanOver) {
  const LimitSettings s = joints_only();
  const double with_estimate = overrun_of_a_fast_joint(s, true);
  const double demand_only = overrun_of_a_fast_joint(s, false);
  std::printf(
      "fast joint at its soft limit: overrun %.4f rad with the estimate, %.4f rad on the demand alone\n",
      with_estimate, demand_only);
  EXPECT_LT(with_estimate, 0.0);
  EXPECT_GT(demand_only, 0.0);  // the test can fail: the rule the estimate replaced did
}

TEST(JointStop, ValidateRefusesABadStopModel) {
  for (int k = 0; k < 7; ++k) {
    LimitSettings s;
    if (k == 0) s.joint_stop_margin_rad[0] = -0.01;
    if (k == 1) s.joint_stop_margin_rad[1] = std::nan("");
    if (k == 2) s.joint_stop_margin_rad[2] = 0.5 * (s.joints.upper[2] - s.joints.lower[2]);  // no room left
    if (k == 3) s.joint_deceleration_rad_s2[0] = 0.0;
    if (k == 4) s.joint_deceleration_rad_s2[1] = std::nan("");
    if (k == 5) s.joint_reaction_time_s[2] = s.joint_stop_time_s;  // no time left to approach in
    if (k == 6) s.joint_reaction_time_s[0] = -0.01;
    EXPECT_NE(validate(s), nullptr) << k;
  }
  EXPECT_EQ(validate(LimitSettings{}), nullptr);
}

TEST(JointStop, EachJointsReactionTimeIsItsOwnValvesAndTheStopModelTheMachineFiles) {
  core::MachineConfig m;
  m.velocity_estimate.valve[0].dead_time_s = 0.03;
  m.velocity_estimate.valve[0].lag_s = 0.08;
  m.velocity_estimate.valve[2].dead_time_s = 0.02;
  m.velocity_estimate.valve[2].lag_s = 0.05;
  m.plc.command_period_s = 0.02;
  m.limits.joint_stop_margin_rad = {0.02, 0.03, 0.04};
  m.limits.joint_deceleration_rad_s2 = {2.0, 3.0, 4.0};
  m.limits.efence.stop_margin_m = 0.2;
  m.limits.efence.deceleration_m_s2 = 3.0;
  const LimitSettings s = limit_settings_from(m);
  // Dead time + spool lag + period + the angle estimate's age (0.04 s).
  EXPECT_NEAR(s.joint_reaction_time_s[0], 0.03 + 0.08 + 0.02 + 0.04, 1e-12);
  EXPECT_NEAR(s.joint_reaction_time_s[2], 0.02 + 0.05 + 0.02 + 0.04, 1e-12);
  EXPECT_EQ(s.joint_stop_margin_rad, m.limits.joint_stop_margin_rad);
  EXPECT_EQ(s.joint_deceleration_rad_s2, m.limits.joint_deceleration_rad_s2);
  EXPECT_EQ(s.efence.stop_margin_m, 0.2);
  EXPECT_EQ(s.efence.deceleration_m_s2, 3.0);
  EXPECT_EQ(validate(s), nullptr);
}

// The approach profile of the soft limit (docs/SAFETY.md quotes it): the stick's allowed speed at
// rest and in the steady approach (the fixed point of the estimate's judgement), by distance.
TEST(JointStop, ApproachProfile) {
  const LimitSettings s = joints_only();
  double prev = 1e9;
  for (const double delta : {0.5, 0.3, 0.2, 0.1, 0.05, 0.02}) {
    const double rest = stick_allowed(s, delta, 0.0);
    double v = rest;
    for (int i = 0; i < 400; ++i) v = 0.5 * v + 0.5 * stick_allowed(s, delta, v);
    std::printf("soft limit approach at %.2f rad: at rest %.3f rad/s, steady %.3f rad/s (old band %.3f)\n",
                delta, rest, v, std::min(s.max_speed_rad_s[1], delta / s.joint_stop_time_s));
    EXPECT_LE(v, rest + 1e-12);
    EXPECT_LT(v, prev);
    prev = v;
  }
}

}  // namespace
}  // namespace exc::control
