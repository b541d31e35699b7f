#include "exc/control/joint_teleop.hpp"

#include <algorithm>
#include <cmath>

namespace exc::control {
namespace {

// Normalised cylinder speed at full duty, v_n(1) of Eq. (9), for one direction; at least 1 by
// construction (v_n(p_ref) = 1, p_ref <= 1) unless the fit is odd, in which case 1 keeps full
// axis at full duty through duty_for_normalised_speed's saturation.
double full_duty_speed(const core::JointDirectionModel& d) noexcept {
  const double v = d.v_n(1.0);
  return std::isfinite(v) && v > 1.0 ? v : 1.0;
}

// The rate the limits judge a duty by: Eq. (9), or, where the model predicts no motion for a
// non-zero duty (dead-zone edge, a fit that has gone to zero), a token rate of the duty's sign,
// so a joint at a limit still gets its duty removed when it points into the limit.
double judged_rate(const core::JointModel& m, double theta, double duty) noexcept {
  if (duty == 0.0) return 0.0;
  const double w = m.velocity(theta, duty);
  if (w * duty > 0.0) return w;
  return std::copysign(1e-6, duty);
}

}  // namespace

JointTeleop::JointTeleop(const core::JointModels& models, const core::ArmParameters& arm,
                         const LimitSettings& limits, const JointTeleopSettings& settings) noexcept
    : models_(models), arm_(arm), limits_(limits), settings_(settings) {}

double JointTeleop::linearised_duty(int joint, double axis) const noexcept {
  if (joint < 0 || joint > 2 || !std::isfinite(axis)) return 0.0;
  const core::JointModel& m = models_[static_cast<std::size_t>(joint)];
  const double db = std::clamp(settings_.axis_deadband, 0.0, 0.99);
  const double a = std::clamp(axis, -1.0, 1.0);
  if (std::abs(a) <= db) return 0.0;
  const double scaled = std::copysign((std::abs(a) - db) / (1.0 - db), a);
  // Section IV: axis proportional to cylinder speed, v = a * v_n(1), duty = v_n^-1(v).
  const double v_full = full_duty_speed(scaled > 0.0 ? m.positive : m.negative);
  return m.duty_for_normalised_speed(scaled * v_full);
}

JointTeleopResult JointTeleop::update(const core::JointVector& theta,
                                      const std::array<double, 3>& axes) const noexcept {
  JointTeleopResult r;
  if (!theta.allFinite()) {
    r.limits = limit_bit::kInvalidInput;
    return r;  // no trustworthy angle: no duty
  }
  Eigen::Vector3d omega;
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (!std::isfinite(axes[k])) r.invalid_axis = true;
    r.duty[k] = linearised_duty(j, axes[k]);
    omega[j] = judged_rate(models_[k], theta[j], r.duty[k]);
  }
  const LimitResult lim = limit_joint_velocity(arm_, limits_, theta, omega);
  r.limits = lim.active;
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (r.duty[k] == 0.0) continue;
    if (lim.omega[j] == 0.0) {
      r.duty[k] = 0.0;
    } else if (lim.omega[j] != omega[j]) {
      // Limits only slow joints (never reverse them): same direction, ratio in (0, 1). At fixed
      // theta omega is proportional to v_n (Eq. 9), so scale the normalised cylinder speed.
      const double ratio = std::clamp(lim.omega[j] / omega[j], 0.0, 1.0);
      const core::JointModel& m = models_[k];
      const core::JointDirectionModel& d = r.duty[k] > 0.0 ? m.positive : m.negative;
      const double v = d.v_n(std::abs(r.duty[k]));
      r.duty[k] =
          ratio > 0.0 && v > 0.0 ? m.duty_for_normalised_speed(std::copysign(ratio * v, r.duty[k])) : 0.0;
    }
  }
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    r.omega_predicted[j] = models_[k].velocity(theta[j], r.duty[k]);
  }
  return r;
}

}  // namespace exc::control
