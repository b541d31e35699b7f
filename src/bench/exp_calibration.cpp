// calibration: exc-calibrate-arm through the daemon on the simulated plant (Section III-A, its
// accuracy figures). The plant is commissioned as a user would (exp_commission.cpp: plan 8 + 4
// poses, collect through the in-process daemon with the tool driving joint teleop and the truth +
// 2 mm noise as the rangefinder, solve); the result is judged against the plant's truth: the arm
// parameters (alpha = mounting offset + sensor bias, what Eq. (1) sees) and the daemon's tip
// estimate over 50 random still poses, calibrated beside nominal.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/calib/report.hpp"
#include "exc/sim/plant_family.hpp"

namespace exc::bench {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// With --out: the calibration tool's own report (KIND.json) and its plots
/// (calib/plot_calibration.py) in OUT/results/calibration/, the pictures a technician gets from
/// exc-calibrate-arm solve / exc-fit-joints fit, listed in `r` for RESULTS.md.
void write_tool_plots(Result& r, const Options& o, const std::string& kind, const nlohmann::json& report,
                      const std::vector<std::string>& plots) {
  if (o.out_dir.empty()) return;
  const std::filesystem::path dir = std::filesystem::path(o.out_dir) / "results" / "calibration";
  write_text_file((dir / (kind + ".json")).string(), portable_paths(report.dump(1) + "\n"));
  (void)calib::draw_plots(kind, dir / (kind + ".json"), dir);
  for (const std::string& p : plots)
    r.plots.emplace_back("calibration/" + kind + "." + p + ".png", kind + ": " + p);
}

}  // namespace

double still_tip_error_mean(const std::string& plant_file, const core::MachineConfig& m, int n,
                            std::uint64_t seed) {
  LockstepRig rig(without_soil(load_plant_source(plant_file)), m, seed);
  std::mt19937_64 rng(seed);
  const core::JointLimits& l = m.limits.joints;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    std::array<double, 3> th{};
    for (Eigen::Index j = 0; j < 3; ++j)
      th[static_cast<std::size_t>(j)] = std::uniform_real_distribution<double>(l.lower[j], l.upper[j])(rng);
    rig.sim.set_pose(th);
    rig.runner.run_s(0.5);  // the sensors' filters settle
    Eigen::Vector2d est = Eigen::Vector2d::Zero(), tru = Eigen::Vector2d::Zero();
    const int cycles = 50;
    for (int c = 0; c < cycles; ++c) {
      rig.cycle();
      est += Eigen::Vector2d(rig.sink.last_state.tip_x, rig.sink.last_state.tip_z);
      const sim::Truth t = rig.sim.truth();
      tru += Eigen::Vector2d(t.tip_m[0], t.tip_m[1]);
    }
    sum += (est - tru).norm() / cycles;
  }
  return sum / n;
}

