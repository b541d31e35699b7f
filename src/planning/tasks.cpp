#include "exc/planning/tasks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>

namespace exc::planning {
namespace {

PlanResult refused(PlanStatus st, const char* why) noexcept {
  PlanResult r;
  r.status = st;
  r.reason = why;
  return r;
}

Eigen::Vector2d stick_end_for(const core::ArmParameters& arm, const Eigen::Vector2d& tip,
                              double theta_big) noexcept {
  return tip - arm.bucket_tip_m * Eigen::Vector2d(std::cos(theta_big), -std::sin(theta_big));
}

// Plans `path` from `theta` and appends it as a segment; `theta` becomes the segment's end pose.
// A path shorter than a millimetre (the arm is already there) is skipped.
PlanResult add(Planner& planner, control::TaskPlan& out, control::TaskPhase phase, bool stall_watch,
               const CartesianPath& path, core::JointVector& theta,
               control::JointTrajectory& scratch) noexcept {
  if (path.length() < 1e-3) return PlanResult{};
  PlanResult r = planner.plan(path, theta, scratch);
  if (!r.ok()) return r;
  if (!out.push(phase, stall_watch, scratch))
    return refused(PlanStatus::kInvalidRequest, "too many task segments");
  theta = scratch.points[static_cast<std::size_t>(scratch.count - 1)].theta;
  return r;
}

// The approach: a straight tip line with the bucket turning, or — when that line leaves the limits
// or the fence (the arm is folded or stretched elsewhere) — a straight line in joint space to the
// same pose, checked against the fence sample by sample.
PlanResult add_approach(Planner& planner, control::TaskPlan& out, const CartesianPath& path,
                        core::JointVector& theta, control::JointTrajectory& scratch) noexcept {
  if (path.length() < 1e-3) return PlanResult{};
  PlanResult r = planner.plan(path, theta, scratch);
  if (!r.ok() && r.status != PlanStatus::kNotAtStart && r.status != PlanStatus::kInvalidRequest) {
    Eigen::Vector2d goal;
    double tb = 0.0;
    path.sample(path.length(), goal, tb);
    core::JointVector target;
    if (planner.solve(path.point, path.bucket, goal, tb, theta[2], theta, target) != core::IkStatus::kOk)
      return r;
    const PlanResult j = planner.plan_joint_move(theta, target, scratch);
    if (!j.ok()) return r;  // the Cartesian line's reason names the first problem
    r = j;
  }
  if (!r.ok()) return r;
  if (!out.push(control::TaskPhase::kApproach, false, scratch)) {
    return refused(PlanStatus::kInvalidRequest, "too many task segments");
  }
  theta = scratch.points[static_cast<std::size_t>(scratch.count - 1)].theta;
  return r;
}

// The lead-in's start (GradeSettings::lead_in_m): beyond the start, above the line.
Eigen::Vector2d lead_in_start(const GradeRequest& r, const GradeSettings& s) noexcept {
  const Eigen::Vector2d dir = (grade_end(r) - r.start).normalized();
  return r.start - s.lead_in_m * dir + Eigen::Vector2d(0.0, s.lead_in_m * std::tan(s.lead_in_rad));
}

// The lower's start: clearance_m above the lead-in's start and, away from the cab, on the line
// that comes down onto it entry_clearance_rad below the locked bucket's rake (not vertically):
// soil above the line (a spoil pile, a ridge the dig left) is met by the edge, which cuts it with
// the floor clear behind it, as in the dig's penetration. A vertical lower pressed the floor down
// onto such soil (docs/SOIL.md Eq. S12's bearing: the boom at relief, 58 kN up on the bucket, in
// .ci/demo's grade after its dig), and the warp held the reference there for ever.
// entry_h [m] is the height above the lead-in's start it comes from (clearance_m, or less where the
// line out from there leaves the reach or the limits; 0: the approach ends on the lead-in's start).
Eigen::Vector2d lower_start(const core::ArmParameters& arm, const GradeRequest& r, const GradeSettings& s,
                            double theta_big, double entry_h) noexcept {
  const double rake = M_PI - arm.bucket_bottom_rad - theta_big;
  const double entry = std::clamp(rake - s.entry_clearance_rad, s.lead_in_rad, 1.3);
  return lead_in_start(r, s) + entry_h * Eigen::Vector2d(1.0 / std::tan(entry), 1.0);
}

// The smallest joint-limit margin along the grade line (and its lead-in) with the bucket at
// theta_big [rad]; -infinity when a sample is unreachable, beyond a limit or outside the fence.
double grade_margin(const Planner& planner, const GradeRequest& r, const GradeSettings& s, double theta_big,
                    double entry_h) noexcept {
  const Eigen::Vector2d a = r.start;
  const Eigen::Vector2d b = grade_end(r);
  const core::JointLimits& lim = planner.settings().joints;
  double margin = std::numeric_limits<double>::infinity();
  core::JointVector th = core::JointVector::Zero();
  constexpr int kSamples = 12;
  for (int k = -3; k <= kSamples; ++k) {
    const Eigen::Vector2d p = k == -3
                                  ? Eigen::Vector2d(b + Eigen::Vector2d(0.0, s.clearance_m))  // lifted off
                              : k == -2 ? lower_start(planner.arm(), r, s, theta_big, entry_h)
                              : k == -1 ? lead_in_start(r, s)
                                        : a + (b - a) * (static_cast<double>(k) / kSamples);
    if (planner.solve(PathPoint::kTip, BucketMode::kFixed, p, theta_big, 0.0, th, th) !=
        core::IkStatus::kOk) {
      return -std::numeric_limits<double>::infinity();
    }
    if (fence_violation(planner.arm(), planner.settings().fence, th) != nullptr) {
      return -std::numeric_limits<double>::infinity();
    }
    margin = std::min(margin, std::min((th - lim.lower).minCoeff(), (lim.upper - th).minCoeff()));
  }
  return margin;
}

}  // namespace

DigSettings dig_settings_for(const core::ArmParameters& arm) noexcept {
  DigSettings s;
  const double k = std::clamp((arm.l1_m + arm.l2_m) / 8.625, 0.2, 3.0);
  s.approach_height_m *= k;
  s.drag_length_m *= k;
  s.lift_clearance_m *= k;
  s.dump_height_m *= k;
  s.default_dump_offset_m *= k;
  return s;
}

double bucket_angle_for_rake(const core::ArmParameters& arm, double rake_rad) noexcept {
  // The floor (heel -> edge) points at Theta + bucket_bottom clockwise from +x; travelling towards
  // the cab (-x) its rake is pi - (Theta + bucket_bottom).
  return M_PI - arm.bucket_bottom_rad - rake_rad;
}

Eigen::Vector2d grade_end(const GradeRequest& g) noexcept {
  return g.start + g.length_m * Eigen::Vector2d(-std::cos(g.slope_rad), std::sin(g.slope_rad));
}

const char* validate(const DigRequest& r) noexcept {
  if (!r.point.allFinite()) return "dig: the excavation point is not finite";
  static_assert(kMinDigDepthM == 0.05 && kMaxDigDepthM == 2.0, "the reason below names them");
  if (!(r.depth_m >= kMinDigDepthM && r.depth_m <= kMaxDigDepthM))
    return "dig: depth_m must be in [0.05, 2] m";
  if (r.has_dump && !r.dump.allFinite()) return "dig: the dump point is not finite";
  if (r.cycles < 1 || r.cycles > DigSettings::kMaxCycles) return "dig: cycles must be 1..10";
  if (std::isnan(r.dug_m) != std::isnan(r.layer_m)) return "dig: dug_m and layer_m are set together";
  if (!std::isnan(r.dug_m) && !(r.dug_m >= 0.0 && r.dug_m <= 20.0 && r.layer_m > 0.0 && r.layer_m <= 2.0)) {
    return "dig: dug_m must be in [0, 20] m and layer_m in (0, 2] m";
  }
  return nullptr;
}

double arm_reach_m(const core::ArmParameters& arm) noexcept {
  return arm.l1_m + arm.l2_m + arm.bucket_tip_m;
}

namespace {

// The first of `points` beyond the reach, reported into buf; nullptr when all are within it.
const char* reach_reason(const core::ArmParameters& arm, const char* task,
                         std::initializer_list<Eigen::Vector2d> points, std::span<char> buf) noexcept {
  const double reach = arm_reach_m(arm);
  for (const Eigen::Vector2d& p : points) {
    // Compared by coordinate first: the norm of (1e300, 1e300) overflows to inf, which would
    // still be "beyond", but a finite reason reads better from the coordinates themselves.
    if (std::abs(p.x()) <= reach && std::abs(p.y()) <= reach && p.norm() <= reach) continue;
    if (buf.empty()) return "out of reach";
    std::snprintf(buf.data(), buf.size(), "%s: out of reach: x=%.3g z=%.3g m, arm's reach %.3g m", task,
                  p.x(), p.y(), reach);
    return buf.data();
  }
  return nullptr;
}

}  // namespace

const char* check_reach(const core::ArmParameters& arm, const DigRequest& r, std::span<char> buf) noexcept {
  const Eigen::Vector2d bottom = r.point - Eigen::Vector2d(0.0, r.depth_m);
  if (r.has_dump) return reach_reason(arm, "dig", {r.point, bottom, r.dump}, buf);
  return reach_reason(arm, "dig", {r.point, bottom}, buf);
}

const char* check_reach(const core::ArmParameters& arm, const GradeRequest& r, std::span<char> buf) noexcept {
  return reach_reason(arm, "grade", {r.start, grade_end(r)}, buf);
}

const char* validate(const GradeRequest& r) noexcept {
  if (!r.start.allFinite()) return "grade: the start point is not finite";
  if (!(std::abs(r.slope_rad) <= 0.8)) return "grade: |slope_rad| must be <= 0.8 rad";
  if (!(r.length_m > 0.0 && r.length_m <= 8.0)) return "grade: length_m must be in (0, 8] m";
  return nullptr;
}

namespace {

// The cut of one dig cycle (docs/PLANNING.md): where the edge enters, reaches depth and ends the drag.
struct DigLine {
  double surface = 0.0;     // the excavation point's height [m]
  double theta_pen = 0.0;   // Theta through the penetration [rad]
  double theta_drag = 0.0;  // Theta at the drag's end [rad]
  Eigen::Vector2d a;        // the approach's end, above the entry on the line [m]
  Eigen::Vector2d b;        // the penetration's end, at the cycle's depth [m]
  Eigen::Vector2d c;        // the drag's end [m]
};

// The geometry alone, separate from the search for a dump pose and from the planning of the legs.
DigLine dig_line(const core::ArmParameters& arm, const DigRequest& r, const DigSettings& s,
                 int cycle) noexcept {
  DigLine g;
  g.surface = r.point.y();
  // The edge enters at the point and runs down a line psi below the horizontal, psi =
  // penetrate_rake - clearance, so the floor, rising behind the edge at the rake, stays above the
  // edge's own cut. Cycle k runs down the same line to (k+1) depth (the earlier cycles' slope is
  // already cut: that stretch meets no soil), then drags at that depth.
  const double psi = std::clamp(s.penetrate_rake_rad - s.penetrate_clearance_rad, 0.15, 1.4);
  g.theta_pen = bucket_angle_for_rake(arm, s.penetrate_rake_rad);
  g.theta_drag = bucket_angle_for_rake(arm, s.drag_rake_rad);
  const double bottom = g.surface - (std::isnan(r.dug_m) ? (cycle + 1) * r.depth_m : r.dug_m + r.layer_m);
  // Cycle k > 0 enters the line where the cycles before it left off (dug below the point), not at
  // the surface: the stretch above was cut already, and above the surface lies the spoil the earlier
  // dumps spread towards the point (family:11's second penetration met it: warp 0.09, 2.3 s against
  // 1.3 s). The approach ends approach_height_m above that entry, on the line, in the open cut.
  const double dug = std::isnan(r.dug_m) ? cycle * r.depth_m : r.dug_m;
  g.a = Eigen::Vector2d(r.point.x() - dug / std::tan(psi) + s.approach_height_m / std::tan(psi),
                        g.surface - dug + s.approach_height_m);
  g.b = Eigen::Vector2d(r.point.x() - (g.surface - bottom) / std::tan(psi), bottom);
  g.c = Eigen::Vector2d(g.b.x() - s.drag_length_m, g.b.y());
  return g;
}

// Where the bucket is carried to and curled out.
struct DumpPose {
  bool found = false;
  Eigen::Vector2d over_dump;  // the stick end over the dump point [m]
  double carry = 0.0;         // Theta carried there [rad]
  double dump_angle = 0.0;    // Theta curled out to [rad]
};

// A bounded search over dump points, heights and bucket angles: separate because it only asks the
// planner's inverse kinematics, and the legs are planned once it has an answer.
DumpPose find_dump_pose(const Planner& planner, const DigRequest& r, const DigSettings& s, double surface,
                        const core::JointVector& theta_now) noexcept {
  const core::ArmParameters& arm = planner.arm();
  // Without a dump point: default_dump_offset_m beyond the point, or (not reachable there) the
  // nearest of +-0.2, +-0.4, +-0.6 of it in reach-scaled steps (smaller and larger machines).
  Eigen::Vector2d dump =
      r.has_dump ? r.dump : Eigen::Vector2d(r.point.x() + s.default_dump_offset_m, surface);
  const double dump_step = 0.4 * s.default_dump_offset_m;
  DumpPose d;
  d.over_dump = Eigen::Vector2d(dump.x(), dump.y());
  d.dump_angle = s.dump_angle_rad;
  d.carry = s.curl_angle_rad;
  const double carry_min = bucket_angle_for_rake(arm, s.carry_rake_max_rad);
  const core::JointLimits& lim = planner.settings().joints;
  // Theta reachable with the stick end at `p`, the bucket joint margin_rad inside both its limits
  // (the cylinder's end stop jolts the arm: curled in and out well before it).
  auto bucket_fits = [&](const Eigen::Vector2d& p, double tb) {
    core::JointVector th;
    return planner.solve(PathPoint::kStickEnd, BucketMode::kFixed, p, tb, 0.0, theta_now, th) ==
               core::IkStatus::kOk &&
           th[2] >= lim.lower[2] + s.dump_limit_margin_rad && th[2] <= lim.upper[2] - s.dump_limit_margin_rad;
  };
  bool& found = d.found;
  for (int shift = 0; shift <= (r.has_dump ? 0 : 6) && !found; ++shift) {
    const int sign = shift % 2 == 1 ? -1 : 1;
    if (!r.has_dump) dump.x() = r.point.x() + s.default_dump_offset_m + sign * ((shift + 1) / 2) * dump_step;
    // Over the dump point: the lowest stick-end height (bounded scan) at which the bucket, carried
    // as far curled as its joint allows there (curl_angle_rad, or less, in 0.1 rad steps, down to
    // the floor level, carry_rake_max_rad: the XE75D's bucket joint cannot curl to 3.0 rad with
    // the stick reaching out over the dump point; a floor no lower at the edge than at the heel
    // still holds the load), curls out to the dump angle (dump_angle,
    // or up to 0.5 rad less far on a smaller machine: most of the load still leaves), the tip's
    // circle about the pin (its lowest point a tip radius below it) dump_height_m above the dump
    // point, every pose of the curl-out inside the limits and the fence.
    const double dump_floor = dump.y() + arm.bucket_tip_m + s.dump_height_m;
    for (int k = 0; k <= 40 && !found; ++k) {
      d.over_dump = Eigen::Vector2d(dump.x(), std::max(dump_floor, surface + s.lift_clearance_m) + 0.1 * k);
      bool have_carry = false;
      for (int n = 0; !have_carry && s.curl_angle_rad - 0.1 * n >= carry_min - 1e-9; ++n) {
        d.carry = s.curl_angle_rad - 0.1 * n;
        have_carry = bucket_fits(d.over_dump, d.carry);
      }
      if (!have_carry) continue;
      bool have_dump = false;
      for (int step = 0; step <= 5 && !have_dump; ++step) {
        d.dump_angle = s.dump_angle_rad + 0.1 * step;
        have_dump = bucket_fits(d.over_dump, d.dump_angle);
      }
      if (!have_dump) continue;
      found = true;
      for (int i = 1; i < 8 && found; ++i) {
        const double tb = d.carry + (d.dump_angle - d.carry) * i / 8.0;
        core::JointVector th;
        found = planner.solve(PathPoint::kStickEnd, BucketMode::kFixed, d.over_dump, tb, 0.0, theta_now,
                              th) == core::IkStatus::kOk &&
                fence_violation(arm, planner.settings().fence, th) == nullptr;
      }
    }
  }
  return d;
}

}  // namespace

PlanResult plan_dig_cycle(Planner& planner, const DigRequest& r, const DigSettings& s, int cycle,
                          const core::JointVector& theta_now, control::TaskPlan& out) noexcept {
  out = control::TaskPlan{};
  if (const char* e = validate(r)) return refused(PlanStatus::kInvalidRequest, e);
  if (cycle < 0 || cycle >= r.cycles) return refused(PlanStatus::kInvalidRequest, "dig: cycle out of range");
  const core::ArmParameters& arm = planner.arm();
  const DigLine g = dig_line(arm, r, s, cycle);
  const double surface = g.surface;
  const double theta_pen = g.theta_pen;
  const double theta_drag = g.theta_drag;
  const DumpPose dp = find_dump_pose(planner, r, s, surface, theta_now);
  if (!dp.found) {
    return refused(PlanStatus::kUnreachable, "dig: no height over the dump point lets the bucket curl out");
  }
  const Eigen::Vector2d& over_dump = dp.over_dump;
  const double carry = dp.carry;
  const double dump_angle = dp.dump_angle;

  // The legs, each planned from where the previous one ends.
  core::JointVector theta = theta_now;
  const core::ArmPose now = core::forward_kinematics(arm, theta_now);
  control::JointTrajectory scratch;
  PlanResult last;
  auto tip_path = [&](const Eigen::Vector2d& from, double b0) {
    CartesianPath p;
    p.point = PathPoint::kTip;
    p.bucket = BucketMode::kScheduled;
    p.start = from;
    p.bucket_start_rad = b0;
    p.bucket_tip_m = arm.bucket_tip_m;
    return p;
  };
  auto stick_end_path = [&](const Eigen::Vector2d& from, double b0) {
    CartesianPath p;
    p.point = PathPoint::kStickEnd;
    p.bucket = BucketMode::kScheduled;
    p.start = from;
    p.bucket_start_rad = b0;
    p.bucket_tip_m = arm.bucket_tip_m;
    return p;
  };
  {  // approach
    CartesianPath p = tip_path(now.bucket_tip_m, now.bucket_angle_rad);
    (void)p.line_to(g.a, theta_pen);
    if (!(last = add_approach(planner, out, p, theta, scratch)).ok()) return last;
  }
  {  // penetrate
    CartesianPath p = tip_path(g.a, theta_pen);
    (void)p.line_to(g.b, theta_pen);
    if (!(last = add(planner, out, control::TaskPhase::kPenetrate, true, p, theta, scratch)).ok())
      return last;
  }
  {  // drag
    CartesianPath p = tip_path(g.b, theta_pen);
    (void)p.line_to(g.c, theta_drag);
    if (!(last = add(planner, out, control::TaskPhase::kDrag, true, p, theta, scratch)).ok()) return last;
  }
  const Eigen::Vector2d se_c = stick_end_for(arm, g.c, theta_drag);
  {  // curl: the stick end stands, the bucket closes the cut
    CartesianPath p = stick_end_path(se_c, theta_drag);
    (void)p.rotate_bucket_to(carry);
    if (!(last = add(planner, out, control::TaskPhase::kCurl, false, p, theta, scratch)).ok()) return last;
  }
  // The curl-out starts on the way over the dump point (the phases overlap): the bucket opens to
  // carry_out_rake_rad, the floor tilted towards the edge by less than the soil's angle of repose
  // (the load stays in), while the arm carries it; the dump then has only the rest to turn.
  const double opened = std::clamp(bucket_angle_for_rake(arm, s.carry_out_rake_rad), dump_angle, carry);
  {  // lift out (the bucket fixed while in the ground) and carry over the dump point
    CartesianPath p = stick_end_path(se_c, carry);
    // Straight up to lift_clearance_m above the surface, when the curl has not already taken the
    // stick end higher (it had: the leg went DOWN 0.6 m first, back towards the cut, 2026-12-15).
    const double up = std::min(std::max(se_c.y(), surface + s.lift_clearance_m), over_dump.y());
    if (up - se_c.y() > 1e-3) (void)p.line_to(Eigen::Vector2d(se_c.x(), up), carry);
    (void)p.line_to(over_dump, opened);
    if (!(last = add(planner, out, control::TaskPhase::kLiftOut, false, p, theta, scratch)).ok()) return last;
  }
  out.early_exit_theta = theta;
  out.curl_bucket_angle_rad = carry;
  {  // dump: curl out over the dump point
    CartesianPath p = stick_end_path(over_dump, opened);
    (void)p.rotate_bucket_to(dump_angle);
    out.resume_segment = out.count;
    if (!(last = add(planner, out, control::TaskPhase::kDump, false, p, theta, scratch)).ok()) return last;
  }
  PlanResult r_ok;
  r_ok.duration_s = out.duration_s();
  return r_ok;
}

void adapt_after_cycle(DigRequest& r, const DigSettings& s, int cycle, bool stalled, bool at_depth) noexcept {
  const double dug = std::isnan(r.dug_m) ? cycle * r.depth_m : r.dug_m;  // before this cycle
  const double layer = std::isnan(r.layer_m) ? r.depth_m : r.layer_m;
  if (stalled) {
    // Stalled in the drag: the layer's depth was reached and its cut partly dragged and curled out;
    // the rest of it lies above the next cycle's drag, which collects it.
    r.dug_m = at_depth ? dug + layer : dug;
    r.layer_m = std::max(s.min_layer_fraction * r.depth_m, s.stall_layer_factor * layer);
  } else {
    r.dug_m = dug + layer;
    r.layer_m = layer;
  }
}

namespace {

// The locked bucket angle when the request leaves it open, and the lower's entry height with it:
// a bounded search of its own (grid, then golden section), apart from the legs planned on its answer.
// False when no angle keeps the whole line inside the limits.
bool choose_grade_bucket(const Planner& planner, const GradeRequest& r, const GradeSettings& s,
                         double& entry_h, double& tb) noexcept {
  // The locked bucket angle: the one keeping every joint furthest from its soft limits along the
  // whole line (a maximin over a nonconvex, nonsmooth function of one variable: a grid finds the
  // best basin, golden section refines it; bounded work, no allocation).
  constexpr int kGrid = 36;
  const double step = (s.bucket_max_rad - s.bucket_min_rad) / kGrid;
  std::array<double, kGrid + 1> margin{};
  double best = -std::numeric_limits<double>::infinity();
  for (int f = 3; f >= 0 && !(best > 0.0); --f) {
    entry_h = s.clearance_m * f / 3.0;
    for (int k = 0; k <= kGrid; ++k) {
      margin[static_cast<std::size_t>(k)] = grade_margin(planner, r, s, s.bucket_min_rad + step * k, entry_h);
      best = std::max(best, margin[static_cast<std::size_t>(k)]);
    }
  }
  if (!(best > 0.0)) return false;
  // Near-ties go to the preferred angle (the operator's usual grading attitude).
  double best_tb = s.preferred_bucket_rad;
  bool have = false;
  for (int k = 0; k <= kGrid; ++k) {
    const double t = s.bucket_min_rad + step * k;
    if (margin[static_cast<std::size_t>(k)] < best - 0.02) continue;
    if (!have || std::abs(t - s.preferred_bucket_rad) < std::abs(best_tb - s.preferred_bucket_rad))
      best_tb = t;
    have = true;
  }
  // Golden section on the margin around the chosen grid point.
  double lo = std::max(s.bucket_min_rad, best_tb - step);
  double hi = std::min(s.bucket_max_rad, best_tb + step);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 20; ++it) {
    const double x1 = hi - g * (hi - lo);
    const double x2 = lo + g * (hi - lo);
    if (grade_margin(planner, r, s, x1, entry_h) >= grade_margin(planner, r, s, x2, entry_h)) {
      hi = x2;
    } else {
      lo = x1;
    }
  }
  const double refined = 0.5 * (lo + hi);
  tb = grade_margin(planner, r, s, refined, entry_h) > grade_margin(planner, r, s, best_tb, entry_h) + 0.02
           ? refined
           : best_tb;
  return true;
}

}  // namespace

