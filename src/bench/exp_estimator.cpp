// estimator: the daemon's joint-velocity estimate (loop.control_estimate().omega: the one the
// loop feeds back, by the machine file's velocity_estimate.kind; the other one is reported beside
// it with its name as prefix, e.g. slope_boom_omega_rms_error_rad_s; from the four inclinometers' CAN frames)
// against the plant's true joint rates during joint-teleop moves: RMS error, lag (peak of the
// cross-correlation, 1 ms resolution), noise at standstill. And the joint-angle error of Eq. (1) with the
// nominal machine file, against the error the same sensor readings give with the plant's true parameters: the
// part only calibration can remove.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/core/joint_model.hpp"

namespace exc::bench {
namespace {

constexpr std::array<const char*, 3> kJoint{"boom", "stick", "bucket"};

/// Lag [s] maximising the normalised cross-correlation of est (one sample per cycle, at cycle
/// index k -> truth index 10 k) with truth (one sample per ms), for lags 0..max_lag_ms.
double xcorr_lag_s(const std::vector<double>& est, const std::vector<double>& truth_ms, int max_lag_ms,
                   double* peak = nullptr) {
  double best = -2.0;
  int best_lag = 0;
  for (int lag = 0; lag <= max_lag_ms; ++lag) {
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t k = 0; k < est.size(); ++k) {
      const long idx = static_cast<long>(k) * 10 - lag;
      if (idx < 0 || idx >= static_cast<long>(truth_ms.size())) continue;
      const double x = est[k], y = truth_ms[static_cast<std::size_t>(idx)];
      sxy += x * y;
      sxx += x * x;
      syy += y * y;
    }
    const double c = sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : -2.0;
    if (c > best) {
      best = c;
      best_lag = lag;
    }
  }
  if (peak != nullptr) *peak = best;
  return best_lag * 1e-3;
}

/// The joint model of Eq. (9) driven by the valve duty through a dead time and a first-order spool
/// lag, stepped every 1 ms: what the process model alone predicts, without any sensor.
class ModelPrediction {
 public:
  ModelPrediction(const core::JointModel& m, double dead_time_s, double lag_s)
      : m_(m), delay_(static_cast<std::size_t>(std::lround(dead_time_s * 1e3)) + 1, 0.0), lag_s_(lag_s) {}
  double step(double duty, double theta) {
    delay_[head_] = duty;
    head_ = (head_ + 1) % delay_.size();
    spool_ += (1.0 - std::exp(-1e-3 / lag_s_)) * (delay_[head_] - spool_);  // the oldest = delayed duty
    return m_.velocity(theta, spool_);
  }

 private:
  core::JointModel m_;
  std::vector<double> delay_;
  std::size_t head_ = 0;
  double lag_s_;
  double spool_ = 0.0;
};

/// RMS of err over the indices where keep[i].
double rms_where(const std::vector<double>& err, const std::vector<bool>& keep) {
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < err.size(); ++i) {
    if (!keep[i]) continue;
    s += err[i] * err[i];
    ++n;
  }
  return n > 0 ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}

/// The operator's axes at time t of the schedule: 2 s standstill, then 6 s sinusoidal moves of
/// each joint alone, then 6 s of all three.
std::array<double, 3> schedule_axes(double t) {
  constexpr double kStill = 2.0, kSeg = 6.0;
  std::array<double, 3> axes{0, 0, 0};
  if (t < kStill) return axes;
  const double u = t - kStill;
  const int seg = std::min(3, static_cast<int>(u / kSeg));
  const double s = u - seg * kSeg;
  const std::array<double, 3> amp{0.5, 0.5, 0.6};
  const std::array<double, 3> period{3.0, 2.0, 1.5};
  for (int j = 0; j < 3; ++j) {
    if (seg == j || seg == 3)
      axes[static_cast<std::size_t>(j)] = amp[j] * std::sin(2.0 * std::numbers::pi * s / period[j]);
  }
  return axes;
}

/// Cycles within 0.2 s of a true joint acceleration above 20 rad/s^2 on any joint (the breakdown's
/// impact rule, below).
std::vector<bool> impact_cycles_of(const std::array<std::vector<double>, 3>& true_w, double period_s) {
  const std::size_t n = true_w[0].size();
  std::vector<bool> impact(n, false);
  const int win = static_cast<int>(std::lround(0.2 / period_s));
  for (std::size_t k = 1; k < n; ++k) {
    bool hard = false;
    for (std::size_t j = 0; j < 3; ++j)
      hard = hard || std::abs(true_w[j][k] - true_w[j][k - 1]) / period_s > 20.0;
    if (!hard) continue;
    for (int d = -win; d <= win; ++d) {
      const long i = static_cast<long>(k) + d;
      if (i >= 0 && i < static_cast<long>(n)) impact[static_cast<std::size_t>(i)] = true;
    }
  }
  return impact;
}

