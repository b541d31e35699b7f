// trajectory: Eq. (13) in the daemon's loop on the plant (the paper's Section V-C, Fig. 10). Tip
// paths in the arm plane — a horizontal and a vertical line at a constant bucket angle, and the
// letters "FUXI" as polylines — are turned into joint trajectories by exc_core's inverse
// kinematics (on the machine file's arm model), handed to the loop in-process
// (ControlLoop::start_trajectory: the supervisor's kTrajectory mode) and tracked by the FF-PID
// stage. The error is the distance of the plant's true tip to the commanded tip point of the same
// instant (from the trajectory's activation), over the drawn part.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "bench.hpp"
#include "bounds.hpp"
#include "commission.hpp"
#include "exc/core/arm_model.hpp"

namespace exc::bench {
namespace {

using Vec2 = Eigen::Vector2d;

constexpr double kSpeed = 0.15;         // tip speed along the path [m/s]
constexpr double kApproachS = 2.5;      // time to reach the path's start (not measured) [s]
constexpr double kMinPointEvery = 0.1;  // trajectory point spacing [s], wider for long paths (128 points)

struct Outcome {
  double max_error_m = NAN;
  double mean_error_m = NAN;
  double max_relative_m =
      NAN;  // tip displacement from the start vs the path's: the arm model's offset removed
  // The decomposition of the tip error (each the max over the drawn part) [m]:
  double max_model_m = NAN;          // |true tip - FK_model(true theta)|: the arm model's own error
  double max_estimate_m = NAN;       // |FK_model(true theta) - FK_model(estimated theta)|: the angle estimate
  double max_tracking_m = NAN;       // |FK_model(estimated theta) - FK_model(theta_d)|: what Eq. (13) sees
  double max_joint_error_rad = NAN;  // max |theta_d - true theta| over the joints
  double bound_m = NAN;              // previewed_start_bound: the least max tip error (bounds.hpp)
  bool ok = false;
  Vec2 offset_m = Vec2::Zero();  // the path moved from the rest pose's tip by this (offset_into_limits) [m]
  std::string reason;
  std::vector<double> compute_s;
  Trace trace;
};

// The tip path at time t of `poly` walked at kSpeed after kApproachS from `from`.
Vec2 path_point(const Vec2& from, const std::vector<Vec2>& poly, double t, bool* measured) {
  *measured = false;
  if (t <= kApproachS) {
    const double s = 0.5 - 0.5 * std::cos(M_PI * t / kApproachS);  // smooth start and stop
    return from + s * (poly.front() - from);
  }
  double d = (t - kApproachS) * kSpeed;
  for (std::size_t i = 1; i < poly.size(); ++i) {
    const double len = (poly[i] - poly[i - 1]).norm();
    if (d <= len) {
      *measured = true;
      return poly[i - 1] + (len > 0 ? d / len : 0.0) * (poly[i] - poly[i - 1]);
    }
    d -= len;
  }
  *measured = true;
  return poly.back();
}

double path_length(const std::vector<Vec2>& poly) {
  double l = 0;
  for (std::size_t i = 1; i < poly.size(); ++i) l += (poly[i] - poly[i - 1]).norm();
  return l;
}

// Joint-limit margin every point of a drawn path keeps [rad]: beyond the limits stage's slow-down
// at the paths' joint speeds (~0.1 rad/s over a joint_stop_time_s of a fraction of a second).
constexpr double kLimitMarginRad = 0.05;

// True when the tip reaches every point of `poly` (sampled every 2 cm) at bucket angle `bucket`
// with each joint kLimitMarginRad inside the machine file's limits.
bool path_inside_limits(const core::MachineConfig& m, double bucket, const std::vector<Vec2>& poly,
                        const Vec2& offset) {
  core::JointLimits inner = m.limits.joints;
  inner.lower.array() += kLimitMarginRad;
  inner.upper.array() -= kLimitMarginRad;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i == 0 ? 0 : i - 1] + offset;
    const Vec2 b = poly[i] + offset;
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.02)));
    for (int k = 0; k <= n; ++k) {
      core::JointVector th;
      if (core::inverse_kinematics_tip(m.arm, inner, a + (b - a) * (static_cast<double>(k) / n), bucket,
                                       th) != core::IkStatus::kOk) {
        return false;
      }
    }
  }
  return true;
}

