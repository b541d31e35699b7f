// grade: the semi-automatic grade of the paper's Section V-D (Fig. 13(b)) through the daemon's loop
// on the plant with the earthmoving soil: KIND_GRADE from 0.8 of the reach, level (slope 0), 0.35 of
// the reach long, 5 cm below the surface; the bucket locked, the tip along the design line. Judged
// on the FINISHED SURFACE (the soil's profile after the pass) against the design line over its
// length: RMS and max deviation. The machine file as exp_dig.cpp (commissioned with --plant).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "bench.hpp"
#include "commission.hpp"

namespace exc::bench {

namespace {

// One line of where the grade deviates (EXC_BENCH_TRACE=1, for diagnosis by hand): truth,
// reference, estimate, joint errors, duties and the soil's force. Its own function: it is not
// part of the experiment's measurement.
void print_trace_line(LockstepRig& rig, const core::MachineConfig& m, const sim::Truth& t, double t_s) {
  const control::DigGradeController& task = rig.loop.modes().task();
  const core::JointVector& ref = task.reference();
  const Eigen::Vector2d ref_tip = core::forward_kinematics(m.arm, ref).bucket_tip_m;
  const core::EstimatedState& est = rig.loop.estimate();
  const Eigen::Vector2d est_tip = core::forward_kinematics(m.arm, est.theta).bucket_tip_m;
  std::fprintf(stderr,
               "t %5.2f %-8s rate %.2f tip (%.3f %.3f) ref (%.3f %.3f) est (%.3f %.3f) e_true %+.4f %+.4f "
               "%+.4f e_est %+.4f %+.4f %+.4f duty %+.2f %+.2f %+.2f depth %.3f F %.0f %.0f\n",
               t_s, control::to_string(task.phase()), task.rate(), t.tip_m[0], t.tip_m[1], ref_tip.x(),
               ref_tip.y(), est_tip.x(), est_tip.y(), ref[0] - t.theta_rad[0], ref[1] - t.theta_rad[1],
               ref[2] - t.theta_rad[2], ref[0] - est.theta[0], ref[1] - est.theta[1], ref[2] - est.theta[2],
               t.duty[0], t.duty[1], t.duty[2], t.tip_depth_m, t.soil_force_n[0], t.soil_force_n[1]);
}

// The figures' judge: the finished surface against the design line over its middle 90 % (the
// ends are where the bucket is lowered and lifted), and the profile of every cell there minus the
// line, for the plot in centimetres. Its own step: it reads the soil once the pass is over.
sim::SurfaceDeviation judge_finished_surface(const sim::Soil& soil, const planning::GradeRequest& g,
                                             const Eigen::Vector2d& end, Trace& tr) {
  const Eigen::Vector2d a = g.start + 0.05 * (end - g.start);
  const Eigen::Vector2d b = end - 0.05 * (end - g.start);
  const sim::SurfaceDeviation dev = soil.deviation_from_line({a.x(), a.y()}, {b.x(), b.y()});
  for (int i = 0; i < soil.cells(); ++i) {
    const double x = soil.x0() + i * soil.dx();
    if (x < std::min(a.x(), b.x()) || x > std::max(a.x(), b.x())) continue;
    tr.column("profile_x_m").push_back(x);
    tr.column("profile_deviation_m")
        .push_back(soil.cell_surface_z(i) - (a.y() + (b.y() - a.y()) * (x - a.x()) / (b.x() - a.x())));
  }
  for (int i = 0; i < soil.cells(); i += 5) tr.column("surface_after_m").push_back(soil.cell_surface_z(i));
  return dev;
}

}  // namespace

Result run_grade(const Options& o) {
  Result r;
  r.title = "Semi-automatic grade (Section V-D, Fig. 13(b))";
  const sim::PlantConfig plant = load_plant_source(o.plant_file);
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  LockstepRig rig(plant, m, o.seed);
  if (!rig.engage()) throw std::runtime_error("grade: the daemon did not engage");
  rig.commands.teleop({0, 0, 0}, true);
  rig.run(5);
  const double reach = m.arm.l1_m + m.arm.l2_m;
  planning::GradeRequest g;
  g.start = Eigen::Vector2d(0.8 * reach, rig.sim.truth().soil_surface_z_m - 0.05);
  g.slope_rad = 0.0;
  g.length_m = 0.35 * reach;
  const Eigen::Vector2d end = planning::grade_end(g);
  const sim::Soil* soil = rig.sim.plant().soil();
  Trace tr{"grade", {}, {{"title", "grade: tip path (truth), design line, surface before/after"}}};
  if (soil != nullptr) {
    for (int i = 0; i < soil->cells(); i += 5) {
      tr.column("surface_x_m").push_back(soil->x0() + i * soil->dx());
      tr.column("surface_before_m").push_back(soil->cell_surface_z(i));
    }
  }
  if (const char* why = rig.loop.start_grade(g))
    throw std::runtime_error(std::string("grade refused: ") + why);
  const double start = rig.t_s();
  // The entry: the true tip's height above the design line where it first passes the line's start
  // in the grade phase (what the finished surface's first decimetres keep) [m].
  double entry_error = NAN;
  const int limit = static_cast<int>(60.0 / rig.period_s());
  for (int i = 0; i < limit && rig.loop.task_running(); ++i) {
    rig.cycle();
    const sim::Truth t = rig.sim.truth();
    const control::DigGradeController& task = rig.loop.modes().task();
    const core::JointVector& ref = task.reference();
    const Eigen::Vector2d ref_tip = core::forward_kinematics(m.arm, ref).bucket_tip_m;
    const double toward_cab = (t.tip_m[0] - g.start.x()) * (end.x() - g.start.x()) +
                              (t.tip_m[1] - g.start.y()) * (end.y() - g.start.y());
    if (std::isnan(entry_error) && task.phase() == control::TaskPhase::kGrade && toward_cab >= 0.0) {
      // Height above the line, perpendicular to it (slope 0: z - z_design).
      const Eigen::Vector2d u = (end - g.start).normalized();
      entry_error = u.y() * (t.tip_m[0] - g.start.x()) - u.x() * (t.tip_m[1] - g.start.y());
    }
    if (std::getenv("EXC_BENCH_TRACE") != nullptr && i % 10 == 0)
      print_trace_line(rig, m, t, rig.t_s() - start);
    if (i % 5 == 0) {
      tr.column("t_s").push_back(rig.t_s() - start);
      tr.column("tip_x_m").push_back(t.tip_m[0]);
      tr.column("tip_z_m").push_back(t.tip_m[1]);
      tr.column("ref_x_m").push_back(ref_tip.x());
      tr.column("ref_z_m").push_back(ref_tip.y());
      tr.column("phase").push_back(static_cast<double>(task.phase()));
    }
  }
  const double total = rig.t_s() - start;
  const bool ok = rig.sink.last_status.state == exc::task_status_t::STATE_SUCCEEDED;
  const sim::SurfaceDeviation dev =
      soil != nullptr ? judge_finished_surface(*soil, g, end, tr) : sim::SurfaceDeviation{};
  tr.column("design_x_m") = {g.start.x(), end.x()};
  tr.column("design_z_m") = {g.start.y(), end.y()};
  r.metric("grade_rms_deviation_m", ok && dev.samples > 0 ? dev.rms_m : NAN);
  r.metric("grade_max_deviation_m", ok && dev.samples > 0 ? dev.max_abs_m : NAN);
  r.metric("grade_mean_deviation_m", ok && dev.samples > 0 ? dev.mean_m : NAN);
  // No honest bound (the note below): none (null), not a number that is not one.
  r.metric("grade_rms_deviation_m_bound", NAN);
  r.metric("grade_max_deviation_m_bound", NAN);
  r.metric("grade_time_s", total);
  r.metric("grade_bucket_angle_rad", rig.loop.grade_bucket_angle());
  r.metric("grade_entry_height_error_m", entry_error);
  r.metric("grade_entry_settle_timeouts", rig.loop.modes().task().settle_timeouts());
  r.paper_value("grade_rms_deviation_m", 0.018);
  r.summary =
      "KIND_GRADE level, from x = 0.8 reach, 0.35 reach long, 5 cm below the surface; the finished "
      "surface (the soil's profile, " +
      std::to_string(dev.samples) +
      " cells over the middle 90 % of the line) against the design line. Machine file: " + o.machine_file +
      ". Ended: " + std::string(rig.sink.last_status.message.data()) + ".";
  Table t;
  t.header = {"metric", "measured", "best published", "goal"};
  t.rows.push_back({"RMS deviation [m]", fmt(dev.rms_m, 4), "0.018 (0.047 commercial)", "<= 0.015"});
  t.rows.push_back({"max deviation [m]", fmt(dev.max_abs_m, 4), "-", "<= 0.03"});
  t.rows.push_back({"mean deviation [m]", fmt(dev.mean_m, 4), "-", "-"});
  t.rows.push_back({"tip above the line at its start [m]", fmt(entry_error, 4), "-", "-"});
  r.tables.push_back(t);
  r.notes.push_back(
      "Bound: none (`grade_*_deviation_m_bound` null; docs/CONTROL.md \"Bounds\"). The design line is known "
      "in advance, so the valves' timing can be planned for; what is not known is the soil's force on the "
      "bucket, whose effect on the joints' speeds the identified model does not hold (it has no load "
      "term). A bound from it would be a guess; the figure is judged by its goals alone.");
  // What the profile plot writes on itself: the figures above and the goal's band.
  tr.attributes["rms_m"] = fmt(ok && dev.samples > 0 ? dev.rms_m : NAN, 5);
  tr.attributes["max_m"] = fmt(ok && dev.samples > 0 ? dev.max_abs_m : NAN, 5);
  for (const Goal& goal : goals())
    if (goal.metric == "grade_max_deviation_m") tr.attributes["tolerance_m"] = fmt(goal.bound, 4);
  r.traces.push_back(tr);
  r.plots.emplace_back("grade_profile.png",
                       "grade: the finished surface minus the design line [cm], with the goal's band");
  r.plots.emplace_back("grade.png", "grade: design line, tip path (truth), surface before/after");
  return r;
}

}  // namespace exc::bench