/// The same schedule on the plant with its sensors sending angular-rate frames (ARI, PGN 61482) and
/// the machine file saying so (`sensors.*.rate_frame: true`): the rates reach the Kalman filter.
struct RatePass {
  std::array<double, 3> rms{}, lag{}, impacts{}, smooth{}, still{};
  double all_rms = 0.0;
  std::uint64_t rate_frames = 0;   // fed to the estimate, all sensors
  std::uint64_t rate_dropped = 0;  // malformed, not valid, implausible or unexpected
};

RatePass run_with_rates(const Options& o, core::MachineConfig machine) {
  sim::PlantConfig plant = sim::load_plant(o.plant_file);
  plant.inclinometer.rate_frame = true;
  for (core::SensorMapping& s : machine.sensors.sensor) s.rate_frame = true;
  LockstepRig rig(std::move(plant), machine, o.seed);
  if (!rig.engage()) throw std::runtime_error("estimator: with rate frames, the daemon did not engage");
  const double total = 2.0 + 4 * 6.0;
  const auto cycles = static_cast<int>(rig.runner.cycles_in(total));
  std::array<std::vector<double>, 3> est, tru, still, seg_est, seg_true_ms;
  for (int i = 0; i < cycles; ++i) {
    const double t = static_cast<double>(i) * rig.period_s();
    rig.commands.teleop(schedule_axes(t), true);
    rig.cycle_only();
    const Eigen::Vector3d w = rig.loop.control_estimate().omega;
    const sim::Truth tr = rig.sim.truth();
    const int segment = t >= 2.0 ? std::min(3, static_cast<int>((t - 2.0) / 6.0)) : -1;
    for (std::size_t j = 0; j < 3; ++j) {
      const double wj = w[static_cast<Eigen::Index>(j)];
      if (t >= 2.0) {
        est[j].push_back(wj);
        tru[j].push_back(tr.omega_rad_s[j]);
      }
      if (segment == static_cast<int>(j)) seg_est[j].push_back(wj);
      if (t >= 0.5 && t < 2.0) still[j].push_back(wj);
    }
    for (int ms = 0; ms < rig.substeps_per_cycle(); ++ms) {
      if (segment >= 0 && segment < 3)
        seg_true_ms[static_cast<std::size_t>(segment)].push_back(
            rig.sim.truth().omega_rad_s[static_cast<std::size_t>(segment)]);
      rig.substep();
    }
  }
  RatePass out;
  const std::vector<bool> impact = impact_cycles_of(tru, rig.period_s());
  std::vector<bool> smooth(impact.size());
  for (std::size_t k = 0; k < impact.size(); ++k) smooth[k] = !impact[k];
  std::vector<double> all;
  for (std::size_t j = 0; j < 3; ++j) {
    std::vector<double> err(est[j].size());
    for (std::size_t k = 0; k < err.size(); ++k) err[k] = est[j][k] - tru[j][k];
    all.insert(all.end(), err.begin(), err.end());
    out.rms[j] = rms(err);
    out.lag[j] = xcorr_lag_s(seg_est[j], seg_true_ms[j], 200);
    out.impacts[j] = rms_where(err, impact);
    out.smooth[j] = rms_where(err, smooth);
    out.still[j] = stddev(still[j]);
  }
  out.all_rms = rms(all);
  const daemon::SensorFrontendCounts& c = rig.loop.sensors().counts();
  for (std::size_t s = 0; s < 4; ++s) {
    out.rate_frames += c.rate_frames[s];
    out.rate_dropped +=
        c.rate_malformed[s] + c.rate_not_valid[s] + c.rate_implausible[s] + c.rate_unexpected[s];
  }
  return out;
}

/// What the schedule recorded through the daemon: est_w / true_w_cycle every moving cycle; seg_*:
/// only the joint's own single-joint segment (the lag is measured there, where its rate is the only
/// motion); move_true_ms: the truth every 1 ms over the moving phase (cycle k of it at index 10 k);
/// model_*: the joint model's own prediction at each moving cycle.
struct Recording {
  std::array<std::vector<double>, 3> other_w, seg_other, est_w, true_w_cycle, seg_est, seg_true_ms, still_w,
      err_theta_nom, err_theta_true;
  std::vector<double> err_stick_end_nom, err_stick_end_true;
  std::array<std::int64_t, 4> max_age_ns{};
  std::array<std::vector<double>, 3> move_true_ms, model_plant_valves, model_file_valves;
  Trace tr;
};

