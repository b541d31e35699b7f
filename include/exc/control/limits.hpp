// Motion limits applied to every joint-velocity command, in every mode (docs/OVERVIEW.md "Safety"):
// soft joint limits with a slow-down band, joint speed limits, and a workspace box for the
// bucket tip (depth floor z_min, ceiling z_max, virtual walls x_min / x_max, all in S0).
//
// How a command is limited (limit_joint_velocity):
//   1. speed: if any |omega_i| exceeds max_speed_i, the whole vector is scaled by one factor, so
//      the direction of motion (and a Cartesian path) is kept;
//   2. joints: the speed towards a soft limit is capped, d the distance to the limit less the
//      joint's stop margin (limits.joints.<joint>.stop_margin_deg; 0 at and beyond it), at the worse
//      of two judgements, as the e-fence's (3. below):
//        - the demand:   min(max_speed_i, d / joint_stop_time_s), the old linear band;
//        - the estimate: (d - s_i(w_est)) / (joint_stop_time_s - T_i), s_i(w) = w T_i + w^2 / 2 alpha_i
//          the joint's stopping distance at its *estimated* speed towards the limit (T_i the joint's
//          reaction time: its valve's dead time + spool lag + one period + the estimate's lag;
//          alpha_i limits.joints.<joint>.deceleration_rad_s2). A joint that follows its demand sees
//          the same band as before (joint_stop_time_s is the whole stop: T_i of reaction, then the
//          approach); one whose estimate overshoots its demand (a joint model that is off) is braked
//          by where that speed carries it, and stopped once it can only just stop before the margin.
//      Both are continuous in d and w_est. Motion away from a limit is never reduced, no joint is
//      started or reversed;
//   3. workspace and e-fence: the tip keeps the workspace box and, when the machine file's
//      limits.efence is enabled, the site e-fence (core::EfenceConfig: depth floor, height
//      ceiling, near and far virtual walls, its own band); the stick end keeps the e-fence too
//      (J_stick = Eq. (3)'s first two rows). For each wall, the approach speed of the point
//      n.(J omega) (n the wall's inward normal, J the point's Jacobian) is capped at
//      approach_speed_m_s * d / band, 0 at and beyond the wall: for the workspace box inside its
//      band only, for the e-fence at every distance (a continuous cap: a fast arm is slowed from
//      afar and approaches the fence exponentially, time constant band / approach speed). The
//      e-fence (d counted efence.stop_margin_m inside it) also judges the approach by its stopping
//      distance s(v) = v T + v^2 / 2a (T efence_reaction_time_s: dead time + spool lag + period +
//      estimate lag; a efence.deceleration_m_s2), on the demand and on the *estimated* velocity,
//      the worse kept: the demand v must satisfy v <= k (d - s(v)), and the cap is at most
//      k (d - s(v_est)), k = approach speed / band — so an arm moving faster than it was asked
//      (a joint model that is off, the valve's lag) is braked before the fence, not at it. When it is too
//      high, only the joints whose motion carries the tip into the wall are slowed, by one common factor;
//      joints moving the tip away or along the wall are untouched. No joint is ever reversed or started, so
//      operators are not surprised by motion they did not command.
//   When two walls pull against each other (a joint helping one hurts the other) and 16 rounds
//   of these corrections do not settle (kConflict), the exact answer is computed instead: per-
//   joint factors in [0, 1] keeping the most joint speed with every wall's cap met (a 3-variable
//   linear programme, solved by enumerating its vertices). Every constraint then holds —
//   standing still is always feasible — so the result never drives further into any limit.
//
// Units: rad, rad/s, m, m/s; frames as exc/core/arm_model.hpp. Pure functions: no allocation,
// no locks, no exceptions; safe in the 100 Hz loop.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "exc/core/arm_model.hpp"
#include "exc/core/config_structs.hpp"

namespace exc::core {
struct MachineConfig;
}

