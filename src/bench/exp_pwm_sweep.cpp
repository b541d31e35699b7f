// pwm_sweep: constant-PWM sweeps of the stick through its whole range, both directions — the data
// set Psi = (p, theta, omega) of the paper's Section III-B and its Fig. 3(a). Open-loop PLC frames;
// omega is the plant's true joint rate. The joint-model fit (Eq. 9-10) on such data is
// exc-fit-joints' job (calibration issue); here the sweep itself is measured: the omega(theta)
// shape at constant duty (the paper's g(theta)) and the duty -> speed curve (its v_n(p)).
#include <algorithm>
#include <array>
#include <cmath>

#include "bench.hpp"
#include "commission.hpp"

namespace exc::bench {

Result run_pwm_sweep(const Options& o) {
  Result r;
  r.title = "Constant-PWM sweeps of the stick (Fig. 3(a))";
  constexpr int kJoint = 1;  // stick
  const std::array<double, 6> duties{0.3, 0.4, 0.5, 0.6, 0.8, 1.0};
  constexpr double kRefDuty = 0.6;  // p_ref of the machine files' joint models

  PlcRig rig(plant_without_soil(o.plant_file), o.seed, machine_period_ns(o.machine_file));
  if (!rig.enable()) throw std::runtime_error("pwm_sweep: the PLC did not enable");
  const core::JointLimits lim = rig.sim.true_joint_limits();
  std::array<double, 3> pose = rig.sim.plant().config().initial_theta_rad;
  pose[0] = lim.upper[0] - 0.15;  // boom raised: the bucket stays clear of the soil
  const double lo = lim.lower[kJoint], hi = lim.upper[kJoint];
  const double mid_lo = lo + 0.1 * (hi - lo), mid_hi = hi - 0.1 * (hi - lo);

  Trace tr;
  tr.name = "pwm_sweep";
  tr.attributes = {{"joint", "stick"}, {"theta_unit", "rad"}, {"omega_unit", "rad/s"}};
  struct Row {
    double duty, mean, min, max, traverse_s;
    bool complete;
  };
  std::vector<Row> rows;
  for (int sgn : {+1, -1}) {
    for (double p : duties) {
      const double duty = sgn * p;
      std::array<double, 3> start = pose;
      start[kJoint] = sgn > 0 ? lo : hi;
      rig.sim.set_pose(start);
      for (int i = 0; i < 20; ++i) {
        rig.command({0, 0, 0}, true);
        rig.advance_period();
      }
      std::vector<double> mid;
      const std::int64_t t0 = rig.sim.now_ns();
      bool complete = false;
      double traverse = NAN;
      for (int i = 0; i < 1500; ++i) {  // at most 15 s
        rig.command({0, duty, 0}, true);
        rig.advance_period();
        const sim::Truth t = rig.sim.truth();
        const double th = t.theta_rad[kJoint], om = t.omega_rad_s[kJoint];
        if (i % 2 == 0) {
          tr.column("duty").push_back(duty);
          tr.column("theta_rad").push_back(th);
          tr.column("omega_rad_s").push_back(om);
        }
        if (th > mid_lo && th < mid_hi) mid.push_back(om);
        if ((sgn > 0 && th >= hi - 0.02) || (sgn < 0 && th <= lo + 0.02)) {
          complete = true;
          traverse = static_cast<double>(rig.sim.now_ns() - t0) * 1e-9;
          break;
        }
      }
      const double m = mean(mid);
      const auto [mn, mx] = mid.empty()
                                ? std::pair<double, double>{NAN, NAN}
                                : std::pair<double, double>{*std::min_element(mid.begin(), mid.end()),
                                                            *std::max_element(mid.begin(), mid.end())};
      rows.push_back({duty, m, mn, mx, traverse, complete});
      for (int i = 0; i < 5; ++i) {
        rig.command({0, 0, 0}, true);
        rig.advance_period();
      }
    }
  }

  Table t;
  t.header = {"duty",
              "mean omega mid-stroke [rad/s]",
              "min .. max [rad/s]",
              "omega spread",
              "v_n (|p|=0.6 -> 1)",
              "full range [s]"};
  double full_pos = NAN, full_neg = NAN;
  for (const Row& row : rows) {
    double ref = NAN;
    for (const Row& q : rows)
      if (std::abs(q.duty - std::copysign(kRefDuty, row.duty)) < 1e-9) ref = q.mean;
    const double vn = row.mean / ref;
    const double spread = (row.max - row.min) / std::abs(row.mean);
    const std::string key =
        std::string("stick_duty_") + (row.duty > 0 ? "pos_" : "neg_") + name_number(row.duty, 2);
    r.metric(key + "_omega_mean_rad_s", row.mean);
    r.metric(key + "_omega_spread_fraction", spread);
    r.metric(key + "_normalised_speed", vn);
    r.metric(key + "_full_range_time_s", row.traverse_s);
    if (row.duty == 1.0) full_pos = row.mean;
    if (row.duty == -1.0) full_neg = row.mean;
    t.rows.push_back({fmt(row.duty, 2), fmt(row.mean, 3), fmt(row.min, 3) + " .. " + fmt(row.max, 3),
                      fmt(100.0 * spread, 0) + " %", fmt(vn, 2),
                      row.complete ? fmt(row.traverse_s, 2) : "> 15 (slow)"});
  }
  r.tables.push_back(t);
  Table pub;
  pub.header = {"stick speed at full duty", "ours [rad/s]", "published 20 t class [rad/s]"};
  pub.rows.push_back({"out (duty +1)", fmt(full_pos, 2), "0.6 - 0.85"});
  pub.rows.push_back({"in (duty -1)", fmt(std::abs(full_neg), 2), "0.6 - 0.85"});
  r.tables.push_back(pub);
  r.paper_value("published_stick_speed_min_rad_s", 0.6);
  r.paper_value("published_stick_speed_max_rad_s", 0.85);
  r.traces.push_back(tr);
  r.plots.emplace_back(
      "pwm_sweep.png",
      "Stick joint rate vs angle at constant PWM, both directions (cf. the paper's Fig. 3(a))");
  r.summary =
      "The stick swept through its whole range at constant duty (" + fmt(duties.front(), 1) + " to " +
      fmt(duties.back(), 1) +
      ", both directions) by open-loop PLC frames, boom raised. This is the data set Psi = (p, theta, "
      "omega) of Section III-B. *omega spread* is (max - min) / |mean| of the rate in the middle 80 % of "
      "the range: how much the joint's structure function g(theta) varies (the cylinder's moment arm); "
      "*v_n* is the mean rate relative to that at |p| = 0.6, the normalised cylinder speed of Eq. (9) "
      "(Fig. 3(c)). The paper gives Fig. 3(a) as a plot only, without numbers; the published class "
      "speeds are beside.";
  return r;
}

}  // namespace exc::bench