// The one pass of the daemon through the schedule; every figure below is computed from what it
// recorded, so it is separate from the figures.
Recording record_schedule(LockstepRig& rig, const core::MachineConfig& machine, bool kalman_used,
                          const core::ArmParameters& truth_arm) {
  // Schedule: 2 s standstill, then 6 s sinusoidal moves of each joint alone, then 6 s of all three.
  constexpr double kStill = 2.0, kSeg = 6.0;
  const double total = kStill + 4 * kSeg;
  const auto cycles = static_cast<int>(rig.runner.cycles_in(total));
  Recording rec;
  // The joint model's own prediction at each moving cycle, for the error breakdown: driven by the
  // valve duty the plant applied, through the plant's true valve timing, and through the machine file's.
  const sim::PlantConfig& plant_cfg = rig.sim.plant().config();
  std::vector<ModelPrediction> pred_plant, pred_file;
  for (std::size_t j = 0; j < 3; ++j) {
    pred_plant.emplace_back(machine.joint_model[j], plant_cfg.valves[j].dead_time_s,
                            plant_cfg.valves[j].spool_tau_s);
    pred_file.emplace_back(machine.joint_model[j], machine.velocity_estimate.valve[j].dead_time_s,
                           machine.velocity_estimate.valve[j].lag_s);
  }
  std::array<double, 3> pred_a{}, pred_b{};
  rec.tr.name = "estimator";
  rec.tr.attributes = {{"omega_unit", "rad/s"}, {"time_unit", "s"}};
  const double t_begin = rig.t_s();
  for (int i = 0; i < cycles; ++i) {
    const double t = static_cast<double>(i) * rig.period_s();
    rig.commands.teleop(schedule_axes(t), true);
    rig.cycle_only();
    const core::EstimatedState& e = rig.loop.estimate();
    // The estimate the loop feeds back (the machine file's velocity_estimate.kind) and the other.
    const Eigen::Vector3d w_used = rig.loop.control_estimate().omega;
    const Eigen::Vector3d w_other = kalman_used ? e.omega : Eigen::Vector3d(rig.loop.kalman().omega);
    for (std::size_t s = 0; s < 4; ++s) rec.max_age_ns[s] = std::max(rec.max_age_ns[s], e.sample_age_ns[s]);
    const sim::Truth tru = rig.sim.truth();
    const bool moving_phase = t >= kStill;
    const int segment = moving_phase ? std::min(3, static_cast<int>((t - kStill) / kSeg)) : -1;
    const bool settled_still = t >= 0.5 && t < kStill;  // give the estimate time after the enable
    const core::JointVector theta_true_par = core::joint_angles_from_sensors(truth_arm, e.phi);
    const Eigen::Vector2d end_true_par = core::stick_end_position(truth_arm, theta_true_par);
    for (std::size_t j = 0; j < 3; ++j) {
      const auto ji = static_cast<Eigen::Index>(j);
      if (moving_phase) {
        rec.model_plant_valves[j].push_back(pred_a[j]);
        rec.model_file_valves[j].push_back(pred_b[j]);
        rec.est_w[j].push_back(w_used[ji]);
        rec.other_w[j].push_back(w_other[ji]);
        rec.true_w_cycle[j].push_back(tru.omega_rad_s[j]);
      }
      if (segment == static_cast<int>(j)) {
        rec.seg_est[j].push_back(w_used[ji]);
        rec.seg_other[j].push_back(w_other[ji]);
      }
      if (settled_still) rec.still_w[j].push_back(w_used[ji]);
      if (t >= 0.5) {
        rec.err_theta_nom[j].push_back(e.theta[ji] - tru.theta_rad[j]);
        rec.err_theta_true[j].push_back(theta_true_par[ji] - tru.theta_rad[j]);
      }
    }
    if (t >= 0.5) {
      rec.err_stick_end_nom.push_back(std::hypot(e.pose.stick_end_m.x() - tru.stick_end_m[0],
                                                 e.pose.stick_end_m.y() - tru.stick_end_m[1]));
      rec.err_stick_end_true.push_back(
          std::hypot(end_true_par.x() - tru.stick_end_m[0], end_true_par.y() - tru.stick_end_m[1]));
    }
    rec.tr.column("t_s").push_back(rig.t_s() - t_begin);
    rec.tr.column("tip_depth_m").push_back(tru.tip_depth_m);
    for (std::size_t j = 0; j < 3; ++j) {
      rec.tr.column(std::string(kJoint[j]) + "_omega_est").push_back(w_used[static_cast<Eigen::Index>(j)]);
      rec.tr.column(std::string(kJoint[j]) + "_omega_true").push_back(tru.omega_rad_s[j]);
    }
    // Truth at 1 ms through the cycle, for the lag estimate.
    for (int ms = 0; ms < rig.substeps_per_cycle(); ++ms) {
      const sim::Truth tm = rig.sim.truth();
      for (std::size_t j = 0; j < 3; ++j) {
        if (moving_phase) rec.move_true_ms[j].push_back(tm.omega_rad_s[j]);
        pred_a[j] = pred_plant[j].step(tm.duty[j], tm.theta_rad[j]);
        pred_b[j] = pred_file[j].step(tm.duty[j], tm.theta_rad[j]);
      }
      if (segment >= 0 && segment < 3) {
        rec.seg_true_ms[static_cast<std::size_t>(segment)].push_back(
            rig.sim.truth().omega_rad_s[static_cast<std::size_t>(segment)]);
      }
      rig.substep();
    }
  }
  return rec;
}