namespace exc::control {

/// Box the bucket tip must stay in, in S0 [m]: the machine file's struct, one definition.
using Workspace = core::WorkspaceLimits;

/// The machine file's limits (joints, max_speed_rad_s, workspace: core::LimitsConfig, with its
/// one set of defaults) plus the limiter's own bands.
struct LimitSettings : core::LimitsConfig {
  bool workspace_enabled = true;  ///< false: joint and speed limits only
  /// Time constant of the approach to a soft joint limit [s]: the speed towards it is at most
  /// distance / joint_stop_time_s. It must exceed the time the valve chain needs to stop a joint
  /// (spool lag 60-120 ms + dead time 20-40 ms + sensing ~40 ms), so fast joints get a wider
  /// slow-down band (max_speed * joint_stop_time_s) than slow ones.
  double joint_stop_time_s = 0.3;
  double workspace_band_m = 0.3;    ///< slow-down band inside each wall [m]
  double approach_speed_m_s = 0.5;  ///< tip speed allowed towards a wall at the band edge [m/s]
  // The e-fence's stop margin and deceleration are the machine file's (efence.stop_margin_m,
  // efence.deceleration_m_s2: core::EfenceConfig), as are the soft limits' (joint_stop_margin_rad,
  // joint_deceleration_rad_s2: core::LimitsConfig).
  /// Time from a command to the valves to the arm's reacting [s]: dead time + spool lag of the
  /// slowest joint + one control period + the velocity estimate's lag. limit_settings_from(machine)
  /// takes it from the machine file (velocity_estimate.valves, plc.command_period_s).
  double efence_reaction_time_s = 0.16;
  /// The same for each joint's own valve [s] (the soft joint limits' stopping distance); must stay
  /// below joint_stop_time_s (validate()).
  Eigen::Vector3d joint_reaction_time_s{0.16, 0.16, 0.16};
};

/// Joint, speed and workspace limits of a loaded machine file; bands keep their defaults.
[[nodiscard]] LimitSettings limit_settings_from(const core::LimitsConfig& c) noexcept;
/// The same, with the e-fence's and each joint's reaction time from the machine's valve timing and
/// period.
[[nodiscard]] LimitSettings limit_settings_from(const core::MachineConfig& m) noexcept;

/// nullptr when s is usable, otherwise a static message naming the bad field.
[[nodiscard]] const char* validate(const LimitSettings& s) noexcept;

/// Which limits changed a command (bits of LimitResult::active).
namespace limit_bit {
inline constexpr std::uint32_t kSpeed = 1u << 0;  ///< speed scaling
[[nodiscard]] constexpr std::uint32_t joint_lower(int j) noexcept {
  return 1u << (1 + 2 * j);
}
[[nodiscard]] constexpr std::uint32_t joint_upper(int j) noexcept {
  return 1u << (2 + 2 * j);
}
inline constexpr std::uint32_t kFloor = 1u << 7;          ///< z_min
inline constexpr std::uint32_t kCeiling = 1u << 8;        ///< z_max
inline constexpr std::uint32_t kNearWall = 1u << 9;       ///< x_min
inline constexpr std::uint32_t kFarWall = 1u << 10;       ///< x_max
inline constexpr std::uint32_t kConflict = 1u << 11;      ///< walls conflicted: command zeroed
inline constexpr std::uint32_t kInvalidInput = 1u << 12;  ///< non-finite input: command zeroed
inline constexpr std::uint32_t kEfence = 1u << 13;        ///< the wall was the site e-fence's
inline constexpr std::uint32_t kStickEnd = 1u << 14;      ///< ... kept by the stick end
}  // namespace limit_bit

struct LimitResult {
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  ///< limited joint velocities [rad/s]
  std::uint32_t active = 0;                         ///< limit_bit mask of the limits that acted
};

/// d(tip x, tip z)/d(theta) [m/rad]: Eq. (3)'s stick-end rows plus the bucket link's rotation
/// (core::bucket_tip_jacobian, the templated kinematics).
[[nodiscard]] Eigen::Matrix<double, 2, 3> tip_jacobian(const core::ArmParameters& arm,
                                                       const core::JointVector& theta) noexcept;

/// Limits a desired joint-velocity command at the estimated angles theta (see the header notes);
/// omega_estimated: the joints' estimated velocity now [rad/s], which the e-fence judges the
/// approach by as well as by the demand (any non-finite input gives zero, kInvalidInput).
[[nodiscard]] LimitResult limit_joint_velocity(const core::ArmParameters& arm, const LimitSettings& s,
                                               const core::JointVector& theta,
                                               const Eigen::Vector3d& omega_desired,
                                               const Eigen::Vector3d& omega_estimated) noexcept;
/// The same with the arm judged at rest (the demand alone: unit tests, JointTeleop).
[[nodiscard]] LimitResult limit_joint_velocity(const core::ArmParameters& arm, const LimitSettings& s,
                                               const core::JointVector& theta,
                                               const Eigen::Vector3d& omega_desired) noexcept;

}  // namespace exc::control
