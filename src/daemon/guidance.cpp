#include "guidance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "exc/control/limits.hpp"
#include "exc/control/modes.hpp"
#include "exc/planning/tasks.hpp"
#include "loop_mapping.hpp"

namespace exc::daemon {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void set_design(lcm::GuidanceSnapshot& g, std::int8_t kind, std::int64_t seq,
                std::initializer_list<Eigen::Vector2d> points) noexcept {
  g.design_kind = kind;
  g.design_task_seq = seq;
  g.design_points = 0;
  for (const Eigen::Vector2d& p : points) {
    if (static_cast<std::size_t>(g.design_points) >= lcm::GuidanceSnapshot::kDesignPoints) break;
    const auto i = static_cast<std::size_t>(g.design_points++);
    g.design_x[i] = p.x();
    g.design_z[i] = p.y();
  }
}

}  // namespace

GuidanceFiller::GuidanceFiller(const core::MachineConfig& machine) noexcept
    : arm_(machine.arm), limits_(machine.limits) {
  g_.boom_m = arm_.l1_m;
  g_.stick_m = arm_.l2_m;
  g_.bucket_tip_m = arm_.bucket_tip_m;
  const core::WorkspaceLimits& w = limits_.workspace;
  g_.workspace_x_min = w.x_min_m;
  g_.workspace_x_max = w.x_max_m;
  g_.workspace_z_min = w.z_min_m;
  g_.workspace_z_max = w.z_max_m;
  const core::EfenceConfig& f = limits_.efence;
  g_.efence_enabled = f.enabled;
  g_.efence_near_wall = f.near_wall_m;
  g_.efence_far_wall = f.far_wall_m;
  g_.efence_floor = f.depth_floor_m;
  g_.efence_ceiling = f.height_ceiling_m;
  g_.cut_fill_m = kNaN;
  g_.bucket_target_rad = kNaN;
  g_.limit_distance_m = kNaN;
}

void GuidanceFiller::note_task(const lcm::TaskCommand& t, const TaskStatus& answer) noexcept {
  if (answer.state == TaskState::kRejected || answer.state == TaskState::kFailed) return;
  if (t.kind == lcm::TaskKind::kGrade) {
    const planning::GradeRequest r = to_grade_request(t);
    set_design(g_, exc::guidance_t::DESIGN_GRADE, t.seq, {r.start, planning::grade_end(r)});
  } else if (t.kind == lcm::TaskKind::kDig) {
    planning::DigRequest r;
    if (to_dig_request(t, r) != nullptr) return;
    // The cut as the planner lays it out (docs/PLANNING.md "Dig geometry"): down from the point at
    // psi below the horizontal to the full depth of every cycle, then the drag towards the cab.
    const planning::DigSettings s = planning::dig_settings_for(arm_);
    const double psi = std::clamp(s.penetrate_rake_rad - s.penetrate_clearance_rad, 0.15, 1.4);
    const double depth = r.depth_m * std::max(1, r.cycles);
    const Eigen::Vector2d bottom(r.point.x() - depth / std::tan(psi), r.point.y() - depth);
    set_design(g_, exc::guidance_t::DESIGN_DIG, t.seq,
               {r.point, bottom, Eigen::Vector2d(bottom.x() - s.drag_length_m, bottom.y())});
  }
}

double cut_fill_m(const lcm::GuidanceSnapshot& g, double tip_x, double tip_z) noexcept {
  if (!std::isfinite(tip_x) || !std::isfinite(tip_z)) return kNaN;
  const int n = std::min<int>(g.design_points, static_cast<int>(lcm::GuidanceSnapshot::kDesignPoints));
  for (int i = 0; i + 1 < n; ++i) {
    const auto a = static_cast<std::size_t>(i), b = a + 1;
    const double x0 = g.design_x[a], x1 = g.design_x[b];
    const double lo = std::min(x0, x1), hi = std::max(x0, x1);
    if (tip_x < lo || tip_x > hi) continue;
    // A vertical stretch (x0 == x1) has no single z at the tip's x: the next stretch decides.
    if (hi - lo < 1e-9) continue;
    const double u = (tip_x - x0) / (x1 - x0);
    return tip_z - (g.design_z[a] + u * (g.design_z[b] - g.design_z[a]));
  }
  return kNaN;
}

