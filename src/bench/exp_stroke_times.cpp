// stroke_times: full-duty extend and retract stroke time of each cylinder, no load, against the
// published figures of 20 t class machines (sim/include/exc/sim/plant_family.hpp, published::).
//
// The plant is driven open-loop by the bench's own PLC frames (full duty, enable bit, alive
// counter): the daemon's soft limits would stop short of the end stops. The arm starts at rest at
// one end stop (SimBus::set_pose) with the other joints in a pose that keeps the bucket clear of
// the soil; the time runs from the first full-duty frame until the cylinder is within 1 % of its
// stroke from the other end, as a stopwatch on the machine would measure it (dead time and spool
// lag included).
#include <algorithm>
#include <array>
#include <cmath>

#include "bench.hpp"
#include "commission.hpp"

namespace exc::bench {
namespace {

struct Published {
  double cat_extend, cat_retract, hyundai_extend, hyundai_retract;
};
// Full-stroke times [s] (extend / retract): CAT 323F and Hyundai R300LC-9S.
constexpr std::array<Published, 3> kPublished{{{3.1, 1.8, 4.0, 2.5},    // boom
                                               {3.2, 2.5, 3.3, 3.2},    // stick (arm)
                                               {3.8, 2.0, 2.4, 2.4}}};  // bucket
// 20 t class spans quoted with the reference figures (boom up 3-4.5 s, stick 2.5-4 s); the span
// of the two machines above is used where none is quoted.
constexpr std::array<std::array<double, 2>, 3> kClassUp{{{3.0, 4.5}, {2.5, 4.0}, {NAN, NAN}}};
constexpr std::array<const char*, 3> kJointName{"boom", "stick", "bucket"};
constexpr std::array<const char*, 3> kUp{"up", "out", "curl"};
constexpr std::array<const char*, 3> kDown{"down", "in", "dump"};

struct Stroke {
  double time_s = NAN;
  double length_m = 0.0;  // |L_end - L_start|
  double max_tip_depth_m = 0.0;
  bool reached = false;
};

Stroke run_stroke(PlcRig& rig, int joint, const std::array<double, 3>& pose, double duty, double l_start,
                  double l_end) {
  Stroke s;
  s.length_m = std::abs(l_end - l_start);
  rig.sim.set_pose(pose);
  // Hold neutral for a moment so pressures and sensors settle at the start pose.
  for (int i = 0; i < 20; ++i) {
    rig.command({0, 0, 0}, true);
    rig.advance_period();
  }
  std::array<double, 3> d{0, 0, 0};
  d[static_cast<std::size_t>(joint)] = duty;
  const std::int64_t t0 = rig.sim.now_ns();
  const double tol = 0.01 * s.length_m;
  for (int ms = 0; ms < 20'000; ++ms) {
    if (ms % rig.substeps_per_period() == 0) rig.command(d, true);
    rig.sim.advance(kSubstepNs);
    const sim::Truth t = rig.sim.truth();
    s.max_tip_depth_m = std::max(s.max_tip_depth_m, t.tip_depth_m);
    if (std::abs(t.cylinder_length_m[static_cast<std::size_t>(joint)] - l_end) <= tol) {
      s.time_s = static_cast<double>(rig.sim.now_ns() - t0) * 1e-9;
      s.reached = true;
      break;
    }
  }
  for (int i = 0; i < 5; ++i) {
    rig.command({0, 0, 0}, true);
    rig.advance_period();
  }
  return s;
}

std::string verdict(double v, double lo, double hi) {
  if (!std::isfinite(v)) return "did not finish";
  if (v < lo) return "faster";
  if (v > hi) return "slower";
  return "within";
}

}  // namespace

Result run_stroke_times(const Options& o) {
  Result r;
  r.title = "Full-stroke times, no load";
  PlcRig rig(plant_without_soil(o.plant_file), o.seed, machine_period_ns(o.machine_file));
  if (!rig.enable()) throw std::runtime_error("stroke_times: the PLC did not enable");
  const core::JointLimits lim = rig.sim.true_joint_limits();
  const std::array<double, 3> initial = rig.sim.plant().config().initial_theta_rad;

  Table t;
  t.header = {"cylinder", "direction",           "joint motion",          "stroke [m]",
              "ours [s]", "CAT 323F [s]",        "Hyundai R300LC-9S [s]", "class range [s]",
              "vs range", "tip below ground [m]"};
  int within = 0, total = 0;
  double worst_depth = 0.0;
  for (int j = 0; j < 3; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    // Poses: the boom stroke with the stick folded in and the bucket curled (tip near the cab,
    // off the soil); the stick and bucket strokes with the boom raised near its upper stop.
    std::array<double, 3> pose = initial;
    if (j == 0) {
      pose[1] = lim.lower[1] + 0.15;
      pose[2] = lim.upper[2] - 0.2;
    } else {
      pose[0] = lim.upper[0] - 0.15;
    }
    std::array<double, 3> lo_pose = pose, hi_pose = pose;
    lo_pose[ju] = lim.lower[j];
    hi_pose[ju] = lim.upper[j];
    rig.sim.set_pose(lo_pose);
    const double l_lo = rig.sim.truth().cylinder_length_m[ju];
    rig.sim.set_pose(hi_pose);
    const double l_hi = rig.sim.truth().cylinder_length_m[ju];
    // Positive duty moves theta up; the cylinder extends that way when its length grows with theta.
    const bool up_extends = l_hi > l_lo;
    for (int dir = 0; dir < 2; ++dir) {
      const bool extend = dir == 0;
      const bool up = extend == up_extends;
      const Stroke s =
          up ? run_stroke(rig, j, lo_pose, 1.0, l_lo, l_hi) : run_stroke(rig, j, hi_pose, -1.0, l_hi, l_lo);
      worst_depth = std::max(worst_depth, s.max_tip_depth_m);
      const Published& p = kPublished[ju];
      const double cat = extend ? p.cat_extend : p.cat_retract;
      const double hy = extend ? p.hyundai_extend : p.hyundai_retract;
      const std::string key = std::string(kJointName[ju]) + (extend ? "_extend" : "_retract");
      r.metric(key + "_stroke_time_s", s.time_s);
      r.metric(key + "_stroke_m", s.length_m);
      r.paper_value("cat_323f_" + key + "_stroke_time_s", cat);
      r.paper_value("hyundai_r300lc_9s_" + key + "_stroke_time_s", hy);
      double lo = std::min(cat, hy), hi = std::max(cat, hy);
      const bool quoted = (j == 0 && up) || j == 1;  // boom up; the stick both ways
      if (quoted) {
        lo = std::min(lo, kClassUp[ju][0]);
        hi = std::max(hi, kClassUp[ju][1]);
      }
      r.paper_value("class_" + key + "_stroke_time_min_s", lo);
      r.paper_value("class_" + key + "_stroke_time_max_s", hi);
      const std::string v = verdict(s.time_s, lo, hi);
      within += v == "within" ? 1 : 0;
      ++total;
      t.rows.push_back({kJointName[ju], extend ? "extend" : "retract", up ? kUp[ju] : kDown[ju],
                        fmt(s.length_m, 3), fmt(s.time_s, 2), fmt(cat, 1), fmt(hy, 1),
                        fmt(lo, 1) + " - " + fmt(hi, 1), v, fmt(s.max_tip_depth_m, 2)});
    }
  }
  r.metric("strokes_within_published_range_fraction", static_cast<double>(within) / total);
  r.metric("max_tip_depth_m", worst_depth);
  r.tables.push_back(t);
  r.summary =
      "Each cylinder driven at full duty from one end stop to the other by PLC command frames the bench "
      "writes itself (open-loop: the daemon's soft limits would stop short of the stops), one cylinder at "
      "a time so the pump is not shared. Time from the first full-duty frame until the cylinder is within "
      "1 % of its stroke from the end, dead time and spool lag included. Published figures: "
      "the manufacturers' full-stroke times of the CAT 323F and the Hyundai R300LC-9S (ranges in "
      "docs/PLANT.md). The class "
      "range is the 20 t class span quoted with them (boom up 3-4.5 s, stick 2.5-4 s) widened to both "
      "machines' figures, or for the other rows the span between the two machines.";
  r.notes.push_back(
      "No load: the soil's forces are switched off for this experiment (at the boom's lower "
      "stop the stick end is below ground level: on a machine this stroke is timed over a pit "
      "or a ledge); the bucket went down to " +
      fmt(worst_depth, 2) +
      " m below the soil surface, in air. On published machines retracting is faster because the "
      "rod-side area is about half the bore side.");
  return r;
}

}  // namespace exc::bench
