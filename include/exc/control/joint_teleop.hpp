// Joint-space teleoperation (Section IV, Fig. 4): one teleop axis per joint -> valve duty.
//
// The "linearised PWM" of Section IV: the command is proportional to the cylinder's linear
// speed, not to the raw duty. An axis a in [-1, 1] asks for the normalised cylinder speed
// v = a * v_n(1) (v_n(1): the speed at full duty, in units of the speed at p_ref, Eq. 9), and the
// duty is v_n^-1(v) (JointModel::duty_for_normalised_speed). a = +/-1 is full duty, a = 0 is
// exactly zero duty, and equal axis steps give equal cylinder-speed steps across the dead zone
// and the valve's curvature.
//
// Limits: the joint velocities this duty would give (Eq. 9, JointModel::velocity) go through
// limit_joint_velocity (exc/control/limits.hpp); a joint whose velocity the limits reduced gets
// the duty for the reduced cylinder speed (at fixed theta omega is proportional to v_n, so the
// ratio carries over), and exactly zero duty when the limits stop it.
//
// Duty sign convention as exc/core/joint_model.hpp: positive moves theta up; fractions in
// [-1, 1]. update() is const, allocation-free, lock-free and exception-free: 100 Hz loop safe.
// It does not decide whether motion is allowed: the daemon uses it only in Mode::kJointTeleop
// with SupervisorOutput::motion_allowed, and sends zero duty otherwise.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "exc/control/limits.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/core/joint_model.hpp"

namespace exc::control {

struct JointTeleopSettings {
  double axis_deadband = 0.02;  ///< |axis| below this is zero; the rest is rescaled to [0, 1]
};

struct JointTeleopResult {
  std::array<double, 3> duty{};                               ///< boom, stick, bucket duty in [-1, 1]
  Eigen::Vector3d omega_predicted = Eigen::Vector3d::Zero();  ///< Eq. (9) for that duty [rad/s]
  std::uint32_t limits = 0;                                   ///< limit_bit mask of the limits that acted
  bool invalid_axis = false;                                  ///< a non-finite axis was read as zero
};

class JointTeleop {
 public:
  JointTeleop(const core::JointModels& models, const core::ArmParameters& arm, const LimitSettings& limits,
              const JointTeleopSettings& settings = {}) noexcept;

  /// axes: boom, stick, bucket in [-1, 1] (clamped); theta: estimated joint angles [rad].
  [[nodiscard]] JointTeleopResult update(const core::JointVector& theta,
                                         const std::array<double, 3>& axes) const noexcept;

  /// The linearisation alone (no limits): axis -> duty for joint j.
  [[nodiscard]] double linearised_duty(int joint, double axis) const noexcept;

 private:
  core::JointModels models_;
  core::ArmParameters arm_;
  LimitSettings limits_;
  JointTeleopSettings settings_;
};

}  // namespace exc::control
