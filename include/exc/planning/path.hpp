// Cartesian paths in the arm plane for the bucket tip or the stick end (the stick/bucket pin),
// with the bucket angle Theta free, fixed or scheduled (exc_planning, docs/ARCHITECTURE.md "Rooms").
//
// A path starts at a point with a bucket angle and runs through up to kMaxSegments pieces, each a
// straight line or a circular arc. Pieces may have zero length: a pure bucket rotation (curl or
// dump with the stick end standing still) is a piece whose scheduled bucket angle changes.
//
// Bucket angle (Theta of exc/core/arm_model.hpp, clockwise from +x, rad):
//   kFixed      Theta stays at the start angle (the bucket locked to the horizon, Eq. (15)'s goal);
//   kScheduled  Theta runs linearly, piece by piece, from the previous piece's end angle to this
//               piece's bucket_end_rad (by the path parameter below);
//   kFree       the bucket joint theta_3 stays where it is at the start (the bucket cylinder does
//               not move): the planner chooses Theta, the cheapest motion for the valves.
//
// Path parameter s [m]: arc length of the point, plus bucket_tip_m * |dTheta| for bucket rotation
// (the tip's distance travelled by the rotation alone), so a pure rotation has a length too and
// sampling is even in how far the tip moves.
//
// Units: m, rad; frame S0. Plain values: building and sampling allocate nothing and never throw
// (safe in the 100 Hz loop). Not thread-safe (no shared state).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace exc::planning {

/// Which point of the arm the path is for.
enum class PathPoint : std::uint8_t {
  kTip = 0,       ///< bucket tip
  kStickEnd = 1,  ///< stick/bucket pin (Eq. 2)
};

enum class BucketMode : std::uint8_t {
  kFixed = 0,      ///< Theta constant at the start angle
  kScheduled = 1,  ///< Theta linear per piece to its bucket_end_rad
  kFree = 2,       ///< theta_3 held at its start value
};

struct PathPiece {
  enum class Kind : std::uint8_t { kLine = 0, kArc = 1 };
  Kind kind = Kind::kLine;
  Eigen::Vector2d end = Eigen::Vector2d::Zero();     ///< end point [m] (lines); arcs compute it
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< arcs: centre [m]
  double sweep_rad = 0.0;                            ///< arcs: signed sweep, + = counter-clockwise in S0
  double bucket_end_rad = 0.0;                       ///< kScheduled: Theta at the piece's end [rad]
};

struct CartesianPath {
  static constexpr int kMaxPieces = 16;

  PathPoint point = PathPoint::kTip;
  BucketMode bucket = BucketMode::kFixed;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< [m]
  double bucket_start_rad = 0.0;                    ///< Theta at the start (kFixed, kScheduled) [rad]
  double bucket_tip_m = 1.47;                       ///< pin -> tip [m], for the path parameter
  std::array<PathPiece, kMaxPieces> pieces{};
  int count = 0;

  /// Appends a straight line to `end`; with kScheduled the bucket reaches bucket_end_rad there.
  /// False when full or non-finite.
  bool line_to(const Eigen::Vector2d& end, double bucket_end_rad = 0.0) noexcept;
  /// Appends a circular arc about `center` from the current end, sweeping sweep_rad (+ = ccw).
  bool arc_to(const Eigen::Vector2d& center, double sweep_rad, double bucket_end_rad = 0.0) noexcept;
  /// A pure bucket rotation at the current end point (kScheduled only: a zero-length line).
  bool rotate_bucket_to(double bucket_end_rad) noexcept;

  /// The current end point of the path [m].
  [[nodiscard]] Eigen::Vector2d end_point() const noexcept;
  /// Length of piece i in the path parameter [m] (see the header notes).
  [[nodiscard]] double piece_length(int i) const noexcept;
  /// Total length in the path parameter [m].
  [[nodiscard]] double length() const noexcept;
  /// Point [m] and (kFixed / kScheduled) bucket angle [rad] at path parameter s, clamped to [0, length].
  void sample(double s, Eigen::Vector2d& p, double& bucket_rad) const noexcept;
};

}  // namespace exc::planning