void GuidanceFiller::fill_nearest_wall(const core::EstimatedState& est) noexcept {
  const Eigen::Vector2d tip = est.pose.bucket_tip_m;
  const Eigen::Vector2d stick = est.pose.stick_end_m;
  double best = std::numeric_limits<double>::infinity();
  const char* name = "";
  auto consider = [&](double d, const char* what) {
    if (std::isfinite(d) && d < best) {
      best = d;
      name = what;
    }
  };
  const core::WorkspaceLimits& w = limits_.workspace;
  consider(tip.y() - w.z_min_m, "workspace floor");
  consider(w.z_max_m - tip.y(), "workspace ceiling");
  consider(tip.x() - w.x_min_m, "workspace near wall");
  consider(w.x_max_m - tip.x(), "workspace far wall");
  if (limits_.efence.enabled) {
    const core::EfenceConfig& f = limits_.efence;
    // The fence is kept by the stick end as well as the tip: the lower / nearer of the two counts.
    consider(std::min(tip.y(), stick.y()) - f.depth_floor_m, "e-fence floor");
    consider(f.height_ceiling_m - std::max(tip.y(), stick.y()), "e-fence ceiling");
    consider(std::min(tip.x(), stick.x()) - f.near_wall_m, "e-fence near wall");
    consider(f.far_wall_m - std::max(tip.x(), stick.x()), "e-fence far wall");
  }
  g_.limit_distance_m = std::isfinite(best) ? best : kNaN;
  lcm::set_text(g_.limit_nearest, name);
}

void GuidanceFiller::fill_limit_text() noexcept {
  namespace lb = control::limit_bit;
  const std::uint32_t bits = static_cast<std::uint32_t>(g_.limit_bits);
  static constexpr const char* kJoint[3] = {"boom", "stick", "bucket"};
  char text[64] = "";
  if (bits & lb::kInvalidInput) {
    std::snprintf(text, sizeof text, "limits: invalid input, stopped");
  } else if (bits & lb::kConflict) {
    std::snprintf(text, sizeof text, "limits: walls in conflict, stopped");
  } else if (bits & (lb::kFloor | lb::kCeiling | lb::kNearWall | lb::kFarWall)) {
    std::snprintf(text, sizeof text, "%s %.2f m", g_.limit_nearest.data(), g_.limit_distance_m);
  } else {
    for (int j = 0; j < 3 && text[0] == '\0'; ++j) {
      if (bits & lb::joint_lower(j)) std::snprintf(text, sizeof text, "%s lower soft limit", kJoint[j]);
      if (bits & lb::joint_upper(j)) std::snprintf(text, sizeof text, "%s upper soft limit", kJoint[j]);
    }
    if (text[0] == '\0' && (bits & lb::kSpeed)) std::snprintf(text, sizeof text, "joint speed limit");
  }
  lcm::set_text(g_.limit_text, text);
}

const lcm::GuidanceSnapshot& GuidanceFiller::fill(std::int64_t now_ns, std::int64_t seq,
                                                  const core::EstimatedState& est,
                                                  const control::SupervisorOutput& sup,
                                                  const control::ModeManagerOutput& out,
                                                  const control::DigGradeController& task, bool task_running,
                                                  double bucket_target_rad) noexcept {
  g_.time_ns = now_ns;
  g_.seq = seq;
  g_.cut_fill_m = cut_fill_m(g_, est.pose.bucket_tip_m.x(), est.pose.bucket_tip_m.y());
  g_.bucket_target_rad =
      task_running && g_.design_kind == exc::guidance_t::DESIGN_GRADE ? bucket_target_rad : kNaN;
  const control::TaskPhase phase = task_running ? task.phase() : control::TaskPhase::kNone;
  g_.phase = static_cast<std::int8_t>(phase);
  lcm::set_text(g_.phase_name, phase == control::TaskPhase::kNone ? "" : control::to_string(phase));
  g_.limit_bits = static_cast<std::int32_t>(out.limits);
  fill_nearest_wall(est);
  fill_limit_text();
  // The latched fault, else why this cycle may not move; EXC_STATE's fault_text has the numbers.
  const control::Fault why = sup.fault != control::Fault::kNone ? sup.fault : sup.inhibit;
  lcm::set_text(g_.stop_rule, sup.motion_allowed ? "" : control::to_string(why));
  return g_;
}

}  // namespace exc::daemon