struct VelocityTables {
  Table vel, oth, ang;
};

// The velocity and angle figures of the estimate the loop feeds back, and of the other estimator
// on the same run: one table each, built from the recording alone.
VelocityTables velocity_figures(Result& r, const Recording& rec, bool kalman_used) {
  Table vel;
  vel.header = {"joint",
                "RMS error moving [rad/s]",
                "p95 abs error [rad/s]",
                "RMS true rate [rad/s]",
                "lag [ms]",
                "xcorr peak",
                "noise at standstill (std) [rad/s]"};
  Table ang;
  ang.header = {"joint", "nominal file: mean error [deg]", "max abs error [deg]",
                "true parameters: mean error [deg]", "max abs error [deg]"};
  std::vector<double> all_err;
  for (std::size_t j = 0; j < 3; ++j) {
    std::vector<double> err(rec.est_w[j].size());
    for (std::size_t k = 0; k < err.size(); ++k) err[k] = rec.est_w[j][k] - rec.true_w_cycle[j][k];
    all_err.insert(all_err.end(), err.begin(), err.end());
    double peak = 0.0;
    const double lag = xcorr_lag_s(rec.seg_est[j], rec.seg_true_ms[j], 200, &peak);
    std::vector<double> abs_err(err.size());
    for (std::size_t k = 0; k < err.size(); ++k) abs_err[k] = std::abs(err[k]);
    const double p95 = quantile(abs_err, 0.95);
    const std::string n = kJoint[j];
    r.metric(n + "_omega_rms_error_rad_s", rms(err));
    r.metric(n + "_omega_p95_abs_error_rad_s", p95);
    r.metric(n + "_omega_lag_s", lag);
    r.metric(n + "_omega_standstill_noise_rad_s", stddev(rec.still_w[j]));
    r.metric(n + "_theta_mean_error_nominal_rad", mean(rec.err_theta_nom[j]));
    r.metric(n + "_theta_max_abs_error_nominal_rad", max_abs(rec.err_theta_nom[j]));
    r.metric(n + "_theta_mean_error_true_params_rad", mean(rec.err_theta_true[j]));
    r.metric(n + "_theta_max_abs_error_true_params_rad", max_abs(rec.err_theta_true[j]));
    vel.rows.push_back({n, fmt(rms(err), 4), fmt(p95, 4), fmt(rms(rec.true_w_cycle[j]), 3), fmt_ms(lag, 0),
                        fmt(peak, 3), fmt(stddev(rec.still_w[j]), 5)});
    constexpr double deg = 180.0 / std::numbers::pi;
    ang.rows.push_back(
        {n, fmt(mean(rec.err_theta_nom[j]) * deg, 2), fmt(max_abs(rec.err_theta_nom[j]) * deg, 2),
         fmt(mean(rec.err_theta_true[j]) * deg, 2), fmt(max_abs(rec.err_theta_true[j]) * deg, 2)});
  }
  r.metric("omega_rms_error_rad_s", rms(all_err));
  // The other estimator, on the same run (it sees the same frames and commands, but does not close
  // the loop).
  const std::string other = kalman_used ? "slope" : "kalman";
  r.metric("estimator_used_is_kalman", kalman_used ? 1.0 : 0.0);
  Table oth;
  oth.header = {"joint", "used: " + std::string(kalman_used ? "kalman" : "slope") + " RMS [rad/s] / lag [ms]",
                "other: " + other + " RMS [rad/s] / lag [ms]"};
  for (std::size_t j = 0; j < 3; ++j) {
    std::vector<double> err(rec.other_w[j].size()), err_used(rec.est_w[j].size());
    for (std::size_t k = 0; k < err.size(); ++k) err[k] = rec.other_w[j][k] - rec.true_w_cycle[j][k];
    for (std::size_t k = 0; k < err_used.size(); ++k) err_used[k] = rec.est_w[j][k] - rec.true_w_cycle[j][k];
    const double lag = xcorr_lag_s(rec.seg_other[j], rec.seg_true_ms[j], 200);
    const double lag_used = xcorr_lag_s(rec.seg_est[j], rec.seg_true_ms[j], 200);
    r.metric(other + "_" + kJoint[j] + "_omega_rms_error_rad_s", rms(err));
    r.metric(other + "_" + kJoint[j] + "_omega_lag_s", lag);
    oth.rows.push_back({kJoint[j], fmt(rms(err_used), 4) + " / " + fmt_ms(lag_used, 0),
                        fmt(rms(err), 4) + " / " + fmt_ms(lag, 0)});
  }
  return {vel, oth, ang};
}

