// Equivalent joint model of the paper, Section II-B and III-B: omega = omega_m(theta) * v_n(p).
//
// Sign convention: a positive duty p moves its joint towards larger theta (boom up, stick out,
// bucket curl in); duty is a fraction in [-1, 1] here (the PLC frame carries 0.1 % units).
// omega_m(theta) is the joint speed [rad/s] measured at the reference duty +p_ref (or -p_ref for
// the negative direction), v_n(|p|) the cylinder speed normalised to 1 at p_ref (Eq. 9).
//
// Fixed-size storage, no allocation, no exceptions: evaluation is safe in the 100 Hz loop.
#pragma once

#include <array>
#include <cstdint>

namespace exc::core {

/// A polynomial of degree <= 7 with coefficients in ascending order: c0 + c1 x + ... .
struct Polynomial {
  static constexpr int kMaxDegree = 7;
  std::array<double, kMaxDegree + 1> c{};
  int degree = 0;

  [[nodiscard]] double operator()(double x) const noexcept;
  [[nodiscard]] double derivative(double x) const noexcept;
};

/// v_n at the 65 points of the 64-cell grid on [deadzone, 1] that v_n^-1 searches, tabulated once
/// (JointModel::prepare_inverse) so that the loop's inversions do not evaluate v_n 113 times
/// each. It remembers the v_n and dead zone it was built for: an inversion uses it only while they
/// are unchanged (a model edited after preparing falls back to the untabulated search, same
/// numbers), and only where v_n rises through every cell (else the untabulated search too).
struct VnInverseTable {
  static constexpr int kCells = 64;
  std::array<double, kCells + 1> v{};  ///< normalised speed at deadzone + k (1 - deadzone) / 64
  Polynomial for_v_n;                  ///< the v_n it was built for
  double for_deadzone = -1.0;          ///< its dead zone (-1: not built)
  bool rising = false;                 ///< v_n' > 0 on [deadzone, 1] (sampled 8 times a cell)
};

/// One direction (extend or retract) of one joint.
struct JointDirectionModel {
  Polynomial omega_m;      ///< omega_m(theta) [rad/s] at duty +/-p_ref, signed like the motion
  Polynomial v_n;          ///< v_n(|p|), |p| in [deadzone, 1]; v_n(p_ref) = 1; 0 below deadzone
  double deadzone = 0.2;   ///< |duty| at which the joint starts to move (v_n root) [fraction]
  VnInverseTable inverse;  ///< cost only (prepare_inverse): never changes a result beyond 1e-12
};

/// Eq. (9) for one joint, both directions.
struct JointModel {
  double p_ref = 0.6;            ///< reference duty p_m of the omega_m fit [fraction]
  JointDirectionModel positive;  ///< duty > 0, theta increasing
  JointDirectionModel negative;  ///< duty < 0, theta decreasing
  double theta_min_rad = -3.2;   ///< range of theta the omega_m fits are valid on [rad]
  double theta_max_rad = 3.2;

  /// Eq. (9): predicted joint velocity [rad/s] for duty p at angle theta.
  [[nodiscard]] double velocity(double theta_rad, double duty) const noexcept;
  /// omega_m(theta) of the direction of `sign` (>0 positive, <0 negative) [rad/s].
  [[nodiscard]] double omega_m(double theta_rad, double sign) const noexcept;
  /// Eq. (10): feedforward duty p_f = v_n^-1(omega_d / omega_m(theta)), in [-1, 1].
  /// Defined for every finite theta (clamped into [theta_min, theta_max]) and omega_desired, and
  /// non-decreasing in omega_desired: v_n^-1(v) is the smallest |p| whose v_n reaches v, so
  /// even a wiggly fit gives a monotone feedforward. Behaviour around the dead zone: zero demand
  /// (or a non-finite input) gives duty 0; any non-zero demand at least +/-deadzone (the valve
  /// is opened to the edge of its dead zone, which is what compensating it means), so p_f jumps
  /// from 0 to +/-deadzone at omega_desired = 0. Demands beyond the valve's reach saturate at
  /// +/-1. Where the fit's omega_m has the wrong sign (outside its data) the duty is 0.
  [[nodiscard]] double feedforward_duty(double theta_rad, double omega_desired) const noexcept;
  /// v_n^-1 for a normalised speed demand (joint-teleop linearisation, Section IV): the duty
  /// whose cylinder speed is |v| times that at p_ref, signed like v; saturates at +/-1.
  [[nodiscard]] double duty_for_normalised_speed(double v_normalised) const noexcept;
  /// Tabulates v_n for both directions (VnInverseTable) so feedforward_duty and
  /// duty_for_normalised_speed cost a binary search and a few Newton steps instead of 113
  /// evaluations of v_n; results agree with the untabulated search to 1e-12. Configure time
  /// (allocation-free all the same); call again after editing v_n or the dead zone, or not at all.
  void prepare_inverse() noexcept;
};

/// The three joints (boom, stick, bucket).
using JointModels = std::array<JointModel, 3>;

/// A plausible model for a load-sensing machine: v_n linear from the dead zone to 1 at p_ref and
/// omega_m constant. A starting point before exc-fit-joints has measured the machine.
[[nodiscard]] JointModel nominal_joint_model(double omega_pos_rad_s, double omega_neg_rad_s, double deadzone,
                                             double p_ref) noexcept;

}  // namespace exc::core