Result run_calibration(const Options& o) {
  Result r;
  r.title = "Arm calibration through the daemon (Section III-A)";
  const std::string nominal_file = o.nominal_machine_file.empty() ? o.machine_file : o.nominal_machine_file;
  const Commissioning& c = commissioning_for(o.plant_file, nominal_file, o.seed);
  const core::ArmParameters t =
      LockstepRig(without_soil(load_plant_source(o.plant_file)), c.nominal, o.seed).sim.true_arm_parameters();
  const core::ArmParameters& a = c.calibrated.arm;
  const core::ArmParameters& n = c.nominal.arm;
  r.summary =
      "`exc-calibrate-arm plan` (8 stick-end + 4 bucket-tip poses) and `collect` through the in-process "
      "daemon "
      "(the tool drives joint teleop to each pose, waits for stillness, averages phi over 1 s; displacement "
      "= "
      "the plant's true stick end / tip + N(0, 2 mm) per component), then `solve` (Ceres, Huber, 8 starts). "
      "Errors against the plant's truth; the tip error is the daemon's EXC_STATE tip estimate over 50 random "
      "still poses inside the soft limits, with the calibrated and with the nominal file (`" +
      nominal_file + "`).";
  const double tip_cal = still_tip_error_mean(o.plant_file, c.calibrated, 50, o.seed + 100);
  const double tip_nom = still_tip_error_mean(o.plant_file, c.nominal, 50, o.seed + 100);
  auto deg = [](double x) { return std::abs(x) / kDeg; };
  r.metric("l1_error_m", std::abs(a.l1_m - t.l1_m));
  r.metric("l2_error_m", std::abs(a.l2_m - t.l2_m));
  r.metric("alpha1_error_deg", deg(a.alpha1_rad - t.alpha1_rad));
  r.metric("alpha2_error_deg", deg(a.alpha2_rad - t.alpha2_rad));
  r.metric("alpha3_error_deg", deg(a.alpha3_rad - t.alpha3_rad));
  r.metric("bucket_tip_error_m", std::abs(a.bucket_tip_m - t.bucket_tip_m));
  r.metric("tip_error_mean_m", tip_cal);
  r.metric("nominal_tip_error_mean_m", tip_nom);
  r.metric("poses_used", c.arm_fit.poses_used);
  r.metric("residual_rms_m", c.arm_fit.rms_m);
  r.metric("arm_collect_s", c.arm.seconds);
  r.paper_value("l1_error_m", 0.046);
  r.paper_value("l2_error_m", 0.013);
  Table tb;
  tb.header = {"parameter", "truth", "nominal", "calibrated", "error", "goal"};
  tb.rows.push_back({"l1 [m]", fmt(t.l1_m, 4), fmt(n.l1_m, 4), fmt(a.l1_m, 4),
                     fmt(std::abs(a.l1_m - t.l1_m), 4), "<= 0.01"});
  tb.rows.push_back({"l2 [m]", fmt(t.l2_m, 4), fmt(n.l2_m, 4), fmt(a.l2_m, 4),
                     fmt(std::abs(a.l2_m - t.l2_m), 4), "<= 0.01"});
  tb.rows.push_back({"alpha1 [deg]", fmt(t.alpha1_rad / kDeg), fmt(n.alpha1_rad / kDeg),
                     fmt(a.alpha1_rad / kDeg), fmt(deg(a.alpha1_rad - t.alpha1_rad)), "<= 0.2"});
  tb.rows.push_back({"alpha2 [deg]", fmt(t.alpha2_rad / kDeg), fmt(n.alpha2_rad / kDeg),
                     fmt(a.alpha2_rad / kDeg), fmt(deg(a.alpha2_rad - t.alpha2_rad)), "<= 0.2"});
  tb.rows.push_back({"alpha3 [deg]", fmt(t.alpha3_rad / kDeg), fmt(n.alpha3_rad / kDeg),
                     fmt(a.alpha3_rad / kDeg), fmt(deg(a.alpha3_rad - t.alpha3_rad)), "<= 0.5"});
  tb.rows.push_back({"bucket tip r [m]", fmt(t.bucket_tip_m, 4), fmt(n.bucket_tip_m, 4),
                     fmt(a.bucket_tip_m, 4), fmt(std::abs(a.bucket_tip_m - t.bucket_tip_m), 4), ""});
  tb.rows.push_back({"tip error, 50 still poses [m]", "", fmt(tip_nom, 4), fmt(tip_cal, 4), "", "<= 0.015"});
  tb.rows.push_back({"poses used", "", "", std::to_string(c.arm_fit.poses_used), "", "<= 12"});
  r.tables.push_back(tb);
  for (const std::string& w : c.arm_fit.warnings) r.notes.push_back("solve: " + w);
  r.notes.push_back("Collect took " + fmt(c.arm.seconds, 1) + " s of daemon time for " +
                    std::to_string(c.arm.data.poses.size()) + " poses; RMS residual " +
                    fmt(c.arm_fit.rms_m * 1000, 2) + " mm.");
  write_tool_plots(r, o, "arm", calib::to_json(c.arm_fit, c.arm.data.label, c.arm.data.sha256_hex),
                   {"residuals", "loss_surface"});
  return r;
}

