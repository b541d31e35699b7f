// teleop: Cartesian teleoperation, Eq. (14), in the daemon's loop on the plant (the paper's
// Fig. 11). The "operator" pushes the tip around a rectangle (0.6 m x 0.4 m in the arm plane (in, up, out,
// down), 0.15 m/s along each side, bucket-angle axis centred) through teleop_cmd's Cartesian mode; the error
// is the distance of the plant's true tip to the rectangle the commands describe (from the true start tip),
// averaged over the run.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "bench.hpp"
#include "bounds.hpp"
#include "commission.hpp"

namespace exc::bench {
namespace {

using Vec2 = Eigen::Vector2d;

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - (a + s * ab)).norm();
}

}  // namespace

Result run_teleop(const Options& o) {
  Result r;
  r.title = "Cartesian teleoperation (Eq. 14): a rectangle";
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  LockstepRig rig(plant_without_soil(o.plant_file), m, o.seed);
  r.summary =
      "Cartesian teleop of a 0.6 m x 0.4 m rectangle (in, up, out, down) at 0.15 m/s per side, bucket "
      "angle rate zero, streamed as teleop_cmd in Cartesian mode; mean distance of the true tip to the "
      "commanded rectangle. The machine file used (shipped or commissioned) is named below.";
  if (!rig.engage()) {
    r.notes.push_back("engage failed");
    r.metric("rectangle_mean_tip_error_m", NAN);
    return r;
  }
  const double v = 0.15;
  const double full = control::CartesianTeleopSettings{}.max_task_velocity[0];  // m/s at axis 1
  const double axis = v / full;
  const auto tip = [&] { return Vec2(rig.sim.truth().tip_m[0], rig.sim.truth().tip_m[1]); };
  const Vec2 start = tip();
  const std::array<Vec2, 4> dir{
      {{-1, 0}, {0, 1}, {1, 0}, {0, -1}}};  // in, up, out, down: away from full reach
  const std::array<double, 4> len{0.6, 0.4, 0.6, 0.4};
  std::array<Vec2, 5> corner;
  corner[0] = start;
  for (std::size_t s = 0; s < 4; ++s) corner[s + 1] = corner[s] + len[s] * dir[s];
  std::vector<double> err, compute;
  Trace tr;
  tr.name = "teleop_rectangle";
  for (std::size_t s = 0; s < 4; ++s) {
    rig.commands.teleop({axis * dir[s].x(), axis * dir[s].y(), 0.0}, true, true, lcm::TeleopMode::kCartesian);
    const int n = static_cast<int>(len[s] / v / rig.period_s());
    for (int i = 0; i < n; ++i) {
      // cycle() alone, timed around the call (the snapshot's cycle_time_s ends before the publish).
      const std::int64_t c0 = daemon::monotonic_ns();
      rig.runner.cycle();
      compute.push_back(static_cast<double>(daemon::monotonic_ns() - c0) * 1e-9);
      rig.runner.finish_period();
      const Vec2 p = tip();
      double d = 1e9;
      for (std::size_t k = 0; k < 4; ++k) d = std::min(d, distance_to_segment(p, corner[k], corner[k + 1]));
      err.push_back(d);
      tr.column("x_m").push_back(p.x());
      tr.column("z_m").push_back(p.y());
      tr.column("error_m").push_back(d);
    }
  }
  rig.commands.teleop({0, 0, 0}, true, true, lcm::TeleopMode::kCartesian);
  rig.run(20);
  const Vec2 end = tip();
  r.metric("rectangle_mean_tip_error_m", mean(err));
  // The operator's three turns are not announced (bounds.hpp: unannounced_corner_bound).
  const double bound = unannounced_corner_bound(m, v, 3, rig.period_s(), static_cast<int>(err.size()));
  r.metric("rectangle_mean_tip_error_m_bound", bound);
  r.metric("rectangle_max_tip_error_m", max_abs(err));
  r.metric("rectangle_closure_error_m", (end - start).norm());
  r.metric("loop_compute_p99_s", quantile(compute, 0.99));
  r.paper_value("rectangle_mean_tip_error_m", 0.0273);
  Table t;
  t.header = {"figure", "measured [m]", "paper [m]", "goal [m]", "bound [m]", "measured / bound"};
  t.rows.push_back({"mean tip error", fmt(mean(err), 4), "0.0273", "<= 0.015", fmt_bound(bound),
                    fmt_ratio(mean(err), bound)});
  t.rows.push_back({"max tip error", fmt(max_abs(err), 4), "-", "-", "-", "-"});
  t.rows.push_back({"closure (end - start)", fmt((end - start).norm(), 4), "-", "-", "-", "-"});
  r.tables.push_back(t);
  r.notes.push_back(
      "Bound (`rectangle_mean_tip_error_m_bound`; docs/CONTROL.md \"Bounds\"): the operator turns at three "
      "corners without warning; until the turn's frame has passed the quickest valve (its identified dead "
      "time less the sensing share) the tip runs on in the old direction, off the rectangle by 0.15 m/s x "
      "the time since the turn. Nothing else in a 0.15 m/s rectangle is beyond a controller, so the bound is "
      "tiny: the figure is the controller's (and the arm model's), not the plant's timing.");
  r.traces.push_back(tr);
  return r;
}

}  // namespace exc::bench
