#include "exc/core/arm_model.hpp"

#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace exc::core {
namespace {

constexpr double kPi = std::numbers::pi;

// Wraps to (-pi, pi]: sensor angles are absolute, so sums of them can leave the principal range
// even though every physical joint angle of an excavator arm lies well inside it.
double wrap_pi(double a) noexcept {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

// Wraps to [0, 2 pi): theta_2 is an interior angle, near pi for a stretched arm.
double wrap_2pi(double a) noexcept {
  a = std::fmod(a, 2.0 * kPi);
  return a < 0.0 ? a + 2.0 * kPi : a;
}

// Absolute direction of the stick link in S0 (from Eq. 2: x = l1 cos t1 - l2 cos(t1 + t2)).
double stick_direction(const JointVector& t) noexcept {
  return t[0] + t[1] - kPi;
}

}  // namespace

JointVector joint_angles_from_sensors(const ArmParameters& p, const SensorAngles& phi) noexcept {
  JointVector theta;
  // Eq. (1), lines 1 and 2 as printed.
  theta[0] = wrap_pi(phi[0] - phi[3] - p.alpha1_rad);
  theta[1] = wrap_2pi(kPi - phi[0] + phi[1] + p.alpha1_rad + p.alpha2_rad);
  // Eq. (1), line 3 in the form consistent with Eq. (3)'s third row (docs/FRAMES.md): the stick
  // direction (phi_2 + alpha_2 - phi_4) minus the bucket direction (phi_3 - alpha_3 - phi_4).
  theta[2] = wrap_pi(phi[1] - phi[2] + p.alpha2_rad + p.alpha3_rad);
  return theta;
}

SensorAngles sensors_from_joint_angles(const ArmParameters& p, const JointVector& theta,
                                       double phi4_rad) noexcept {
  const double psi1 = theta[0];
  const double psi2 = stick_direction(theta);
  const double psi3 = psi2 - theta[2];
  SensorAngles phi;
  phi[0] = wrap_pi(psi1 + phi4_rad + p.alpha1_rad);
  phi[1] = wrap_pi(psi2 + phi4_rad - p.alpha2_rad);
  phi[2] = wrap_pi(psi3 + phi4_rad + p.alpha3_rad);
  phi[3] = wrap_pi(phi4_rad);
  return phi;
}

Eigen::Vector2d stick_end_position(const ArmParameters& p, const JointVector& theta) noexcept {
  // Eq. (2).
  const double t1 = theta[0];
  const double t12 = theta[0] + theta[1] - kPi / 2.0;
  return {p.l1_m * std::cos(t1) + p.l2_m * std::sin(t12), p.l1_m * std::sin(t1) - p.l2_m * std::cos(t12)};
}

double bucket_angle(const JointVector& theta) noexcept {
  return wrap_pi(theta[2] - theta[0] - theta[1] + kPi);
}

ArmPose forward_kinematics(const ArmParameters& p, const JointVector& theta) noexcept {
  ArmPose pose;
  pose.stick_end_m = stick_end_position(p, theta);
  pose.bucket_angle_rad = bucket_angle(theta);
  // Theta is measured clockwise, so the pin -> tip direction is -Theta.
  pose.bucket_tip_m = pose.stick_end_m + p.bucket_tip_m * Eigen::Vector2d(std::cos(pose.bucket_angle_rad),
                                                                          -std::sin(pose.bucket_angle_rad));
  return pose;
}

Eigen::Matrix3d jacobian(const ArmParameters& p, const JointVector& theta) noexcept {
  const double s1 = std::sin(theta[0]);
  const double c1 = std::cos(theta[0]);
  const double s12 = std::sin(theta[0] + theta[1]);
  const double c12 = std::cos(theta[0] + theta[1]);
  Eigen::Matrix3d j;
  // Eq. (3).
  j << p.l2_m * s12 - p.l1_m * s1, p.l2_m * s12, 0.0,  //
      p.l1_m * c1 - p.l2_m * c12, -p.l2_m * c12, 0.0,  //
      -1.0, -1.0, 1.0;
  return j;
}

Eigen::Vector3d task_velocity(const ArmParameters& p, const JointVector& theta,
                              const Eigen::Vector3d& omega) noexcept {
  return jacobian(p, theta) * omega;  // Eq. (4)
}

bool joint_velocity(const ArmParameters& p, const JointVector& theta, const Eigen::Vector3d& task_velocity,
                    Eigen::Vector3d& omega, double min_det) noexcept {
  const Eigen::Matrix3d j = jacobian(p, theta);
  const double det = j.determinant();  // = -l1 l2 sin(theta_2)
  if (!(std::abs(det) >= min_det)) return false;
  omega = j.inverse() * task_velocity;  // fixed-size 3x3: closed form, no allocation
  return true;
}

double singularity_measure(const JointVector& theta) noexcept {
  return std::abs(std::sin(theta[1]));
}

const char* to_string(IkStatus s) noexcept {
  switch (s) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kUnreachable:
      return "target unreachable: farther than l1 + l2 or nearer than |l1 - l2|";
    case IkStatus::kOutsideLimits:
      return "target outside the joint limits";
    case IkStatus::kInvalidInput:
      return "non-finite target";
  }
  return "unknown";
}

bool within_limits(const JointLimits& limits, const JointVector& theta) noexcept {
  return (theta.array() >= limits.lower.array()).all() && (theta.array() <= limits.upper.array()).all();
}

IkStatus inverse_kinematics(const ArmParameters& p, const JointLimits& limits,
                            const Eigen::Vector2d& stick_end_m, double bucket_angle_rad,
                            JointVector& theta) noexcept {
  if (!stick_end_m.allFinite() || !std::isfinite(bucket_angle_rad)) return IkStatus::kInvalidInput;
  const double r2 = stick_end_m.squaredNorm();
  const double c2 = (p.l1_m * p.l1_m + p.l2_m * p.l2_m - r2) / (2.0 * p.l1_m * p.l2_m);
  if (!(c2 > -1.0 && c2 < 1.0)) return IkStatus::kUnreachable;  // also rejects the singular edges
  JointVector t;
  // Law of cosines; theta_2 in (0, pi) is the branch with the boom above the foot-to-stick-end line.
  t[1] = std::acos(c2);
  // Eq. (2) rotated: p = R(theta_1) [l1 - l2 cos t2, -l2 sin t2].
  t[0] = wrap_pi(std::atan2(stick_end_m.y(), stick_end_m.x()) +
                 std::atan2(p.l2_m * std::sin(t[1]), p.l1_m - p.l2_m * std::cos(t[1])));
  t[2] = wrap_pi(bucket_angle_rad + t[0] + t[1] - kPi);
  if (!within_limits(limits, t)) return IkStatus::kOutsideLimits;
  theta = t;
  return IkStatus::kOk;
}

IkStatus inverse_kinematics_tip(const ArmParameters& p, const JointLimits& limits,
                                const Eigen::Vector2d& bucket_tip_m, double bucket_angle_rad,
                                JointVector& theta) noexcept {
  if (!bucket_tip_m.allFinite() || !std::isfinite(bucket_angle_rad)) return IkStatus::kInvalidInput;
  const Eigen::Vector2d stick_end =
      bucket_tip_m -
      p.bucket_tip_m * Eigen::Vector2d(std::cos(bucket_angle_rad), -std::sin(bucket_angle_rad));
  return inverse_kinematics(p, limits, stick_end, bucket_angle_rad, theta);
}

}  // namespace exc::core