Result run_joint_model(const Options& o) {
  Result r;
  r.title = "Joint model through the daemon's calibration sweeps (Section III-B)";
  const std::string nominal_file = o.nominal_machine_file.empty() ? o.machine_file : o.nominal_machine_file;
  const Commissioning& c = commissioning_for(o.plant_file, nominal_file, o.seed);
  const sim::PlantConfig plant = load_plant_source(o.plant_file);
  r.summary =
      "`exc-fit-joints collect` through the in-process daemon on the arm-calibrated file: per joint and "
      "direction a KIND_CALIBRATION_SWEEP task at p_ref = 0.6 through the soft range, then 2.5 s runs at 12 "
      "other duties (0.1 ... 1.0) each way, the others neutral; EXC_STATE recorded; then `fit` (two-stage "
      "least "
      "squares, Eq. 9-10, automatic cleaning). pwm_error_p95: |p_f - p| over held-out constant-duty samples "
      "(every third 0.5 s block), fraction of full duty.";
  double worst_s = 0.0;
  Table tb;
  tb.header = {"joint", "seconds of motion", "pwm_error_p95", "dead zone + / - (fit)",
               "dead zone + / - (plant)"};
  static constexpr const char* kNames[3] = {"boom", "stick", "bucket"};
  for (std::size_t j = 0; j < 3; ++j) {
    const calib::JointFit& f = c.joint_fit.joints[j];
    worst_s = std::max(worst_s, f.seconds_of_motion);
    r.metric(std::string(kNames[j]) + "_pwm_error_p95", f.pwm_error_p95);
    r.metric(std::string(kNames[j]) + "_sweep_seconds", f.seconds_of_motion);
    const double dz_p = sim::effective_deadzone(plant.valves[j], true);
    const double dz_n = sim::effective_deadzone(plant.valves[j], false);
    tb.rows.push_back({kNames[j], fmt(f.seconds_of_motion, 1), fmt(f.pwm_error_p95, 4),
                       fmt(f.model.positive.deadzone) + " / " + fmt(f.model.negative.deadzone),
                       fmt(dz_p) + " / " + fmt(dz_n)});
  }
  r.metric("pwm_error_p95", c.joint_fit.pwm_error_p95);
  r.metric("sweep_seconds_per_joint", worst_s);
  r.metric("sweep_runs", c.sweeps.runs);
  r.metric("sweep_collect_s", c.sweeps.seconds);
  tb.rows.push_back({"goal", "<= 180", "<= 0.01", "", ""});
  r.tables.push_back(tb);
  for (const std::string& w : c.joint_fit.warnings) r.notes.push_back("fit: " + w);
  for (const std::string& n : c.sweeps.notes) r.notes.push_back("sweep ended early: " + n);
  write_tool_plots(r, o, "joints", calib::to_json(c.joint_fit, c.sweeps.data.label, c.sweeps.data.sha256_hex),
                   {"omega_m", "v_n", "pwm_error"});
  return r;
}

}  // namespace exc::bench