struct Breakdown {
  Table why;
  std::string note;
};

// Where the error comes from (impacts against the rest, lag, bias, noise, the model alone): the
// figures that explain the RMS, a table of their own. `sub`: sub-steps per control cycle.
Breakdown error_breakdown(Result& r, const Recording& rec, const sim::PlantConfig& plant_cfg, int sub,
                          double period_s) {
  // Where the error comes from. Impacts: cycles within 0.2 s of a true joint acceleration above
  // 20 rad/s^2 on any joint (the arm stopping hard, the tip striking the soil: the joints ring on
  // their oil columns, uncommanded, at 10-20 Hz); an operator's sinusoid or a valve start reaches a
  // few rad/s^2. Their floor: the error of a perfect angle path that is only late by the sensors'
  // own latency (CAN delay + output filter group delay), truth(t) - truth(t - latency).
  const std::size_t n_mov = rec.est_w[0].size();
  const std::vector<bool> impact = impact_cycles_of(rec.true_w_cycle, period_s);
  std::vector<bool> smooth(n_mov);
  for (std::size_t k = 0; k < n_mov; ++k) smooth[k] = !impact[k];
  double impact_cycles = 0;
  for (bool b : impact) impact_cycles += b ? 1.0 : 0.0;
  r.metric("impact_time_fraction", n_mov > 0 ? impact_cycles / static_cast<double>(n_mov) : 0.0);
  const auto latency_ms = static_cast<long>(
      std::lround(1e3 * (plant_cfg.inclinometer.can_delay_s +
                         1.0 / (2.0 * std::numbers::pi * plant_cfg.inclinometer.output_lpf_hz))));
  Table why;
  why.header = {"joint",
                "RMS total",
                "impacts: RMS (share of MS)",
                "impacts: latency floor",
                "rest: RMS",
                "rest: lag-free RMS (lag)",
                "rest: bias + / -",
                "rest: noise",
                "model alone: plant / file valves"};
  for (std::size_t j = 0; j < 3; ++j) {
    std::vector<double> err(n_mov), floor_err(n_mov), ea(n_mov), eb(n_mov);
    for (std::size_t k = 0; k < n_mov; ++k) {
      err[k] = rec.est_w[j][k] - rec.true_w_cycle[j][k];
      const long i = static_cast<long>(k) * sub;
      floor_err[k] = i - latency_ms >= 0 ? rec.move_true_ms[j][static_cast<std::size_t>(i)] -
                                               rec.move_true_ms[j][static_cast<std::size_t>(i - latency_ms)]
                                         : 0.0;
      ea[k] = rec.model_plant_valves[j][k] - rec.true_w_cycle[j][k];
      eb[k] = rec.model_file_valves[j][k] - rec.true_w_cycle[j][k];
    }
    double ms_all = 0.0, ms_imp = 0.0;
    for (std::size_t k = 0; k < n_mov; ++k) {
      ms_all += err[k] * err[k];
      if (impact[k]) ms_imp += err[k] * err[k];
    }
    const double share = ms_all > 0.0 ? ms_imp / ms_all : 0.0;
    // Lag-free: the estimate against the truth shifted by the best lag (outside the impacts).
    double best = 1e9;
    int best_lag = 0;
    for (int d = 0; d <= 60; ++d) {
      double sq = 0.0;
      std::size_t n = 0;
      for (std::size_t k = 0; k < n_mov; ++k) {
        const long i = static_cast<long>(k) * sub - d;
        if (!smooth[k] || i < 0) continue;
        const double e = rec.est_w[j][k] - rec.move_true_ms[j][static_cast<std::size_t>(i)];
        sq += e * e;
        ++n;
      }
      const double v = n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0.0;
      if (v < best) {
        best = v;
        best_lag = d;
      }
    }
    // Bias while moving, each direction; noise: the error less its centred 5-cycle mean.
    std::vector<double> pos, neg, hf;
    for (std::size_t k = 0; k < n_mov; ++k) {
      if (!smooth[k]) continue;
      if (rec.true_w_cycle[j][k] > 0.05) pos.push_back(err[k]);
      if (rec.true_w_cycle[j][k] < -0.05) neg.push_back(err[k]);
      if (k >= 2 && k + 2 < n_mov) {
        const double m5 = (err[k - 2] + err[k - 1] + err[k] + err[k + 1] + err[k + 2]) / 5.0;
        hf.push_back(err[k] - m5);
      }
    }
    const std::string n = kJoint[j];
    const double rms_imp = rms_where(err, impact), rms_rest = rms_where(err, smooth);
    const double floor_imp = rms_where(floor_err, impact);
    const double ma = rms_where(ea, smooth), mb = rms_where(eb, smooth);
    r.metric(n + "_omega_rms_error_impacts_rad_s", rms_imp);
    r.metric(n + "_omega_impact_share_of_mean_square", share);
    r.metric(n + "_omega_impact_latency_floor_rad_s", floor_imp);
    r.metric(n + "_omega_rms_error_smooth_rad_s", rms_rest);
    r.metric(n + "_omega_rms_error_smooth_lag_free_rad_s", best);
    r.metric(n + "_omega_smooth_lag_s", best_lag * 1e-3);
    r.metric(n + "_omega_bias_extend_rad_s", mean(pos));
    r.metric(n + "_omega_bias_retract_rad_s", mean(neg));
    r.metric(n + "_omega_noise_moving_rad_s", rms(hf));
    r.metric(n + "_model_rms_error_plant_valves_rad_s", ma);
    r.metric(n + "_model_rms_error_file_valves_rad_s", mb);
    why.rows.push_back(
        {n, fmt(rms(err), 4), fmt(rms_imp, 4) + " (" + fmt(100.0 * share, 0) + " %)", fmt(floor_imp, 4),
         fmt(rms_rest, 4), fmt(best, 4) + " (" + std::to_string(best_lag) + " ms)",
         fmt(mean(pos), 4) + " / " + fmt(mean(neg), 4), fmt(rms(hf), 4), fmt(ma, 3) + " / " + fmt(mb, 3)});
  }
  std::string note =
      "Where the error comes from (all in rad/s, over the moving phases). Impacts: the cycles within "
      "0.2 s of a true joint acceleration above 20 rad/s^2 on any joint (" +
      fmt(100.0 * (n_mov > 0 ? impact_cycles / static_cast<double>(n_mov) : 0.0), 0) +
      " % of the moving time here): the arm stopping hard or the tip striking the soil, after which the "
      "joints ring, uncommanded, on their oil columns at 10-20 Hz. Their latency floor is the error of "
      "a perfect angle path that is only late by the sensors' own latency (" +
      std::to_string(latency_ms) +
      " ms: CAN delay and output filter), truth(t) - truth(t - latency): no estimate from these sensors "
      "without a model of the ringing does much better. Rest: everything else; lag-free is the RMS "
      "against the truth shifted by the lag that minimises it; bias is the mean error while the joint "
      "moves each way; noise the error less its centred 5-cycle mean. Model alone: Eq. (9) with the "
      "machine file's fitted joint model at the true angle, driven by the plant's applied duty through "
      "the plant's true valve timing, or through the file's.";
  return {why, note};
}

