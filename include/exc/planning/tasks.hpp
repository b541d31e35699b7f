// The dig and grade planners (the paper's Section V-D): the operator's few numbers -> a TaskPlan
// of joint trajectories, one per phase, for control::DigGradeController.
//
// Dig (inputs: the excavation point on the surface (x, z) in S0 and the depth below it; optional
// dump point; cycle k of N digs the layer between k*depth and (k+1)*depth below the point, or,
// after a stalled cycle, a thinner one: adapt_after_cycle). The
// bucket's attitude is set by its rake angle alpha (the floor, edge -> heel, against the
// horizontal on the side the edge travels to; Theta = pi - bucket_bottom - alpha, the floor angle
// bucket_bottom from the machine file): a bucket cuts on its edge with its floor CLEAR of the cut,
// which holds while the edge travels at a smaller angle below the horizontal than the floor rises
// behind it (docs/PLANNING.md "Dig geometry"; a floor below the cut bears on the soil, docs/SOIL.md
// Eq. S12, and stops the arm):
//   approach   tip to approach_height_m above the penetration line, the bucket at penetrate_rake;
//   penetrate  tip down to the depth along a line penetrate_clearance below the floor's angle
//              (the teeth lead, the floor follows in the edge's own cut), entering at the point
//              (cycle k > 0: on the same line at the depth already dug, in the open cut, clear
//              of the spoil the earlier dumps left above the surface);
//   drag       tip along the depth, drag_length_m towards the cab, the rake falling to drag_rake
//              (kept above the angle under which the floor would touch the penetration's slope);
//   curl       stick end still, the bucket curled in to curl_angle_rad (the cut closes), or
//              less where the bucket joint cannot curl so far over the dump point (the
//              carry angle: down to the floor level, carry_rake_max_rad);
//   lift out   stick end straight up to lift_clearance_m above the surface, the bucket fixed,
//              then over the dump point, the bucket opening on the way to carry_out_rake_rad
//              (the curl-out overlaps the carry; nothing spills);
//   dump       stick end still over the dump point, the bucket curled out (the arm plane only: no
//              swing) to dump_angle_rad. The height over the dump point is the lowest (in
//              0.1 m steps) at which the whole curl-out, carry -> dump angle, stays inside the
//              limits, the bucket joint dump_limit_margin_rad inside both its ends, and the tip, at the
//              bottom of its circle about the pin, stays dump_height_m above the dump point (the spoil pile
//              grows there: a bucket that curls out into it digs it up again).
// The early exit of a stall goes from where the bucket is to the lift-out's end pose and resumes
// at the dump. Grade (inputs: start (x, z) on the design line, slope [rad, + = rising towards the
// cab], length towards the cab): approach to clearance above the lead-in's start (and out along
// the entry line), lower onto it along that line, below the locked bucket's rake,
// settle there (GradeSettings::entry_settle_m: the reference stands until the tip is on it),
// the tip down the lead-in ramp into the design line and along it with the bucket locked (Theta
// fixed), lift off. The grade's bucket angle
// is chosen (unless given) as the one keeping the joints furthest from their soft limits along
// the whole line: a bounded 1-D search over a grid, refined by golden section (allocation-free).
//
// Everything here is allocation-free and bounded (the Planner's fixed arrays); the daemon plans on
// its planning worker (plan_worker.hpp), off the loop thread (docs/PLANNING.md). Units: m, rad;
// frame S0.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include <span>
#include "exc/control/dig_grade_controller.hpp"

#include "exc/planning/planner.hpp"

