// plant_realism: the plant's own figures beside their published ranges, for any plant:
// full-stroke times and joint speeds, the boom's up/down time ratio, dead zones and hysteresis per
// valve and direction, the spool's dead time and lag, the residual oscillation after a full-speed
// mid-stroke stop of every joint in both directions (coast, fall-back, first bounce, zeta, settle,
// the chamber pressures the valve block's make-up checks and port reliefs bound), a PLC watchdog
// stop of the boom at 80 % duty, and the drift at zero duty.
//
// Open-loop PLC frames (PlcRig), soil forces off (strokes over the whole range). The plant is read
// through its truth: these are properties of the simulated machine, not of the daemon's estimates.
// The sensor figures (dynamic inclinometer error) are added by the sensor model's owner.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/sim/plant_family.hpp"

namespace exc::bench {
namespace {

using sim::PublishedRange;
namespace pub = sim::published;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::array<const char*, 3> kJointName{"boom", "stick", "bucket"};
constexpr std::array<const char*, 3> kUpName{"up", "out", "curl"};
constexpr std::array<const char*, 3> kDownName{"down", "in", "dump"};

struct Row {
  std::string figure, unit;
  double value;
  PublishedRange range;
  int digits;
};

class Bench {
 public:
  Bench(sim::PlantConfig c, std::uint64_t seed, std::int64_t period_ns) : rig(std::move(c), seed, period_ns) {
    if (!rig.enable()) throw std::runtime_error("plant_realism: the PLC did not enable");
    lim = rig.sim.true_joint_limits();
    initial = rig.sim.plant().config().initial_theta_rad;
  }

  // Rest at `pose` with neutral frames for a moment (pressures settle).
  void rest(const std::array<double, 3>& pose) {
    rig.sim.set_pose(pose);
    for (int i = 0; i < 20; ++i) {
      rig.command({0, 0, 0}, true);
      rig.advance_period();
    }
  }
  // Runs `ms` milliseconds with `duty` sent every command period (or no frames: frames = false);
  // `each` sees the truth every millisecond and may stop the run by returning false.
  void run(int ms, const std::array<double, 3>& duty, const std::function<bool(const sim::Truth&)>& each,
           bool frames = true) {
    for (int k = 0; k < ms; ++k) {
      if (frames && k % rig.substeps_per_period() == 0) rig.command(duty, true);
      rig.sim.advance(kSubstepNs);
      if (!each(rig.sim.truth())) break;
    }
  }
  // The pose a joint's tests start from: the boom's with the stick folded and the bucket curled
  // (tip near the cab); the stick's and bucket's with the boom raised.
  std::array<double, 3> pose_for(int j) const {
    std::array<double, 3> p = initial;
    if (j == 0) {
      p[1] = lim.lower[1] + 0.15;
      p[2] = lim.upper[2] - 0.2;
    } else {
      p[0] = lim.upper[0] - 0.15;
    }
    return p;
  }