// The schedule again with the sensors' angular-rate frames on (plant and machine file): a second
// run, its figures beside the first's.
void rate_frame_figures(Result& r, const Options& o, const core::MachineConfig& machine) {
  const RatePass wr = run_with_rates(o, machine);
  const auto metric_of = [&r](const std::string& name) {
    for (const auto& [k, v] : r.metrics)
      if (k == name) return v;
    return std::nan("");
  };
  Table rt;
  rt.header = {
      "joint",     "RMS: angles only / with rates", "lag [ms]: angles only / with rates", "impacts: RMS",
      "rest: RMS", "standstill noise (std)"};
  for (std::size_t j = 0; j < 3; ++j) {
    const std::string n = kJoint[j];
    r.metric(n + "_omega_rms_error_with_rates_rad_s", wr.rms[j]);
    r.metric(n + "_omega_lag_with_rates_s", wr.lag[j]);
    r.metric(n + "_omega_rms_error_impacts_with_rates_rad_s", wr.impacts[j]);
    r.metric(n + "_omega_rms_error_smooth_with_rates_rad_s", wr.smooth[j]);
    r.metric(n + "_omega_standstill_noise_with_rates_rad_s", wr.still[j]);
    const double base = metric_of(n + "_omega_rms_error_rad_s");
    const double base_lag = metric_of(n + "_omega_lag_s");
    const double base_imp = metric_of(n + "_omega_rms_error_impacts_rad_s");
    const double base_smooth = metric_of(n + "_omega_rms_error_smooth_rad_s");
    const double base_still = metric_of(n + "_omega_standstill_noise_rad_s");
    rt.rows.push_back(
        {n, fmt(base, 4) + " / " + fmt(wr.rms[j], 4), fmt_ms(base_lag, 0) + " / " + fmt_ms(wr.lag[j], 0),
         fmt(base_imp, 4) + " / " + fmt(wr.impacts[j], 4), fmt(base_smooth, 4) + " / " + fmt(wr.smooth[j], 4),
         fmt(base_still, 5) + " / " + fmt(wr.still[j], 5)});
  }
  r.metric("omega_rms_error_with_rates_rad_s", wr.all_rms);
  r.metric("rate_frames_fed_with_rates", static_cast<double>(wr.rate_frames));
  r.metric("rate_frames_dropped_with_rates", static_cast<double>(wr.rate_dropped));
  r.tables.push_back(rt);
  r.notes.push_back(
      "With rate frames: the same schedule again, on the plant with `inclinometer.rate_frame: true` "
      "(its fused sensors send ARI, PGN 61482, right behind each angle frame) and the same machine "
      "file with `sensors.*.rate_frame: true` (commissioning reads the angle frames only, so the "
      "calibrated file is the same but for that key). The daemon fed " +
      std::to_string(wr.rate_frames) + " rate samples to the Kalman filter and dropped " +
      std::to_string(wr.rate_dropped) +
      ". Each cell: angles only / with rates. The gyro's rate reaches the daemon as late as the angle "
      "(the same output filter and CAN delay), so it cannot lower the impacts' latency floor.");
}