// The offset [m] nearest to zero (5 cm steps in x and z, up to 1.5 m) that puts the whole path
// inside the limits; zero when it already lies there or when no offset does (the IK then names
// the first point that cannot be reached).
Vec2 offset_into_limits(const core::MachineConfig& m, double bucket, const std::vector<Vec2>& poly) {
  if (path_inside_limits(m, bucket, poly, Vec2::Zero())) return Vec2::Zero();
  constexpr double kStep = 0.05;
  constexpr int kRings = 30;
  for (int ring = 1; ring <= kRings; ++ring) {
    Vec2 best = Vec2::Zero();
    double best_norm = INFINITY;
    for (int i = -ring; i <= ring; ++i) {
      for (int j = -ring; j <= ring; ++j) {
        if (std::max(std::abs(i), std::abs(j)) != ring) continue;
        const Vec2 off(kStep * i, kStep * j);
        if (off.norm() < best_norm && path_inside_limits(m, bucket, poly, off)) {
          best = off;
          best_norm = off.norm();
        }
      }
    }
    if (std::isfinite(best_norm)) return best;
  }
  return Vec2::Zero();
}

// The path as a joint trajectory: IK of each point at the start bucket angle, the velocities by
// central differences, and the bound of the joints it moves (a step of its own: it can refuse the
// path, and says why in out.reason; returns false then).
bool plan_trajectory(const core::MachineConfig& m, const core::JointVector& theta0,
                     const core::ArmPose& pose0, const Vec2& tip0, const std::vector<Vec2>& poly,
                     double duration, control::JointTrajectory& traj, Outcome& out) {
  const double point_every = std::max(kMinPointEvery, duration / 120.0);
  const int n = static_cast<int>(std::ceil(duration / point_every));
  std::vector<core::JointVector> thetas;
  for (int i = 0; i <= n; ++i) {
    bool measured = false;
    const Vec2 p = path_point(tip0, poly, std::min(duration, i * point_every), &measured);
    core::JointVector th;
    if (i == 0) {
      th = theta0;
    } else if (core::inverse_kinematics_tip(m.arm, m.limits.joints, p, pose0.bucket_angle_rad, th) !=
               core::IkStatus::kOk) {
      out.reason = "a path point is out of reach";
      return false;
    }
    thetas.push_back(th);
  }
  {
    // The joints the path moves start from rest at its start (bounds.hpp: previewed_start_bound).
    std::array<bool, 3> moving{};
    for (const core::JointVector& th : thetas)
      for (int j = 0; j < 3; ++j) moving[static_cast<std::size_t>(j)] |= std::abs(th[j] - theta0[j]) > 1e-3;
    out.bound_m = previewed_start_bound(m, theta0, moving);
  }
  for (int i = 0; i <= n; ++i) {
    control::TrajectoryPoint pt;
    pt.time_s = i * point_every;
    pt.theta = thetas[static_cast<std::size_t>(i)];
    if (i > 0 && i < n) {
      pt.omega = (thetas[static_cast<std::size_t>(i + 1)] - thetas[static_cast<std::size_t>(i - 1)]) /
                 (2 * point_every);
    }
    if (!traj.push(pt)) {
      out.reason = "more than 128 points";
      return false;
    }
  }
  return true;
}

// One cycle's trace columns: the plan, the errors, the demands, estimates and duties per joint.
void trace_columns(Outcome& out, LockstepRig& rig, const control::JointTrajectory& traj, double t,
                   const core::JointVector& th_true, const core::JointVector& th_cycle,
                   const core::JointVector& th_est, const core::JointVector& th_d) {
  core::JointVector th_plan;
  Eigen::Vector3d omega_plan;
  traj.sample(t, th_plan, omega_plan);
  for (int j = 0; j < 3; ++j) {
    static const char* const kName[3] = {"boom", "stick", "bucket"};
    out.trace.column(std::string(kName[j]) + "_omega_plan_rad_s").push_back(omega_plan[j]);
    out.trace.column(std::string(kName[j]) + "_error_rad").push_back(th_d[j] - th_true[j]);
    out.trace.column(std::string(kName[j]) + "_estimate_error_rad").push_back(th_est[j] - th_cycle[j]);
    out.trace.column(std::string(kName[j]) + "_omega_d_rad_s")
        .push_back(rig.loop.control_output().omega_demand[j]);
    out.trace.column(std::string(kName[j]) + "_omega_true_rad_s")
        .push_back(rig.sim.truth().omega_rad_s[static_cast<std::size_t>(j)]);
    out.trace.column(std::string(kName[j]) + "_omega_est_rad_s")
        .push_back(rig.loop.control_estimate().omega[j]);
    const control::JointVelocityResult& v = rig.loop.control_output().velocity;
    out.trace.column(std::string(kName[j]) + "_duty").push_back(v.duty[static_cast<std::size_t>(j)]);
    out.trace.column(std::string(kName[j]) + "_duty_ff")
        .push_back(v.feedforward[static_cast<std::size_t>(j)]);
  }
}

