// The Cartesian path planner of exc_planning: a CartesianPath (path.hpp) -> inverse kinematics
// (exc_core, analytic) at evenly spaced samples -> validity checks -> time scaling -> a fixed-
// capacity control::JointTrajectory that the joint trajectory controller (Eq. 13) or the dig /
// grade task controller follows.
//
// Validity (PlanStatus, with the reason and where): every sample must be reachable (IK), inside
// the soft joint limits, and keep the bucket tip and the stick end inside the fence (the machine's
// workspace box for the tip, the site e-fence for both; exc/core/config_structs.hpp), and the path
// must start at the arm's current pose (within start_tolerance). A refused request moves nothing.
//
// Time scaling (the path is fixed, only the speed along it, sdot = ds/dt, is chosen):
//   velocity  |theta'_j(s)| sdot <= v_j(theta)  with v_j = speed_fraction * Eq. (9)'s speed at full
//             duty in that direction, and <= the soft limit max_speed_rad_s;
//   pump      sum_j |theta'_j(s)| sdot / vfull_j(theta) <= pump_share: the pump feeds all valves,
//             so when the joints together would ask more flow than it gives, ALL slow by the same
//             factor (the path, i.e. the tip's direction, is kept: one sdot for every joint);
//   accel     |theta''_j sdot^2 + theta'_j sddot| <= a_j, by the forward-backward pass over the
//             samples (the phase-plane method of Bobrow / Shin-McKay, discretised: sdot^2 is
//             piecewise linear in s), starting and ending at rest.
// This is exact for the discretised problem and takes O(samples * joints): no optimiser needed.
//
// Real time: plan() allocates nothing, takes no lock, never throws, and its work is bounded by
// kMaxSamples (measured in docs/PLANNING.md); the daemon plans on its planning worker
// (plan_worker.hpp), never on the loop thread.
// Units: m, rad, rad/s, rad/s^2, s; frame S0.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "exc/control/joint_trajectory_controller.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/core/config_structs.hpp"
#include "exc/core/joint_model.hpp"
#include "exc/planning/path.hpp"

namespace exc::planning {

enum class PlanStatus : std::uint8_t {
  kOk = 0,
  kInvalidRequest,  ///< malformed path or settings (non-finite, empty, too long)
  kUnreachable,     ///< a sample lies beyond the arm's reach
  kOutsideLimits,   ///< reachable only outside the soft joint limits
  kOutsideFence,    ///< the tip or the stick end would cross the workspace box or the e-fence
  kNotAtStart,      ///< the path does not start at the arm's current pose
  kTooFast,         ///< no feasible speed (a joint model gives no speed in a needed direction)
};

[[nodiscard]] const char* to_string(PlanStatus s) noexcept;

struct PlanResult {
  PlanStatus status = PlanStatus::kOk;
  const char* reason = "ok";                          ///< static text naming the rule
  double s_m = 0.0;                                   ///< where on the path it failed [m]
  Eigen::Vector2d where_m = Eigen::Vector2d::Zero();  ///< the path point there [m]
  double duration_s = 0.0;                            ///< kOk: the trajectory's duration [s]
  [[nodiscard]] bool ok() const noexcept { return status == PlanStatus::kOk; }
};

/// Fence: the tip box and the (optional) site e-fence on tip and stick end [m].
struct Fence {
  core::WorkspaceLimits tip;  ///< the machine's workspace box (tip only)
  core::EfenceConfig efence;  ///< the site fence (tip and stick end) when enabled
  double margin_m = 0.0;      ///< a plan must stay this far inside [m]
};

/// Fence of a machine file's limits section.
[[nodiscard]] Fence fence_from(const core::LimitsConfig& limits) noexcept;

/// nullptr when the tip and stick end of theta are inside f, else a static reason.
[[nodiscard]] const char* fence_violation(const core::ArmParameters& arm, const Fence& f,
                                          const core::JointVector& theta) noexcept;

struct PlanSettings {
  core::JointLimits joints;                         ///< soft joint limits [rad]
  Eigen::Vector3d max_speed_rad_s{0.8, 1.0, 2.0};   ///< soft speed limits [rad/s]
  Eigen::Vector3d max_accel_rad_s2{0.8, 1.0, 2.0};  ///< per joint [rad/s^2]
  double speed_fraction = 0.7;        ///< of Eq. (9)'s full-duty speed: headroom for the feedback [1]
  double pump_share = 1.4;            ///< the pump's flow in full-duty single-joint flows [1]
  double sample_spacing_m = 0.06;     ///< path parameter between samples [m]
  double start_tolerance_rad = 0.05;  ///< the path's start vs the current pose, per joint [rad]
  Fence fence;
};

[[nodiscard]] const char* validate(const PlanSettings& s) noexcept;

/// The planner's settings from a machine file's limits section (joints, speeds, fence).
[[nodiscard]] PlanSettings plan_settings_from(const core::LimitsConfig& limits) noexcept;

class Planner {
 public:
  /// Samples per plan (and points per trajectory): one JointTrajectory.
  static constexpr int kMaxSamples = control::JointTrajectory::kCapacity;

  /// Copies the settings and models (configure time).
  Planner(const core::ArmParameters& arm, const core::JointModels& models, const PlanSettings& s) noexcept;

  /// Plans `path` starting from the arm at `theta_now` into `out` (overwritten). For a kFree
  /// bucket, theta_3 is held at theta_now's. Allocation-free, bounded. On failure `out` is empty.
  PlanResult plan(const CartesianPath& path, const core::JointVector& theta_now,
                  control::JointTrajectory& out) noexcept;

  /// IK of one path point: kTip / kStickEnd with bucket angle Theta, or (free) theta_3 held at
  /// theta3_hold_rad. kOk or why not.
  [[nodiscard]] core::IkStatus solve(PathPoint point, BucketMode bucket, const Eigen::Vector2d& p,
                                     double bucket_rad, double theta3_hold_rad, const core::JointVector& seed,
                                     core::JointVector& theta) const noexcept;

  /// Joint-space move from `from` to `to` (a straight line in theta), time-scaled as plan() is;
  /// checked against limits and fence at every sample. For bridges (the dig's early exit).
  PlanResult plan_joint_move(const core::JointVector& from, const core::JointVector& to,
                             control::JointTrajectory& out) noexcept;

  [[nodiscard]] const PlanSettings& settings() const noexcept { return s_; }
  [[nodiscard]] const core::ArmParameters& arm() const noexcept { return arm_; }

 private:
  PlanResult time_scale(int n, control::JointTrajectory& out) noexcept;

  core::ArmParameters arm_;
  core::JointModels models_;
  PlanSettings s_;
  const char* settings_error_ = nullptr;
  // Work arrays (fixed size: the planner is allocation-free).
  std::array<double, kMaxSamples> s_at_{};
  std::array<core::JointVector, kMaxSamples> theta_{};
  std::array<core::JointVector, kMaxSamples> d1_{};  // dtheta/ds
  std::array<core::JointVector, kMaxSamples> d2_{};  // d2theta/ds2
  std::array<double, kMaxSamples> sdot_max_{};
  std::array<double, kMaxSamples> sdot_{};
};

}  // namespace exc::planning
