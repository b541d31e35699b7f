// Each component maps its own section of the machine file (the *_from functions next to its
// settings struct): every field a machine file sets reaches the component, and nothing else is
// touched. A MachineConfig with every mapped value moved off its default shows a field that is
// dropped or crossed.
#include <gtest/gtest.h>

#include "exc/control/cartesian_teleop.hpp"
#include "exc/control/dig_grade_controller.hpp"
#include "exc/control/joint_trajectory_controller.hpp"
#include "exc/control/joint_velocity_controller.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

void expect_pid_eq(const core::PidGains& a, const core::PidGains& b) {
  EXPECT_EQ(a.kp, b.kp);
  EXPECT_EQ(a.ki, b.ki);
  EXPECT_EQ(a.kd, b.kd);
  EXPECT_EQ(a.output_min, b.output_min);
  EXPECT_EQ(a.output_max, b.output_max);
}

// Every mapped value distinct per joint and off its default.
core::MachineConfig marked() {
  core::MachineConfig m;
  for (std::size_t j = 0; j < 3; ++j) {
    const double k = 1.0 + 0.1 * static_cast<double>(j);
    m.gains.velocity[j] = {
        0.11 * k, 1.1 * k, 0.01 * k, -0.3 * k, 0.3 * k, core::AntiWindup::kConditionalIntegration, 0.0};
    m.gains.velocity_pid[j] = {0.21 * k, 2.1 * k, 0.0, -0.9, 0.9, core::AntiWindup::kConditionalIntegration,
                               0.0};
    m.gains.velocity_edge[j] = {0.7 * k, 0.04 * k, 0.2 * k, 0.25 * k, 0.02 * k};
    m.gains.velocity_dither[j] = {0.03 * k, 0.06 * k, 0.02 * k};
    m.gains.trajectory[j] = {
        3.1 * k, 0.3 * k, 0.0, -0.45 * k, 0.45 * k, core::AntiWindup::kConditionalIntegration, 0.0};
    m.gains.cartesian[j] = {
        2.7 * k, 0.05 * k, 0.0, -0.35 * k, 0.35 * k, core::AntiWindup::kConditionalIntegration, 0.0};
    m.gains.task[j] = {3.3 * k, 1.7 * k};
    m.velocity_estimate.valve[j].lag_s = 0.07 * k;
  }
  // Lead: off on the boom, on with the estimator's lag on the stick, its own lag on the bucket.
  m.gains.velocity_lead[0] = {false, 0.2, 0.04, 0.02};
  m.gains.velocity_lead[1] = {true, 0.0, 0.035, 0.015};
  m.gains.velocity_lead[2] = {true, 0.13, 0.025, 0.012};
  m.gains.bucket_lock = {4.2, 0.25, 0.0, -0.9, 0.9, core::AntiWindup::kConditionalIntegration, 0.0};
  m.limits.joints.lower = core::JointVector(-0.9, 0.3, -0.8);
  m.limits.joints.upper = core::JointVector(1.2, 2.7, 2.6);
  m.limits.max_speed_rad_s = Eigen::Vector3d(0.7, 0.9, 1.9);
  return m;
}

TEST(SettingsFrom, VelocityStageGetsEveryGainSectionAndTheLeadsLag) {
  const core::MachineConfig m = marked();
  const JointVelocitySettings s = velocity_settings_from(m);
  EXPECT_EQ(s.mode, JointVelocitySettings{}.mode);
  for (std::size_t j = 0; j < 3; ++j) {
    SCOPED_TRACE(j);
    expect_pid_eq(s.joint[j].pid, m.gains.velocity[j]);
    expect_pid_eq(s.joint[j].pid_only, m.gains.velocity_pid[j]);
    EXPECT_EQ(s.joint[j].edge.gain_per_s, m.gains.velocity_edge[j].gain_per_s);
    EXPECT_EQ(s.joint[j].edge.band, m.gains.velocity_edge[j].band);
    EXPECT_EQ(s.joint[j].edge.max_fraction, m.gains.velocity_edge[j].max_fraction);
    EXPECT_EQ(s.joint[j].edge.settle_s, m.gains.velocity_edge[j].settle_s);
    EXPECT_EQ(s.joint[j].edge.hysteresis, m.gains.velocity_edge[j].hysteresis);
    EXPECT_EQ(s.joint[j].dither.margin, m.gains.velocity_dither[j].margin);
    EXPECT_EQ(s.joint[j].dither.off_margin, m.gains.velocity_dither[j].off_margin);
    EXPECT_EQ(s.joint[j].dither.min_on_s, m.gains.velocity_dither[j].min_on_s);
    EXPECT_EQ(s.joint[j].lead.target_s, m.gains.velocity_lead[j].target_s);
    EXPECT_EQ(s.joint[j].lead.release, m.gains.velocity_lead[j].release);
  }
  EXPECT_EQ(s.joint[0].lead.lag_s, 0.0);                                 // off: no lag to compensate
  EXPECT_EQ(s.joint[1].lead.lag_s, m.velocity_estimate.valve[1].lag_s);  // 0 in the file: the estimator's
  EXPECT_EQ(s.joint[2].lead.lag_s, 0.13);                                // its own
  EXPECT_EQ(validate(s), nullptr);
}

TEST(SettingsFrom, TrajectoryCartesianLockAndTaskGetTheirGainsAndLimits) {
  const core::MachineConfig m = marked();
  const TrajectorySettings t = trajectory_settings_from(m);
  const CartesianTeleopSettings c = cartesian_teleop_settings_from(m);
  const TaskControllerSettings k = task_settings_from(m);
  for (std::size_t j = 0; j < 3; ++j) {
    SCOPED_TRACE(j);
    const auto i = static_cast<Eigen::Index>(j);
    expect_pid_eq(t.position[j], m.gains.trajectory[j]);
    expect_pid_eq(c.position[j], m.gains.cartesian[j]);
    EXPECT_EQ(k.kp_per_s[i], m.gains.task[j].kp_per_s);
    EXPECT_EQ(k.ki_per_s2[i], m.gains.task[j].ki_per_s2);
  }
  EXPECT_EQ(t.joints.lower, m.limits.joints.lower);
  EXPECT_EQ(t.joints.upper, m.limits.joints.upper);
  EXPECT_EQ(t.max_speed_rad_s, m.limits.max_speed_rad_s);
  EXPECT_EQ(c.joints.lower, m.limits.joints.lower);
  EXPECT_EQ(c.joints.upper, m.limits.joints.upper);
  expect_pid_eq(bucket_lock_settings_from(m).pid, m.gains.bucket_lock);
  // What the file does not say keeps the component's own defaults.
  EXPECT_EQ(t.feedback_delay_s, TrajectorySettings{}.feedback_delay_s);
  EXPECT_EQ(c.max_task_velocity, CartesianTeleopSettings{}.max_task_velocity);
  EXPECT_EQ(k.hold_band_rad, TaskControllerSettings{}.hold_band_rad);
  EXPECT_EQ(bucket_lock_settings_from(m).feedforward, BucketLockSettings{}.feedforward);
  EXPECT_EQ(validate(t), nullptr);
  EXPECT_EQ(validate(c), nullptr);
  EXPECT_EQ(validate(k), nullptr);
}

}  // namespace
}  // namespace exc::control