// Draws `poly` (tip points in S0, relative to the start tip when `relative`) at the start bucket angle.
Outcome draw(const Options& o, const core::MachineConfig& m, std::vector<Vec2> poly, bool relative) {
  Outcome out;
  LockstepRig rig(plant_without_soil(o.plant_file), m, o.seed);
  if (!rig.engage()) {
    out.reason = "engage failed";
    return out;
  }
  const core::EstimatedState& e = rig.loop.estimate();
  const core::JointVector theta0 = e.theta;
  const core::ArmPose pose0 = core::forward_kinematics(m.arm, theta0);
  const Vec2 tip0(pose0.bucket_tip_m.x(), pose0.bucket_tip_m.y());
  if (relative) {
    for (Vec2& p : poly) p += tip0;
    // Placed where the arm stands when the whole path lies inside the machine file's joint limits
    // (kLimitMarginRad inside, clear of the limits stage's slow-down), else moved by the nearest
    // offset that puts it there (the approach carries the tip to its start). A fixed path from the
    // rest pose ran a 5 t member's stick into its limit after 0.7 m of the 0.8 m line: the
    // experiment's placement, not the controller's tracking, left the line undrawn.
    const Vec2 placed = offset_into_limits(m, pose0.bucket_angle_rad, poly);
    for (Vec2& p : poly) p += placed;
    out.offset_m = placed;
  }
  const double duration = kApproachS + path_length(poly) / kSpeed;
  control::JointTrajectory traj;
  if (!plan_trajectory(m, theta0, pose0, tip0, poly, duration, traj, out)) return out;
  if (const char* why = rig.loop.start_trajectory(traj)) {
    out.reason = why;
    return out;
  }
  std::int64_t t0 = -1;
  std::vector<double> err, rel, model, estimate, tracking, joint;
  const auto tip_of = [&](const core::JointVector& th) {
    const core::ArmPose p = core::forward_kinematics(m.arm, th);
    return Vec2(p.bucket_tip_m.x(), p.bucket_tip_m.y());
  };
  const Vec2 true_tip0(rig.sim.truth().tip_m[0], rig.sim.truth().tip_m[1]);
  for (int i = 0; i < static_cast<int>((duration + 3.0) / rig.period_s()) && rig.loop.trajectory_running();
       ++i) {
    // cycle() alone, timed around the call (the snapshot's cycle_time_s ends before the publish).
    const std::int64_t c0 = daemon::monotonic_ns();
    rig.runner.cycle();
    out.compute_s.push_back(static_cast<double>(daemon::monotonic_ns() - c0) * 1e-9);
    // The truth at the cycle's own time, for the angle estimate's part (the estimate is of now).
    const auto tt = rig.sim.truth().theta_rad;
    rig.runner.finish_period();
    if (t0 < 0 && rig.loop.control_output().active == control::ControllerKind::kTrajectory)
      t0 = rig.sim.now_ns();
    if (t0 < 0) continue;
    const double t = static_cast<double>(rig.sim.now_ns() - t0) * 1e-9;
    if (t > duration) continue;
    bool measured = false;
    const Vec2 want = path_point(tip0, poly, t, &measured);
    if (!measured) continue;
    const auto& tip = rig.sim.truth().tip_m;
    err.push_back((Vec2(tip[0], tip[1]) - want).norm());
    rel.push_back(((Vec2(tip[0], tip[1]) - true_tip0) - (want - tip0)).norm());
    const auto& te = rig.sim.truth().theta_rad;
    const core::JointVector th_true(te[0], te[1], te[2]);
    const core::JointVector th_cycle(tt[0], tt[1], tt[2]);
    const core::JointVector& th_est = rig.loop.control_estimate().theta;
    const core::JointVector& th_d = rig.loop.modes().trajectory().reference();
    model.push_back((Vec2(tip[0], tip[1]) - tip_of(th_true)).norm());
    estimate.push_back((tip_of(th_cycle) - tip_of(th_est)).norm());
    tracking.push_back((tip_of(th_est) - tip_of(th_d)).norm());
    joint.push_back((th_d - th_true).cwiseAbs().maxCoeff());
    out.trace.column("t_s").push_back(t);
    out.trace.column("error_m").push_back(err.back());
    trace_columns(out, rig, traj, t, th_true, th_cycle, th_est, th_d);
  }
  out.ok = rig.sink.last_status.state == exc::task_status_t::STATE_SUCCEEDED;
  out.reason = rig.sink.last_status.message.data();
  if (out.offset_m.norm() > 0.0) {
    out.reason += " (placed " + fmt(out.offset_m.x(), 2) + ", " + fmt(out.offset_m.y(), 2) +
                  " m from the rest pose's tip: inside the limits)";
  }
  out.max_error_m = err.empty() ? NAN : max_abs(err);
  out.mean_error_m = mean(err);
  out.max_relative_m = rel.empty() ? NAN : max_abs(rel);
  out.max_model_m = model.empty() ? NAN : max_abs(model);
  out.max_estimate_m = estimate.empty() ? NAN : max_abs(estimate);
  out.max_tracking_m = tracking.empty() ? NAN : max_abs(tracking);
  out.max_joint_error_rad = joint.empty() ? NAN : max_abs(joint);
  return out;
}

