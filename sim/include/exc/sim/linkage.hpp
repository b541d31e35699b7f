// Planar linkage of the plant: cylinder pin-to-pin lengths as functions of the hinge angles,
// the bucket four-bar, and the joint ranges that the cylinder strokes allow.
//
// Angles are the MuJoCo hinge angles q (see plant_config.hpp: q1 = theta_1, q2 = theta_2 - pi,
// q3 = -theta_3). Positions are in S0 (origin at the boom foot pin C). Pure functions, no
// allocation: safe in the simulation step.
#pragma once

#include <array>
#include <string>

#include "exc/sim/plant_config.hpp"

namespace exc::sim {

/// theta (arm_model.hpp convention) -> MuJoCo hinge angle q, and back.
[[nodiscard]] double theta_to_q(int joint, double theta) noexcept;
[[nodiscard]] double q_to_theta(int joint, double q) noexcept;

/// Joint ranges set by the cylinder strokes (the true end stops), as hinge angles.
struct JointRanges {
  std::array<double, kJoints> q_lower{};  ///< always < q_upper
  std::array<double, kJoints> q_upper{};
  /// +1 when extending the cylinder raises theta_j (boom up, bucket curl), -1 when it lowers it
  /// (stick: extension pulls the stick in).
  std::array<int, kJoints> extend_sign_theta{};
};

/// Every pin of the arm at hinge angles q, in S0 [m].
struct ArmPins {
  Vec2 c, a, b, d, f, e, i, k, j, l, g, tip;
  bool four_bar_closed = false;  ///< false when the bucket linkage cannot be assembled at q3
};

[[nodiscard]] ArmPins arm_pins(const GeometryConfig& g, const std::array<double, kJoints>& q) noexcept;

/// Cylinder pin-to-pin length of `joint` at its hinge angle q [m]. The boom and stick lengths
/// depend only on their own joint; the bucket cylinder goes through the four-bar (rocker on the
/// outer side of the K -> L line). Returns false when the four-bar cannot close.
[[nodiscard]] bool cylinder_length(const GeometryConfig& g, int joint, double q, double& length_m) noexcept;

/// dL/dq by central differences [m/rad]: the moment arm of the cylinder about its joint.
[[nodiscard]] bool cylinder_moment_arm(const GeometryConfig& g, int joint, double q, double& dl_dq) noexcept;

/// G -> L (the bucket's link pin) in the bucket frame: the constant the four-bar closure rotates
/// by q3. The overloads below that take it let a caller that evaluates the linkage every step
/// (the plant) compute its cos and sin once; they give the same bits as the ones without.
[[nodiscard]] Vec2 bucket_link_local(const GeometryConfig& g) noexcept;
[[nodiscard]] bool cylinder_length(const GeometryConfig& g, Vec2 bucket_link_local, int joint, double q,
                                   double& length_m) noexcept;
[[nodiscard]] bool cylinder_moment_arm(const GeometryConfig& g, Vec2 bucket_link_local, int joint, double q,
                                       double& dl_dq) noexcept;

/// Solves for the hinge angles where each cylinder reaches length_min / length_max. Fails (with a
/// reason) when a stroke end is unreachable or the length is not monotonic over the stroke.
[[nodiscard]] bool compute_stroke_limits(const PlantConfig& c, JointRanges& out, std::string& why);

}  // namespace exc::sim