  PlcRig rig;
  core::JointLimits lim;
  std::array<double, 3> initial{};
};

struct Stroke {
  double time_s = NAN, mean_speed = NAN, peak_speed = 0.0;
  double p_min_pa = INFINITY, p_max_pa = 0.0;  // the joint's two chambers over the stroke
};

// From one stroke end to within 1 % of the other at full duty (as exp_stroke_times).
Stroke stroke(Bench& b, int j, bool up) {
  const auto ju = static_cast<std::size_t>(j);
  std::array<double, 3> lo = b.pose_for(j), hi = lo;
  lo[ju] = b.lim.lower[j];
  hi[ju] = b.lim.upper[j];
  b.rest(up ? hi : lo);
  const double l_end = b.rig.sim.truth().cylinder_length_m[ju];
  b.rest(up ? lo : hi);
  const double l_start = b.rig.sim.truth().cylinder_length_m[ju];
  const double tol = 0.01 * std::abs(l_end - l_start);
  const double range = b.lim.upper[j] - b.lim.lower[j];
  std::array<double, 3> d{0, 0, 0};
  d[ju] = up ? 1.0 : -1.0;
  Stroke s;
  std::vector<double> mid;
  int ms = 0;
  b.run(20'000, d, [&](const sim::Truth& t) {
    ++ms;
    const double w = std::abs(t.omega_rad_s[ju]);
    s.peak_speed = std::max(s.peak_speed, w);
    s.p_min_pa = std::min({s.p_min_pa, t.p_a_pa[ju], t.p_b_pa[ju]});
    s.p_max_pa = std::max({s.p_max_pa, t.p_a_pa[ju], t.p_b_pa[ju]});
    const double frac = (t.theta_rad[ju] - b.lim.lower[j]) / range;
    if (frac > 0.1 && frac < 0.9) mid.push_back(w);
    if (std::abs(t.cylinder_length_m[ju] - l_end) <= tol) {
      s.time_s = ms * 1e-3;
      return false;
    }
    return true;
  });
  s.mean_speed = mean(mid);
  return s;
}

// Slow duty ramp away from zero until the joint moves, a little further, then back until it stops:
// the duty at the start is the dead zone, start minus stop the hysteresis.
struct Ramp {
  double deadzone = NAN, hysteresis = NAN;
};
Ramp ramp(Bench& b, int j, double sign) {
  constexpr double kRate = 0.02;     // duty per second: slow against the spool's ~0.15 s
  constexpr double kMoving = 0.002;  // rad/s: far above the drift, far below useful speeds
  const auto ju = static_cast<std::size_t>(j);
  std::array<double, 3> pose = b.pose_for(j);
  pose[ju] = 0.5 * (b.lim.lower[j] + b.lim.upper[j]);
  b.rest(pose);
  Ramp r;
  double duty = 0.08, start = NAN;
  std::array<double, 3> d{0, 0, 0};
  bool down = false;
  int above = 0;
  b.run(1000, {0, 0, 0}, [](const sim::Truth&) { return true; });  // let the set-down bounce die out
  for (int k = 0; k < 60'000; ++k) {
    if (k % 10 == 0) {
      d[ju] = sign * duty;
      b.rig.command(d, true);
    }
    b.rig.sim.advance(kSubstepNs);
    const double w = sign * b.rig.sim.truth().omega_rad_s[ju];
    if (!down) {
      duty += kRate * 1e-3;
      above = w > kMoving ? above + 1 : 0;
      if (std::isnan(start) && above >= 30) start = duty - 0.03 * kRate;  // moving for 30 ms
      if (!std::isnan(start) && duty > start + 0.06) down = true;
    } else {
      duty -= kRate * 1e-3;
      if (w < kMoving) {
        r.deadzone = start;
        r.hysteresis = start - duty;
        break;
      }
    }
    if (duty > 0.6 || duty < 0.0) break;
  }
  return r;
}

// Spool dead time and first-order lag from a full-duty step (truth spool).
std::array<double, 2> spool_step(Bench& b, int j) {
  const auto ju = static_cast<std::size_t>(j);
  std::array<double, 3> pose = b.pose_for(j);
  pose[ju] = 0.5 * (b.lim.lower[j] + b.lim.upper[j]);
  b.rest(pose);
  std::array<double, 3> d{0, 0, 0};
  d[ju] = 1.0;
  int ms = 0;
  double t0 = NAN, t63 = NAN;
  b.run(1000, d, [&](const sim::Truth& t) {
    ++ms;
    const double s = std::abs(t.spool[ju]);
    if (std::isnan(t0) && s > 1e-3) t0 = ms * 1e-3;
    if (std::isnan(t63) && s > 1.0 - std::exp(-1.0)) t63 = ms * 1e-3;
    return std::isnan(t63);
  });
  return {t0, t63 - t0};
}

// What a joint does after its duty is cut at full speed mid-stroke (or its frames stop: watchdog).
struct Stop {
  double coast_deg = NAN, amplitude_deg = NAN, frequency_hz = NAN, settle_s = NAN, damping = NAN,
         ringout_s = NAN, fall_back_deg = NAN;
  double speed_before = NAN, rebound_speed = NAN;
  double p_min_pa = INFINITY, p_max_pa = 0.0;  // the joint's two chambers over the drive and the stop
};
Stop joint_stop(Bench& b, int j, double duty, bool watchdog) {
  const auto ju = static_cast<std::size_t>(j);
  const bool up = duty > 0;
  // The boom with the arm stretched out as it starts (the initial pose): the largest inertia the
  // boom carries in normal work, the lowest and least damped boom mode; it is driven for a fixed
  // time from 0.2 rad off its stop (to about mid-stroke). The stick and the bucket (boom raised)
  // start 0.1 rad off a stop and are cut as they cross the middle of their range.
  std::array<double, 3> pose = j == 0 ? b.initial : b.pose_for(j);
  const double off = j == 0 ? 0.2 : 0.1;
  pose[ju] = up ? b.lim.lower[j] + off : b.lim.upper[j] - off;
  b.rest(pose);
  Stop s;
  auto watch = [&](const sim::Truth& t) {
    s.p_min_pa = std::min({s.p_min_pa, t.p_a_pa[ju], t.p_b_pa[ju]});
    s.p_max_pa = std::max({s.p_max_pa, t.p_a_pa[ju], t.p_b_pa[ju]});
  };
  const double mid = 0.5 * (b.lim.lower[j] + b.lim.upper[j]);
  std::array<double, 3> d{0, 0, 0};
  d[ju] = duty;
  if (j == 0) {
    const int drive_ms =
        static_cast<int>(std::min(1500.0, 0.45 * (b.lim.upper[0] - b.lim.lower[0]) / 0.7 * 1e3));
    b.run(drive_ms, d, [&](const sim::Truth& t) { return watch(t), true; });
  } else {
    b.run(4000, d,
          [&](const sim::Truth& t) { return watch(t), up ? t.theta_rad[ju] < mid : t.theta_rad[ju] > mid; });
  }
  const sim::Truth at_cut = b.rig.sim.truth();
  const double th0 = at_cut.theta_rad[ju];
  s.speed_before = std::abs(at_cut.omega_rad_s[ju]);
  std::vector<double> th, w;
  b.run(
      4000, {0, 0, 0},
      [&](const sim::Truth& t) {
        watch(t);
        th.push_back(t.theta_rad[ju]);
        w.push_back(t.omega_rad_s[ju]);
        return true;
      },
      !watchdog);
  const double sgn = up ? 1.0 : -1.0;
  double final = 0.0;
  for (std::size_t i = th.size() - 500; i < th.size(); ++i) final += th[i] / 500.0;
  // Extremes: where the rate changes sign, ignoring wiggles smaller than 0.005 deg.
  std::vector<std::size_t> ext;
  for (std::size_t i = 1; i < w.size(); ++i) {
    if ((w[i - 1] > 0) != (w[i] > 0)) {
      if (!ext.empty() && std::abs(th[i] - th[ext.back()]) < 0.005 * kDeg) continue;
      ext.push_back(i);
    }
  }
  if (ext.empty()) {  // came to rest without turning back
    s.coast_deg = sgn * (final - th0) / kDeg;
    s.fall_back_deg = 0.0;
    s.rebound_speed = 0.0;
  } else {
    s.coast_deg = sgn * (th[ext[0]] - th0) / kDeg;
    // How far the joint comes back from the end of its coast to where it rests.
    s.fall_back_deg = sgn * (th[ext[0]] - final) / kDeg;
    double rb = 0.0;
    for (std::size_t i = ext[0]; i < w.size(); ++i) rb = std::max(rb, -sgn * w[i]);
    s.rebound_speed = rb;
  }
  s.amplitude_deg = ext.size() >= 2 ? 0.5 * std::abs(th[ext[0]] - th[ext[1]]) / kDeg : 0.0;
  if (ext.size() >= 3)
    s.frequency_hz = 1.0 / ((static_cast<double>(ext[2]) - static_cast<double>(ext[0])) * 1e-3);
  // zeta from a bounce that is there: below 0.05 deg the 'peaks' are the creep of friction and
  // leakage, and their ratio says nothing about a damping ratio.
  if (ext.size() >= 3 && s.amplitude_deg >= 0.05) {
    const double x1 = std::abs(th[ext[0]] - final), x3 = std::abs(th[ext[2]] - final);
    if (x3 > 0 && x1 > x3) {
      const double dlt = std::log(x1 / x3);
      s.damping = dlt / std::sqrt(4.0 * std::numbers::pi * std::numbers::pi + dlt * dlt);
    }
  }
  s.settle_s = 0.0;
  s.ringout_s = 0.0;
  for (std::size_t i = 0; i < th.size(); ++i) {
    if (std::abs(th[i] - final) > 0.2 * kDeg) s.settle_s = (static_cast<double>(i) + 1.0) * 1e-3;
    if (std::abs(th[i] - final) > 0.02 * kDeg) s.ringout_s = (static_cast<double>(i) + 1.0) * 1e-3;
  }
  if (watchdog && !b.rig.enable()) throw std::runtime_error("plant_realism: the PLC did not re-enable");
  return s;
}

// The bucket pressed against its curl stop at full duty for 1 s, the spool centred for 3 s, then a
// full dump: the bore pressure pressed and 3 s later (what leakage drains of the trapped oil) and
// the dump's peak speed in its first 0.8 s.
struct Trapped {
  double pressed_pa = NAN, after_3s_pa = NAN, dump_peak_rad_s = NAN;
  double rested_dump_peak_rad_s = NAN;  // the same dump from the same curl, pressures at rest
};
Trapped trapped_curl(Bench& b) {
  std::array<double, 3> pose = b.pose_for(2);
  pose[2] = b.lim.upper[2] - 0.3;
  b.rest(pose);
  Trapped r;
  b.run(2500, {0, 0, 1.0}, [&](const sim::Truth& t) { return r.pressed_pa = t.p_a_pa[2], true; });
  b.run(3000, {0, 0, 0}, [&](const sim::Truth& t) { return r.after_3s_pa = t.p_a_pa[2], true; });
  double peak = 0.0;
  b.run(800, {0, 0, -1.0},
        [&](const sim::Truth& t) { return peak = std::max(peak, std::abs(t.omega_rad_s[2])), true; });
  r.dump_peak_rad_s = peak;
  // The reference: the bucket set down at its curl stop (holding pressures, nothing trapped) and
  // dumped the same way.
  pose[2] = b.lim.upper[2];
  b.rest(pose);
  peak = 0.0;
  b.run(800, {0, 0, -1.0},
        [&](const sim::Truth& t) { return peak = std::max(peak, std::abs(t.omega_rad_s[2])), true; });
  r.rested_dump_peak_rad_s = peak;
  return r;
}

/// The ranges the stops' and the pressures' rows are judged by (the plant's own reliefs).
struct PressureRanges {
  PublishedRange any, chamber, port_band;
  double port_relief_mpa = 0.0;
};

PressureRanges pressure_ranges(const sim::PlantConfig& cfg) {
  const PublishedRange any{0.0, 1e9, "(reported)"};
  const PublishedRange chamber{pub::kMinChamberPressure.lo, pub::kMinChamberPressure.hi,
                               pub::kMinChamberPressure.source};
  const double port_relief_mpa = cfg.hydraulics.relief_pressure_pa * cfg.hydraulics.port_relief_ratio / 1e6;
  const PublishedRange port_band{0.0, port_relief_mpa * (1.0 + cfg.hydraulics.port_relief_override),
                                 "at most the port relief at its override"};
  return {any, chamber, port_band, port_relief_mpa};
}

// Strokes and speeds, full duty end to end; every chamber's extremes into p_min / p_max.
void stroke_rows(Bench& b, std::vector<Row>& rows, double& p_min, double& p_max) {
  const std::array<PublishedRange, 3> up_range{pub::kBoomUp, pub::kStickOut, pub::kBucketCurl};
  const std::array<PublishedRange, 3> down_range{pub::kBoomDown, pub::kStickIn, pub::kBucketDump};
  double boom_up_s = NAN, boom_down_s = NAN;
  for (int j = 0; j < 3; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    for (bool up : {true, false}) {
      const Stroke s = stroke(b, j, up);
      p_min = std::min(p_min, s.p_min_pa);
      p_max = std::max(p_max, s.p_max_pa);
      const std::string key = std::string(kJointName[ju]) + "_" + (up ? kUpName[ju] : kDownName[ju]);
      rows.push_back({key + "_stroke_time", "s", s.time_s, up ? up_range[ju] : down_range[ju], 2});
      if (j == 0) (up ? boom_up_s : boom_down_s) = s.time_s;
      if (j == 0)
        rows.push_back(
            {key + "_mean_speed", "rad_s", s.mean_speed, up ? pub::kBoomUpSpeed : pub::kBoomDownSpeed, 2});
      if (j == 1) rows.push_back({key + "_mean_speed", "rad_s", s.mean_speed, pub::kStickSpeed, 2});
      if (j == 2) rows.push_back({key + "_peak_speed", "rad_s", s.peak_speed, pub::kBucketPeakSpeed, 2});
    }
  }
  rows.push_back({"boom_up_down_stroke_time_ratio", "", boom_up_s / boom_down_s, pub::kBoomUpDownRatio, 2});
}

// Valves: dead zones, hysteresis, dead time, lag.
void valve_rows(Bench& b, std::vector<Row>& rows) {
  for (int j = 0; j < 3; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    for (double sign : {1.0, -1.0}) {
      const Ramp rp = ramp(b, j, sign);
      const std::string key = std::string(kJointName[ju]) + (sign > 0 ? "_pos" : "_neg");
      rows.push_back({key + "_deadzone", "fraction", rp.deadzone, pub::kDeadzone, 3});
      rows.push_back({key + "_hysteresis", "fraction", rp.hysteresis, pub::kHysteresis, 3});
    }
    const auto st = spool_step(b, j);
    rows.push_back({std::string(kJointName[ju]) + "_dead_time", "s", st[0], pub::kDeadTime, 3});
    rows.push_back({std::string(kJointName[ju]) + "_spool_lag", "s", st[1], pub::kSpoolLag, 3});
  }
}

// Stops: every joint at full duty in both directions, cut mid-stroke (the boom's figures keep
// their earlier names; the stick's and the bucket's, the fall-back and the chamber pressures
// follow the same pattern).
// The trapped curl and the watchdog's stop follow.
void stop_rows(Bench& b, const sim::PlantConfig& cfg, const PressureRanges& pr, std::vector<Row>& rows,
               double& p_min, double& p_max) {
  const PublishedRange& any = pr.any;
  const PublishedRange& chamber = pr.chamber;
  const PublishedRange& port_band = pr.port_band;
  const double port_relief_mpa = pr.port_relief_mpa;
  double zeta_min = INFINITY, settle_max = 0.0;
  for (int j = 0; j < 3; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    double joint_zeta = INFINITY, joint_settle = 0.0;
    for (double duty : {1.0, -1.0}) {
      const Stop s = joint_stop(b, j, duty, false);
      const std::string key =
          std::string(kJointName[ju]) + "_" + (duty > 0 ? kUpName[ju] : kDownName[ju]) + "_stop";
      rows.push_back({key + "_residual_amplitude", "deg", s.amplitude_deg, pub::kResidualAmplitude, 2});
      rows.push_back({key + "_residual_frequency", "hz", s.frequency_hz, any, 2});
      rows.push_back({key + "_damping_ratio", "", s.damping, pub::kStopDamping, 2});
      rows.push_back({key + "_settle_time", "s", s.settle_s, pub::kSettleTime, 2});
      rows.push_back({key + "_ringout_time", "s", s.ringout_s, any, 2});
      rows.push_back({key + "_coast", "deg", s.coast_deg, pub::kStopCoast, 2});
      // What the spool's closing alone lets through: a dead time then a first-order lag pass
      // speed x (dead time + lag) of travel after the cut, before any pressure decelerates.
      const sim::ValveConfig& vj = cfg.valves[ju];
      rows.push_back({key + "_coast_valve_closing", "deg",
                      s.speed_before * (vj.dead_time_s + vj.spool_tau_s) / kDeg, any, 2});
      rows.push_back({key + "_fall_back", "deg", s.fall_back_deg, pub::kStopFallBack, 2});
      rows.push_back({key + "_speed_before", "rad_s", s.speed_before, any, 2});
      rows.push_back({key + "_min_chamber_pressure", "mpa", s.p_min_pa / 1e6, chamber, 3});
      rows.push_back({key + "_max_chamber_pressure", "mpa", s.p_max_pa / 1e6, port_band, 1});
      p_min = std::min(p_min, s.p_min_pa);
      p_max = std::max(p_max, s.p_max_pa);
      // An undamped-looking stop (no third extreme) has no zeta; it does not lower the minimum.
      if (std::isfinite(s.damping)) joint_zeta = std::min(joint_zeta, s.damping);
      joint_settle = std::max(joint_settle, s.settle_s);
    }
    rows.push_back({std::string(kJointName[ju]) + "_stop_zeta", "",
                    std::isfinite(joint_zeta) ? joint_zeta : NAN, pub::kStopDamping, 2});
    rows.push_back({std::string(kJointName[ju]) + "_stop_settle", "s", joint_settle, pub::kSettleTime, 2});
    zeta_min = std::min(zeta_min, joint_zeta);
    settle_max = std::max(settle_max, joint_settle);
  }
  {
    const Trapped tr = trapped_curl(b);
    // Pressed against its stop the bore sits between the main relief (less the compensator's
    // margin it cannot quite reach) and the port relief.
    const double relief_mpa = cfg.hydraulics.relief_pressure_pa / 1e6;
    rows.push_back({"bucket_curl_pressed_bore_pressure", "mpa", tr.pressed_pa / 1e6,
                    PublishedRange{0.9 * relief_mpa, port_relief_mpa, "main relief .. port relief"}, 1});
    rows.push_back({"bucket_curl_trapped_bore_pressure_after_3s", "mpa", tr.after_3s_pa / 1e6,
                    PublishedRange{0.5 * tr.pressed_pa / 1e6, tr.pressed_pa / 1e6,
                                   "leakage drains trapped oil over tens of s to minutes (docs/PLANT.md)"},
                    1});
    rows.push_back(
        {"bucket_dump_after_pressed_curl_peak_speed", "rad_s", tr.dump_peak_rad_s, pub::kBucketPeakSpeed, 2});
    rows.push_back({"bucket_dump_after_pressed_curl_rested_peak_speed", "rad_s", tr.rested_dump_peak_rad_s,
                    pub::kBucketPeakSpeed, 2});
    rows.push_back(
        {"bucket_dump_after_pressed_curl_vs_rested", "fraction",
         tr.dump_peak_rad_s / tr.rested_dump_peak_rad_s,
         PublishedRange{0.0, 1.15, "the trapped bore vents before the supply drives the dump: no lurch"}, 2});
  }
  rows.push_back({"stop_zeta_min", "", std::isfinite(zeta_min) ? zeta_min : NAN, pub::kStopDamping, 2});
  rows.push_back({"stop_settle_max", "s", settle_max, pub::kSettleTime, 2});
  {
    const Stop s = joint_stop(b, 0, 0.8, true);
    rows.push_back({"boom_watchdog_stop_coast", "deg", s.coast_deg, any, 2});
    rows.push_back({"boom_watchdog_stop_speed_before", "rad_s", s.speed_before, any, 3});
    rows.push_back({"boom_watchdog_stop_rebound_speed", "rad_s", s.rebound_speed, any, 3});
    rows.push_back({"boom_watchdog_stop_rebound", "fraction", s.rebound_speed / s.speed_before,
                    PublishedRange{0.0, 0.5, "a short bounce: rebound well below the speed before"}, 2});
    rows.push_back({"boom_watchdog_stop_settle_time", "s", s.settle_s, pub::kSettleTime, 2});
    rows.push_back({"boom_watchdog_stop_ringout_time", "s", s.ringout_s, any, 2});
  }
}

// Drift at zero duty, from the initial pose (arm out, loaded by its own weight).
void drift_rows(Bench& b, std::vector<Row>& rows) {
  {
    b.rest(b.initial);
    std::array<double, 3> th5{}, th_end{};
    int ms = 0;
    b.run(35'000, {0, 0, 0}, [&](const sim::Truth& t) {
      if (++ms == 5000) th5 = t.theta_rad;
      th_end = t.theta_rad;
      return true;
    });
    for (std::size_t j = 0; j < 3; ++j)
      rows.push_back({std::string(kJointName[j]) + "_drift", "deg_min",
                      std::abs(th_end[j] - th5[j]) / kDeg * 2.0, pub::kDrift, 3});
  }
}