// What the nominal file does not know, for the reader (the daemon never sees it): the plant's
// hidden parameters and the stick-end error they cause.
void hidden_truth_tables(Result& r, const sim::PlantConfig& pc, const core::ArmParameters& truth_arm,
                         const core::MachineConfig& machine, const Recording& rec) {
  // The hidden truth the nominal file does not know (for the reader; the daemon never sees it).
  Table hidden;
  hidden.header = {"plant (hidden truth)", "boom", "stick", "bucket", "cab"};
  std::vector<std::string> a{"sensor mounting offset alpha + bias [deg]"};
  for (int s = 0; s < 4; ++s)
    a.push_back(fmt((pc.sensors[static_cast<std::size_t>(s)].alpha_rad +
                     pc.sensors[static_cast<std::size_t>(s)].bias_rad) *
                        180.0 / std::numbers::pi,
                    2));
  hidden.rows.push_back(a);
  hidden.rows.push_back({"link length true / nominal [m]",
                         fmt(truth_arm.l1_m, 3) + " / " + fmt(machine.arm.l1_m, 3),
                         fmt(truth_arm.l2_m, 3) + " / " + fmt(machine.arm.l2_m, 3), "", ""});
  r.tables.push_back(hidden);

  Table pos;
  pos.header = {"stick-end position (Eq. 2)", "mean error [m]", "max error [m]"};
  pos.rows.push_back(
      {"nominal machine file", fmt(mean(rec.err_stick_end_nom), 3), fmt(max_abs(rec.err_stick_end_nom), 3)});
  pos.rows.push_back({"plant's true parameters", fmt(mean(rec.err_stick_end_true), 3),
                      fmt(max_abs(rec.err_stick_end_true), 3)});
  r.tables.push_back(pos);
}

/// The latency the sensors report in byte 7 [s]: the group delay of the fused sensor's output
/// filter, else of the plain one's low-pass.
double latency_byte_s_of(const sim::InclinometerConfig& inc) {
  const bool fused = inc.model == sim::InclinometerModel::kFused;
  return 1.0 / (2.0 * std::numbers::pi * (fused ? inc.output_lpf_hz : inc.lpf_hz));
}

// How close normal operation comes to the stale rule: its own table, metric and note.
void sample_age_figures(Result& r, const core::MachineConfig& machine, const Recording& rec,
                        const sim::InclinometerConfig& inc) {
  // How close normal operation comes to the stale rule: the age the supervisor judges is the time
  // since the newest frame of that sensor arrived.
  Table age;
  age.header = {"sensor sample age at the cycle", "boom", "stick", "bucket", "cab", "stale limit"};
  std::vector<std::string> row{"max during this run [ms]"};
  const double stale_s = machine.safety.sensor_stale_periods * machine.sensors.sensor[0].period_s;
  constexpr std::array<const char*, 4> kSensorName{"boom", "stick", "bucket", "cab"};
  double min_margin = 1e9;
  for (std::size_t s = 0; s < 4; ++s) {
    const double age_s = static_cast<double>(rec.max_age_ns[s]) * 1e-9;
    r.metric(std::string(kSensorName[s]) + "_sensor_max_sample_age_s", age_s);
    min_margin = std::min(min_margin, stale_s - age_s);
    row.push_back(fmt_ms(age_s, 1));
  }
  row.push_back(fmt_ms(stale_s, 1));
  age.rows.push_back(row);
  r.tables.push_back(age);
  r.metric("stale_rule_min_margin_s", min_margin);
  const bool fused = inc.model == sim::InclinometerModel::kFused;
  const double latency_byte_s = latency_byte_s_of(inc);
  r.notes.push_back(
      "Sample age: the time since the newest frame of each sensor arrived, which is what the stale rule "
      "judges. (Both estimators date each sample earlier, at its arrival minus the latency the sensor "
      "reports in byte 7 — here its " +
      std::string(fused ? "output filter's" : "low-pass's") + " group delay, " + fmt_ms(latency_byte_s, 1) +
      " ms.) In normal operation the smallest margin to the " + fmt_ms(stale_s, 0) + " ms stale limit was " +
      fmt_ms(min_margin, 1) + " ms in this run.");
}

