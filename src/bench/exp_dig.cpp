// dig: the semi-automatic dig of the paper's Section V-D (Fig. 13(a)) through the daemon's loop on
// the plant with the earthmoving soil: KIND_DIG at an excavation point 0.75 of the reach out, 2
// cycles (the second a layer deeper, or the first one again, thinner, if it stalled), dump in
// front of the cut. Cycle time = task time / cycles (approach included); fill = the bucket's
// largest fill fraction (truth) per cycle, mean of both.
// The machine file as given: with --plant P, the one exc-bench commissioned on that plant (both
// calibrations, bench_main.cpp); the plant's true parameters are never used.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench.hpp"
#include "bounds.hpp"
#include "commission.hpp"

namespace exc::bench {

Result run_dig(const Options& o) {
  Result r;
  r.title = "Semi-automatic dig (Section V-D, Fig. 13(a))";
  const sim::PlantConfig plant = load_plant_source(o.plant_file);
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  LockstepRig rig(plant, m, o.seed);
  const int cycles = 2;
  if (!rig.engage()) throw std::runtime_error("dig: the daemon did not engage");
  rig.commands.teleop({0, 0, 0}, true);  // the operator holds the deadman
  rig.run(5);
  const sim::Truth t0 = rig.sim.truth();
  const double reach = m.arm.l1_m + m.arm.l2_m;
  planning::DigRequest req;
  req.point = Eigen::Vector2d(0.75 * reach, t0.soil_surface_z_m);
  req.depth_m = 0.035 * reach;
  req.cycles = cycles;
  const sim::Soil* soil = rig.sim.plant().soil();
  Trace path{"dig", {}, {{"title", "dig: tip path (truth) and the surface before/after"}}};
  Trace& tr = path;
  if (soil != nullptr) {
    for (int i = 0; i < soil->cells(); i += 5) {
      tr.column("surface_x_m").push_back(soil->x0() + i * soil->dx());
      tr.column("surface_before_m").push_back(soil->cell_surface_z(i));
    }
  }
  if (const char* why = rig.loop.start_dig(req)) throw std::runtime_error(std::string("dig refused: ") + why);
  const double start = rig.t_s();
  std::vector<double> fill(cycles, 0.0);
  const int limit = static_cast<int>(60.0 / rig.period_s());
  std::string phases;  // "cycle:phase@t" at each change: where the time goes
  int last_phase = -1;
  int last_cycle = -1;  // the cycle of the last step, to snapshot the surface between cycles
  std::vector<core::JointVector> ref_path;  // the task's joint reference, every cycle (the bound)
  for (int i = 0; i < limit && rig.loop.task_running(); ++i) {
    rig.cycle();
    ref_path.push_back(rig.loop.modes().task().reference());
    const sim::Truth t = rig.sim.truth();
    const int ph = static_cast<int>(rig.loop.modes().task().phase()) + 16 * rig.loop.task_cycle();
    if (std::getenv("EXC_BENCH_TRACE") != nullptr && i % 50 == 0) {  // where a dig stalls, by hand
      const core::JointVector& ref = rig.loop.modes().task().reference();
      std::fprintf(stderr,
                   "t %5.1f %-9s tip (%.2f %.2f) Th %.2f fill %.2f rate %.2f th %.2f %.2f %.2f ref %.2f %.2f "
                   "%.2f duty %.2f %.2f %.2f p %.1f/%.1f %.1f/%.1f %.1f/%.1f\n",
                   rig.t_s() - start, control::to_string(rig.loop.modes().task().phase()), t.tip_m[0],
                   t.tip_m[1], t.bucket_angle_rad, t.bucket_fill_fraction, rig.loop.modes().task().rate(),
                   t.theta_rad[0], t.theta_rad[1], t.theta_rad[2], ref[0], ref[1], ref[2], t.duty[0],
                   t.duty[1], t.duty[2], t.p_a_pa[0] / 1e6, t.p_b_pa[0] / 1e6, t.p_a_pa[1] / 1e6,
                   t.p_b_pa[1] / 1e6, t.p_a_pa[2] / 1e6, t.p_b_pa[2] / 1e6);
    }
    if (ph != last_phase) {
      last_phase = ph;
      phases += " " + std::to_string(rig.loop.task_cycle() + 1) + ":" +
                control::to_string(rig.loop.modes().task().phase()) + "@" + fmt(rig.t_s() - start, 1);
    }
    const int c = std::clamp(rig.loop.task_cycle(), 0, cycles - 1);
    // The cut profile each cycle leaves: the surface when the next cycle starts (the plot's
    // cut per cycle; the last one is surface_after_m).
    if (soil != nullptr && c > last_cycle && last_cycle >= 0) {
      for (int k = 0; k < soil->cells(); k += 5)
        tr.column("surface_cycle" + std::to_string(last_cycle + 1) + "_m").push_back(soil->cell_surface_z(k));
    }
    last_cycle = c;
    fill[static_cast<std::size_t>(c)] = std::max(fill[static_cast<std::size_t>(c)], t.bucket_fill_fraction);
    if (i % 5 == 0) {
      tr.column("t_s").push_back(rig.t_s() - start);
      tr.column("cycle").push_back(c + 1);
      tr.column("fill_fraction").push_back(t.bucket_fill_fraction);
      tr.column("tip_x_m").push_back(t.tip_m[0]);
      tr.column("tip_z_m").push_back(t.tip_m[1]);
      const Eigen::Vector2d ref =
          core::forward_kinematics(m.arm, rig.loop.modes().task().reference()).bucket_tip_m;
      tr.column("ref_x_m").push_back(ref.x());
      tr.column("ref_z_m").push_back(ref.y());
    }
  }
  const double total = rig.t_s() - start;
  const bool ok = rig.sink.last_status.state == exc::task_status_t::STATE_SUCCEEDED;
  if (soil != nullptr) {
    for (int i = 0; i < soil->cells(); i += 5)
      tr.column("surface_after_m").push_back(soil->cell_surface_z(i));
  }
  tr.column("fill_per_cycle") = fill;
  r.metric("dig_cycle_time_s", ok ? total / cycles : NAN);
  r.metric("dig_bucket_fill_fraction", ok ? mean(fill) : NAN);
  r.metric("dig_stalls", rig.loop.modes().task().stalls());
  // The planned strokes at the joints' full speeds (bounds.hpp: stroke_time_bound).
  const double bound = stroke_time_bound(ref_path, joint_speed_limits(m)) / cycles;
  r.metric("dig_cycle_time_s_bound", ok ? bound : NAN);
  r.paper_value("dig_cycle_time_s", 12.0);
  r.summary =
      "KIND_DIG at x = 0.75 reach on the surface, depth 0.035 reach per cycle, " + std::to_string(cycles) +
      " cycles, dump in front of the cut; the daemon plans each cycle in its loop (exc_planning) and the "
      "dig/grade controller follows it (Eq. 13 with a time warp). Machine file: " +
      o.machine_file + ". Ended: " + std::string(rig.sink.last_status.message.data()) + ".";
  r.notes.push_back("Ended: " + std::string(rig.sink.last_status.message.data()) +
                    ". Phases (cycle:phase@s):" + phases + ". Excavated cross-section " +
                    fmt(soil != nullptr ? soil->excavated_area_m2() : 0.0, 2) + " m^2.");
  Table t;
  t.header = {"metric", "measured", "paper / humans", "goal", "bound", "measured / bound"};
  t.rows.push_back({"cycle time [s]", ok ? fmt(total / cycles, 2) : "not finished in " + fmt(total, 0) + " s",
                    "12 / 15-18", "<= 12", ok ? fmt(bound, 2) : "n/a",
                    ok ? fmt(total / cycles / bound, 2) : "n/a"});
  t.rows.push_back(
      {"bucket fill (per cycle)", fmt(fill[0], 2) + ", " + fmt(fill[1], 2), "-", ">= 0.8", "-", "-"});
  r.tables.push_back(t);
  r.notes.push_back(
      "Bound (`dig_cycle_time_s_bound`; docs/CONTROL.md \"Bounds\"): the joint path the daemon planned and "
      "followed (its reference, every cycle), each step at the speed of the joint that needs longest for it, "
      "at that joint's full-opening speed (the joint model's fastest posture) within the soft speed limit "
      "(limits.max_speed_rad_s, the product's rule). A bound on this plan's strokes, not on every plan: "
      "another path could be shorter; the soil's resistance and the valves' dead times come on top.");
  r.traces.push_back(path);
  r.plots.emplace_back("dig_profile.png",
                       "dig: the cut each cycle left [cm] and the bucket's fill per cycle");
  r.plots.emplace_back("dig.png", "dig: tip path (truth), its reference, surface before/after");
  return r;
}

}  // namespace exc::bench