// Every row judged against its range: a metric (and the range as paper values) and a table row.
Table judge_rows(Result& r, const std::vector<Row>& rows) {
  Table t;
  t.header = {"figure", "ours", "published range", "source", "verdict"};
  int within = 0, judged = 0;
  for (const Row& row : rows) {
    const std::string unit = row.unit.empty() ? "" : "_" + row.unit;
    r.metric(row.figure + unit, row.value);
    const bool reported_only = row.range.hi >= 1e9;
    std::string verdict = "reported";
    if (!reported_only) {
      r.paper_value(row.figure + "_published_min" + unit, row.range.lo);
      r.paper_value(row.figure + "_published_max" + unit, row.range.hi);
      verdict = !std::isfinite(row.value)       ? "not measured"
                : row.range.contains(row.value) ? "within"
                                                : "outside";
      ++judged;
      within += verdict == "within" ? 1 : 0;
    }
    const std::string shown_unit = row.unit == "rad_s"                          ? " rad/s"
                                   : row.unit == "deg_min"                      ? " deg/min"
                                   : row.unit == "fraction" || row.unit.empty() ? ""
                                   : row.unit == "hz"                           ? " Hz"
                                   : row.unit == "mpa"                          ? " MPa"
                                                                                : " " + row.unit;
    t.rows.push_back(
        {row.figure, fmt(row.value, row.digits) + shown_unit,
         reported_only ? "" : fmt(row.range.lo, row.digits) + " - " + fmt(row.range.hi, row.digits),
         row.range.source, verdict});
  }
  r.metric("figures_within_published_range_fraction", static_cast<double>(within) / judged);
  return t;
}

}  // namespace