namespace exc::bench {

Result run_valve_timing(const Options& o) {
  Result r;
  r.title = "Valve timing identified by commissioning, against the plant's truth";
  const std::string nominal_file = o.nominal_machine_file.empty() ? o.machine_file : o.nominal_machine_file;
  const Commissioning& c = commissioning_for(o.plant_file, nominal_file, o.seed);
  const sim::PlantConfig plant = load_plant_source(o.plant_file);
  r.summary =
      "`exc-fit-joints collect-timing` through the in-process daemon on the joint-fitted file (duty steps "
      "from rest at 0.5 and 0.8, 0.25 s staircases of 0.01 through each dead zone at two postures, as "
      "KIND_CALIBRATION_SWEEP tasks with a timed profile), then `fit-timing`. Truth: the plant's "
      "ValveConfig. The dead time identified is command frame -> first motion in the inclinometers: the "
      "valve's plus the loop's transport and sensing delay (the observable); its error is against the "
      "plant's dead time plus the median over joints and directions of that offset (the loop latency, "
      "reported beside it). Dead zone in pilot duty (the plant's deadzone_pos/neg), hysteresis full width.";
  static constexpr const char* kNames[3] = {"boom", "stick", "bucket"};
  static constexpr const char* kDir[2] = {"+", "-"};
  std::vector<double> offsets;
  for (std::size_t j = 0; j < 3; ++j)
    for (std::size_t d = 0; d < 2; ++d)
      if (c.timing_fit.joints[j][d].fitted)
        offsets.push_back(c.timing_fit.joints[j][d].timing.dead_time_s - plant.valves[j].dead_time_s);
  std::sort(offsets.begin(), offsets.end());
  const double latency = offsets.empty() ? 0.0 : offsets[offsets.size() / 2];
  double e_dt = 0.0, e_lag = 0.0, e_h = 0.0, e_dz = 0.0;
  Table tb;
  tb.header = {"joint dir",
               "dead time id / plant [s]",
               "lag id / plant [s]",
               "hysteresis id / plant",
               "dead zone id / plant (span)",
               "fit RMS [rad/s]"};
  for (std::size_t j = 0; j < 3; ++j)
    for (std::size_t d = 0; d < 2; ++d) {
      const calib::DirectionTimingFit& f = c.timing_fit.joints[j][d];
      if (!f.fitted) continue;
      const sim::ValveConfig& v = plant.valves[j];
      const double dz = d == 0 ? v.deadzone_pos : v.deadzone_neg;
      e_dt = std::max(e_dt, std::abs(f.timing.dead_time_s - latency - v.dead_time_s));
      e_lag = std::max(e_lag, std::abs(f.timing.lag_s - v.spool_tau_s));
      e_h = std::max(e_h, std::abs(f.timing.hysteresis - v.hysteresis));
      e_dz = std::max(e_dz, std::abs(f.timing.deadzone - dz));
      tb.rows.push_back(
          {std::string(kNames[j]) + " " + kDir[d],
           fmt(f.timing.dead_time_s, 3) + " / " + fmt(v.dead_time_s, 3) + " + " + fmt(latency, 3),
           fmt(f.timing.lag_s, 3) + " / " + fmt(v.spool_tau_s, 3),
           fmt(f.timing.hysteresis, 3) + " / " + fmt(v.hysteresis, 3),
           fmt(f.timing.deadzone, 3) + " / " + fmt(dz, 3) + " (" + fmt(f.timing.deadzone_span, 3) + ")",
           fmt(f.rms_rad_s, 4)});
    }
  r.tables.push_back(tb);
  double timing_motion = 0.0, sweep_motion = 0.0;
  for (std::size_t j = 0; j < 3; ++j) {
    timing_motion += c.timing.motion_s[j];
    sweep_motion += c.sweeps.motion_s[j];
  }
  r.metric("valve_dead_time_error_s", e_dt);
  r.metric("valve_loop_latency_s", latency);
  r.metric("valve_lag_error_s", e_lag);
  r.metric("valve_hysteresis_error", e_h);
  r.metric("valve_deadzone_error", e_dz);
  r.metric("valve_fit_rms_rad_s", c.timing_fit.rms_rad_s);
  r.metric("valve_timing_motion_s", timing_motion);
  r.metric("valve_timing_collect_s", c.timing.seconds);
  // The arm's collect drives between still poses: its daemon time bounds its motion from above.
  r.metric("commission_motion_s", c.arm.seconds + sweep_motion + timing_motion);
  r.notes.push_back("Commissioning: arm collect " + fmt(c.arm.seconds, 1) +
                    " s (daemon time, poses held still "
                    "included), sweeps " +
                    fmt(sweep_motion, 1) + " s with a duty, timing " + fmt(timing_motion, 1) +
                    " s with a duty (" + std::to_string(c.timing.runs) + " runs, " +
                    fmt(c.timing.seconds, 1) + " s of daemon time).");
  for (const std::string& n : c.timing.notes) r.notes.push_back("timing run ended early: " + n);
  return r;
}

}  // namespace exc::bench