namespace exc::planning {

/// The cut depth a dig accepts [m]: below 5 cm a bucket's teeth only scratch the surface (the
/// edge's own radius and the soil's roughness are of that size), and 2 m is deeper than a
/// penetration line the planner's approach can reach on any arm it serves.
inline constexpr double kMinDigDepthM = 0.05;
inline constexpr double kMaxDigDepthM = 2.0;

struct DigRequest {
  Eigen::Vector2d point = Eigen::Vector2d(6.5, -2.0);  ///< excavation point on the surface [m]
  double depth_m = 0.4;  ///< cut depth below it, kMinDigDepthM..kMaxDigDepthM [m]
  bool has_dump = false;
  Eigen::Vector2d dump = Eigen::Vector2d::Zero();  ///< dump point on the ground [m]
  int cycles = 1;                                  ///< 1..kMaxCycles
  /// Across cycles (adapt_after_cycle, between cycles): the depth below the point the finished
  /// cycles have dug [m], and the next cycle's layer [m]. Both NaN (a new request): cycle k digs
  /// the layer between k and k+1 depths.
  double dug_m = std::nan("");
  double layer_m = std::nan("");
};

struct DigSettings {
  static constexpr int kMaxCycles = 10;
  double approach_height_m = 0.25;        ///< tip above the surface before penetrating [m]
  double penetrate_rake_rad = 1.05;       ///< rake alpha while penetrating (60 deg) [rad]
  double penetrate_clearance_rad = 0.26;  ///< the edge's path this far below the floor's angle [rad]
  double drag_rake_rad = 0.52;            ///< rake at the end of the drag (30 deg) [rad]
  double curl_angle_rad = 3.0;            ///< Theta curled in (where the bucket joint allows) [rad]
  /// ... else less far, down to the floor at this rake (0: level; the load stays in) [rad]
  double carry_rake_max_rad = 0.0;
  /// On the way over the dump point the bucket already opens to this rake (the floor tilted
  /// towards the edge by less than the soil's angle of repose, ~35 deg: the load stays) [rad]
  double carry_out_rake_rad = 0.45;
  double dump_angle_rad = 0.5;          ///< Theta curled out [rad]
  double drag_length_m = 1.3;           ///< along the depth [m]
  double lift_clearance_m = 0.5;        ///< stick end above the surface after the lift [m]
  double dump_limit_margin_rad = 0.15;  ///< the dumped bucket joint this far inside its limit [rad]
  double dump_height_m = 0.9;           ///< the curling-out tip at least this high above the dump point [m]
  double default_dump_offset_m = 0.5;   ///< no dump point: this far beyond the excavation point [m]
  double stall_layer_factor = 0.6;      ///< after a stalled cycle the layer is this much thinner [1]
  double min_layer_fraction = 0.25;     ///< ... but at least this fraction of depth_m [1]
};

/// The dig's lengths scaled by the arm's reach (l1 + l2) against the 8.625 m of the ZE205E the
/// defaults were set on; angles unchanged. What the daemon uses.
/// Theta [rad] of a bucket whose floor makes the rake `rake_rad` with the horizontal, the edge
/// travelling towards the cab (docs/PLANNING.md "Dig geometry").
[[nodiscard]] double bucket_angle_for_rake(const core::ArmParameters& arm, double rake_rad) noexcept;

[[nodiscard]] DigSettings dig_settings_for(const core::ArmParameters& arm) noexcept;

struct GradeRequest {
  Eigen::Vector2d start = Eigen::Vector2d(7.0, -2.0);  ///< start of the design line [m]
  double slope_rad = 0.0;                  ///< to the horizontal, + = rising towards the cab [rad]
  double length_m = 3.0;                   ///< along the line towards the cab, > 0 [m]
  double bucket_angle_rad = std::nan("");  ///< Theta to lock; NaN = the planner chooses
};

struct GradeSettings {
  double clearance_m = 0.3;  ///< approach above the start, lift off [m]
  /// The lead-in: the tip enters the design line along a ramp this long (horizontally, beyond the
  /// start) descending at lead_in_rad, so the edge cuts into the soil with the floor clear instead
  /// of being pushed down onto it (the edge's bearing, docs/SOIL.md Eq. S11, winds up the boom).
  double lead_in_m = 0.5;
  double lead_in_rad = 0.17;  ///< below the rake of the locked bucket (~20 deg) [rad]
  /// The lower onto the lead-in's start descends this far below the locked bucket's rake (from
  /// clearance_m above it, away from the cab), not vertically: the edge leads into any soil above
  /// the line, the floor clear behind it [rad].
  double entry_clearance_rad = 0.26;
  /// The entry settle: at the lower's end the reference stands on the lead-in's start until the
  /// estimated tip is within entry_settle_m of it and the arm is at rest (0: no settle) [m] ...
  double entry_settle_m = 0.01;
  double entry_settle_time_s = 2.0;  ///< ... for at most this long, then the grade starts anyway [s]
  double bucket_min_rad = 1.2;       ///< the search range of the locked Theta [rad]
  double bucket_max_rad = 3.0;
  double preferred_bucket_rad = 2.0;  ///< ties (margins within 0.02 rad) go to the angle nearest this
};

/// The design line's end point [m].
[[nodiscard]] Eigen::Vector2d grade_end(const GradeRequest& g) noexcept;

/// nullptr when the request's numbers are usable, else a static reason.
[[nodiscard]] const char* validate(const DigRequest& r) noexcept;
[[nodiscard]] const char* validate(const GradeRequest& r) noexcept;

/// The farthest the bucket tip gets from the boom foot pin (the origin of S0) in any pose:
/// l1 + l2 + the pin-to-tip distance [m]. The joint limits keep some nearer points out of reach
/// too; the planner names those.
[[nodiscard]] double arm_reach_m(const core::ArmParameters& arm) noexcept;
/// nullptr when every point the request names (dig: the point, the bottom of the cut, the dump
/// point; grade: the line's start and end) is within arm_reach_m, else `buf` holding e.g.
/// "dig: out of reach: x=12.5 z=-2 m, arm's reach 10.1 m" (and returned). No
/// allocation (snprintf into `buf`): callable in the control loop.
const char* check_reach(const core::ArmParameters& arm, const DigRequest& r, std::span<char> buf) noexcept;
const char* check_reach(const core::ArmParameters& arm, const GradeRequest& r, std::span<char> buf) noexcept;

/// One dig cycle (0-based `cycle` of r.cycles) from the arm at theta_now into `out` (overwritten).
PlanResult plan_dig_cycle(Planner& planner, const DigRequest& r, const DigSettings& s, int cycle,
                          const core::JointVector& theta_now, control::TaskPlan& out) noexcept;

/// Stall adaptation across cycles (the first report's "adapts when the soil stalls the bucket"): after
/// `cycle` ended, stalled (the controller skipped the rest of its cut) or not, and for a stalled
/// one whether the stall came in the drag (`at_depth`: the penetration had reached the layer's
/// depth) or in the penetration. A cycle stalled in its penetration did not reach its layer's
/// depth: the next cycle digs that layer again, stall_layer_factor thinner (at least
/// min_layer_fraction of depth_m). A cycle stalled in its drag did reach it and dragged part of its
/// length, and the early exit's curl took that part out: its layer counts as dug, and the next
/// cycle digs the layer below it, as thin as after any stall (digging the same layer again found
/// it gone: a stiff clay member's second cycle filled 0.06 of its bucket). Either way the cycles
/// after it stay that thin (the soil is as hard there); a cycle that was not stalled counts its
/// layer as dug. Call before planning cycle + 1.
void adapt_after_cycle(DigRequest& r, const DigSettings& s, int cycle, bool stalled,
                       bool at_depth = false) noexcept;

/// The grade from the arm at theta_now into `out` (overwritten). `bucket_rad` gets the locked Theta.
PlanResult plan_grade(Planner& planner, const GradeRequest& r, const GradeSettings& s,
                      const core::JointVector& theta_now, control::TaskPlan& out,
                      double& bucket_rad) noexcept;

}  // namespace exc::planning