Result run_plant_realism(const Options& o) {
  Result r;
  r.title = "Plant realism: the simulated machine against published figures";
  // The PLC frames go at the machine file's command period; a plant with no machine file yet (a
  // family member before commissioning) is driven at the PLC's standard 10 ms.
  const std::int64_t period_ns = o.machine_file.empty() ? 10'000'000 : machine_period_ns(o.machine_file);
  Bench b(without_soil(load_plant_source(o.plant_file)), o.seed, period_ns);
  const sim::PlantConfig& cfg = b.rig.sim.plant().config();
  std::vector<Row> rows;

  double p_min = INFINITY, p_max = 0.0;  // every chamber over every stroke and stop
  const PressureRanges pr = pressure_ranges(cfg);
  const PublishedRange& chamber = pr.chamber;
  const PublishedRange& port_band = pr.port_band;
  stroke_rows(b, rows, p_min, p_max);
  valve_rows(b, rows);
  stop_rows(b, cfg, pr, rows, p_min, p_max);
  drift_rows(b, rows);
  rows.push_back({"min_chamber_pressure", "mpa", p_min / 1e6, chamber, 3});
  rows.push_back({"max_chamber_pressure", "mpa", p_max / 1e6, port_band, 1});

  r.tables.push_back(judge_rows(r, rows));
  r.summary =
      "The plant (" + cfg.name +
      ") driven open-loop by the bench's PLC frames, soil forces off, read through its truth. Strokes: full "
      "duty from one end stop to within 1 % of the other. Dead zone: the duty at which the joint starts to "
      "move (> 0.002 rad/s) on a 2 %/s ramp from rest; hysteresis: that duty minus the one at which it "
      "stops again on the way back. Dead time and lag: the spool's response to a full-duty step. Stops: "
      "each joint at full duty in each direction, cut mid-stroke (duty 0, frames continue; the boom also "
      "with no frames at all, the PLC's watchdog cutting after its timeout); coast is the travel after the "
      "cut to the first turn, fall-back how far the joint then comes back to where it rests, amplitude half "
      "the first peak-to-peak bounce, zeta from the decrement of the first two peaks, settle time the last "
      "moment the joint is more than 0.2 deg from where it ends (ring-out time: 0.02 deg); chamber "
      "pressures are the joint's lowest and highest over the drive and the stop (and over every stroke). "
      "Drift: 30 s at zero duty from "
      "the initial pose. "
      "Ranges: docs/PLANT.md (sources beside each row).";
  r.notes.push_back(
      "The dead-zone and hysteresis figures include what a ramp test on a machine includes: the spool's "
      "lag (2 %/s x ~0.1 s = 0.2 % of duty) and the flow needed to reach 0.002 rad/s; the plant's "
      "configured values are in the plant file.");
  return r;
}

}  // namespace exc::bench