PlanResult plan_grade(Planner& planner, const GradeRequest& r, const GradeSettings& s,
                      const core::JointVector& theta_now, control::TaskPlan& out,
                      double& bucket_rad) noexcept {
  out = control::TaskPlan{};
  if (const char* e = validate(r)) return refused(PlanStatus::kInvalidRequest, e);
  const core::ArmParameters& arm = planner.arm();
  double tb = r.bucket_angle_rad;
  // The lower's height above the lead-in's start: clearance_m, else (out of reach or limits) the
  // highest of 2/3, 1/3 of it, else 0.
  double entry_h = s.clearance_m;
  if (std::isfinite(tb)) {
    for (int f = 3; f > 0 && !(grade_margin(planner, r, s, tb, entry_h) > 0.0); --f)
      entry_h = s.clearance_m * (f - 1) / 3.0;
  } else if (!choose_grade_bucket(planner, r, s, entry_h, tb)) {
    return refused(PlanStatus::kUnreachable,
                   "grade: no bucket angle lets the tip follow the whole design line inside the limits");
  }
  bucket_rad = tb;
  const Eigen::Vector2d a = r.start;
  const Eigen::Vector2d b = grade_end(r);
  // The lead-in's start: lead_in_m beyond the start (away from the cab), lead_in_rad above the line.
  const Eigen::Vector2d dir = (b - a).normalized();
  const Eigen::Vector2d ramp =
      a - s.lead_in_m * dir + Eigen::Vector2d(0.0, s.lead_in_m * std::tan(s.lead_in_rad));
  const Eigen::Vector2d above_a = lower_start(arm, r, s, tb, entry_h);
  const Eigen::Vector2d above_b(b.x(), b.y() + s.clearance_m);
  core::JointVector theta = theta_now;
  const core::ArmPose now = core::forward_kinematics(arm, theta_now);
  control::JointTrajectory scratch;
  PlanResult last;
  auto path = [&](BucketMode mode, const Eigen::Vector2d& from, double b0) {
    CartesianPath p;
    p.point = PathPoint::kTip;
    p.bucket = mode;
    p.start = from;
    p.bucket_start_rad = b0;
    p.bucket_tip_m = arm.bucket_tip_m;
    return p;
  };
  {
    CartesianPath p = path(BucketMode::kScheduled, now.bucket_tip_m, now.bucket_angle_rad);
    (void)p.line_to(above_a, tb);
    if (!(last = add_approach(planner, out, p, theta, scratch)).ok()) return last;
  }
  {
    CartesianPath p = path(BucketMode::kFixed, above_a, tb);
    (void)p.line_to(ramp);
    if (!(last = add(planner, out, control::TaskPhase::kLower, false, p, theta, scratch)).ok()) return last;
    // The entry settle: the grade starts with the tip on the lead-in's start (GradeSettings).
    if (out.count > 0 &&
        out.segments[static_cast<std::size_t>(out.count - 1)].phase == control::TaskPhase::kLower) {
      out.segments[static_cast<std::size_t>(out.count - 1)].settle_tip_m = s.entry_settle_m;
      out.segments[static_cast<std::size_t>(out.count - 1)].settle_time_s = s.entry_settle_time_s;
    }
  }
  {
    CartesianPath p = path(BucketMode::kFixed, ramp, tb);
    (void)p.line_to(a);
    (void)p.line_to(b);
    if (!(last = add(planner, out, control::TaskPhase::kGrade, false, p, theta, scratch)).ok()) return last;
  }
  {
    CartesianPath p = path(BucketMode::kFixed, b, tb);
    (void)p.line_to(above_b);
    if (!(last = add(planner, out, control::TaskPhase::kLiftOff, false, p, theta, scratch)).ok()) return last;
  }
  PlanResult ok;
  ok.duration_s = out.duration_s();
  return ok;
}

}  // namespace exc::planning