// "FUXI" as strokes of one continuous polyline each (metres, letter height 0.5 m), left to right
// towards the machine: x decreasing is towards the cab, so letters are laid out along -x.
std::vector<std::vector<Vec2>> letters() {
  const double h = 0.5, w = 0.3;
  return {
      {{0, 0}, {0, h}, {-w, h}, {0, h}, {0, h / 2}, {-0.7 * w, h / 2}},  // F
      {{0, h}, {0, 0.1}, {-0.1, 0}, {-w + 0.1, 0}, {-w, 0.1}, {-w, h}},  // U
      {{0, h}, {-w, 0}, {-w / 2, h / 2}, {-w, h}, {0, 0}},               // X
      {{0, h}, {-w, h}, {-w / 2, h}, {-w / 2, 0}, {0, 0}, {-w, 0}},      // I
  };
}

}  // namespace

Result run_trajectory(const Options& o) {
  Result r;
  r.title = "Trajectory tracking (Eq. 13): lines and letters";
  const core::MachineConfig m = core::load_machine_config(o.machine_file);
  r.summary =
      "Tip paths at 0.15 m/s, constant bucket angle, through exc_core's IK on the machine file's arm "
      "model into joint trajectories (a point every 0.1 s, cubic Hermite), tracked by Eq. (13) and the "
      "FF-PID stage in the daemon's loop on the plant without soil. Error: distance of the true tip to the "
      "commanded point of the same instant, over the drawn part (the approach to the start is not "
      "measured). Each path starts at the rest pose's tip, or, where that would take a joint within 0.05 rad "
      "of "
      "the machine file's limits, at the nearest offset that keeps it inside (named in the end status). The "
      "machine file used (shipped or commissioned) is named below.";
  Table t;
  t.header = {"path",          "max tip error [m]",  "mean [m]",     "max, relative to the start [m]",
              "arm model [m]", "angle estimate [m]", "tracking [m]", "max joint error [rad]",
              "bound [m]",     "max / bound",        "end status"};
  std::vector<double> compute;
  auto add = [&](const std::string& name, const Outcome& oc) {
    t.rows.push_back({name, fmt(oc.max_error_m, 4), fmt(oc.mean_error_m, 4), fmt(oc.max_relative_m, 4),
                      fmt(oc.max_model_m, 4), fmt(oc.max_estimate_m, 4), fmt(oc.max_tracking_m, 4),
                      fmt(oc.max_joint_error_rad, 4), fmt_bound(oc.bound_m),
                      fmt_ratio(oc.max_error_m, oc.bound_m), oc.reason});
    compute.insert(compute.end(), oc.compute_s.begin(), oc.compute_s.end());
  };
  Outcome hz = draw(o, m, {{0.0, 0.0}, {0.8, 0.0}}, true);
  add("horizontal line 0.8 m", hz);
  Outcome vt = draw(o, m, {{0.0, 0.0}, {0.0, 0.6}}, true);
  add("vertical line 0.6 m", vt);
  hz.trace.name = "trajectory_line_horizontal";
  vt.trace.name = "trajectory_line_vertical";
  r.traces.push_back(std::move(hz.trace));
  r.traces.push_back(std::move(vt.trace));
  r.metric("line_horizontal_max_tip_error_m", hz.max_error_m);
  r.metric("line_vertical_max_tip_error_m", vt.max_error_m);
  r.metric("line_horizontal_max_tip_error_m_bound", hz.bound_m);
  r.metric("line_vertical_max_tip_error_m_bound", vt.bound_m);
  r.metric("line_horizontal_max_relative_tip_error_m", hz.max_relative_m);
  r.metric("line_vertical_max_relative_tip_error_m", vt.max_relative_m);
  r.metric("line_horizontal_max_arm_model_tip_error_m", hz.max_model_m);
  r.metric("line_vertical_max_arm_model_tip_error_m", vt.max_model_m);
  r.metric("line_horizontal_max_tracking_tip_error_m", hz.max_tracking_m);
  r.metric("line_vertical_max_tracking_tip_error_m", vt.max_tracking_m);
  double letters_max = 0.0, letters_rel = 0.0, letters_bound = 0.0;
  const char* names = "FUXI";
  int i = 0;
  for (const auto& letter : letters()) {
    Outcome oc = draw(o, m, letter, true);
    add(std::string("letter ") + names[i], oc);
    oc.trace.name = std::string("trajectory_letter_") + static_cast<char>(names[i] - 'A' + 'a');
    r.traces.push_back(std::move(oc.trace));
    ++i;
    letters_max = std::isfinite(oc.max_error_m) ? std::max(letters_max, oc.max_error_m) : NAN;
    letters_rel = std::isfinite(oc.max_relative_m) ? std::max(letters_rel, oc.max_relative_m) : NAN;
    // Each letter's max is above its own bound; a letter without one (no identified timing: NaN)
    // leaves the letters without one (std::max would drop the NaN and report 0).
    letters_bound =
        std::isfinite(oc.bound_m) && !std::isnan(letters_bound) ? std::max(letters_bound, oc.bound_m) : NAN;
  }
  r.metric("letters_max_tip_error_m", letters_max);
  r.metric("letters_max_relative_tip_error_m", letters_rel);
  r.metric("letters_max_tip_error_m_bound", letters_bound);
  r.metric("loop_compute_p99_s", quantile(compute, 0.99));
  r.paper_value("line_horizontal_max_tip_error_m", 0.05);
  r.paper_value("line_vertical_max_tip_error_m", 0.05);
  r.tables.push_back(t);
  r.notes.push_back(
      "Goals: lines <= 2 cm, letters <= 3 cm max tip error (paper: 5 cm on lines). The absolute "
      "error "
      "includes the machine file's arm-model tip error (the path is placed by the machine file's forward "
      "kinematics, the truth is the plant's); the relative column compares displacements from the start.");
  r.notes.push_back(
      "Bounds (`*_bound`; docs/CONTROL.md \"Bounds\"): a path known in advance can be previewed, so the "
      "valves' dead time, lag, play and the dead zone's fitted edge cost nothing a controller could not "
      "plan for. What cannot be previewed is the part of the edge the fit leaves unknown (its spread over "
      "postures and loads, `deadzone_span`): a joint that starts from rest opens at a speed off by at least "
      "the speed half that spread gives, and no correction lands before the motion has been seen and a new "
      "frame has passed the valve (the identified dead time). Bound: the largest over the moving joints of "
      "that speed x dead time x the joint's lever to the tip at the path's start. The arm model's own tip "
      "error (the calibration's) and the sensors' noise come on top and have no bound here; a figure far "
      "above its bound is the controller's or the calibration's, not the plant's.");
  r.plots.emplace_back("trajectory.png",
                       "trajectory: tip error and joint rates, demand, truth and estimate (Figs. 10, 11)");
  return r;
}

}  // namespace exc::bench