// The experiment's prose: how the run was made and how to read its figures.
void describe(Result& r, const core::MachineConfig& machine, const sim::InclinometerConfig& inc) {
  r.plots.emplace_back("estimator.png", "Estimated vs true joint rates during the joint-teleop moves");
  r.summary =
      "The daemon engaged in joint teleop on the plant: 2 s standstill, then 6 s of sinusoidal axis "
      "commands on the boom, the stick, the bucket alone, then on all three. The velocity estimate is the "
      "one the loop feeds back, `loop.control_estimate().omega`: with `velocity_estimate.kind: kalman` "
      "(the shipped files) the model-based filter of exc/core/joint_kalman.hpp (Eq. (9) through the "
      "valves' dead time and lag, corrected by the four inclinometer angles at their own time stamps), "
      "otherwise the least-squares slopes over each inclinometer's own samples, combined by the "
      "derivative of Eq. (1); the other one is reported beside it. The truth is the plant's joint rate. "
      "Errors are over all moving phases; the lag is the shift that maximises the normalised "
      "cross-correlation of estimate and truth (truth sampled every 1 ms) within the joint's own "
      "single-joint segment. Standstill noise is the standard deviation of the estimate with the valves "
      "neutral.";
  r.notes.push_back(
      "Angle error: Eq. (1) with the daemon's machine file (" +
      std::string(machine.provenance.source == "nominal" ? "nominal"
                                                         : "calibrated: " + machine.provenance.source) +
      ") against the plant's truth, beside the same sensor readings through the plant's true parameters. "
      "The latter leaves only noise, the sensors' latency (their output filter and the CAN delay, times "
      "the joint's speed) and their residual dynamic error; any gap between the two columns is what arm "
      "calibration (Eq. 7-8, exc-calibrate-arm; exc-bench commission before the experiment) has left. "
      "The angles are the slope estimator's (Eq. (1) from each sensor's fitted newest value).");
  r.notes.push_back(
      "Lag sources, for reading the figure: the sensors' own latency (" + fmt_ms(latency_byte_s_of(inc), 0) +
      " ms output filter, dated away by the latency byte, and " + fmt_ms(inc.can_delay_s, 0) +
      " ms CAN delay, which the Kalman filter models as `sensor_delay_s`); the Kalman filter's pull "
      "towards the joint model (`model_time_constant_s`); for the slope estimator its 6-sample window "
      "(~25 ms). Around the soil strikes the lag figure is the sensors' latency itself: see the "
      "breakdown table.");
}

}  // namespace

Result run_estimator(const Options& o) {
  Result r;
  r.title = "State estimation: velocity and angle";
  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  LockstepRig rig(o.plant_file, machine, o.seed);
  if (!rig.engage()) throw std::runtime_error("estimator: the daemon did not engage joint teleop");
  const core::ArmParameters truth_arm = rig.sim.true_arm_parameters();
  const bool kalman_used = machine.velocity_estimate.kind == core::VelocityEstimatorKind::kKalman;
  const sim::PlantConfig& plant_cfg = rig.sim.plant().config();

  const Recording rec = record_schedule(rig, machine, kalman_used, truth_arm);
  const VelocityTables t = velocity_figures(r, rec, kalman_used);
  const Breakdown bd = error_breakdown(r, rec, plant_cfg, rig.substeps_per_cycle(), rig.period_s());
  r.tables.push_back(bd.why);
  // The same schedule with the sensors' angular-rate frames on (plant and machine file), when the
  // plant's sensors have a gyro to send them from.
  if (plant_cfg.inclinometer.model == sim::InclinometerModel::kFused) rate_frame_figures(r, o, machine);
  r.notes.push_back(bd.note);
  r.metric("stick_end_mean_error_nominal_m", mean(rec.err_stick_end_nom));
  r.metric("stick_end_max_error_nominal_m", max_abs(rec.err_stick_end_nom));
  r.metric("stick_end_max_error_true_params_m", max_abs(rec.err_stick_end_true));
  r.paper_value("ffpid_step_mean_abs_error_rad_s", 0.051);  // the closed-loop figure this estimate serves
  r.tables.push_back(t.vel);
  r.tables.push_back(t.oth);
  r.tables.push_back(t.ang);
  hidden_truth_tables(r, rig.sim.plant().config(), truth_arm, machine, rec);
  sample_age_figures(r, machine, rec, plant_cfg.inclinometer);
  r.traces.push_back(rec.tr);
  describe(r, machine, plant_cfg.inclinometer);
  return r;
}

}  // namespace exc::bench
