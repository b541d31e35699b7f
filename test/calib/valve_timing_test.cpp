// The valve-timing fit on synthetic responses with known timing: an independent simulation of the
// valve chain (pilot play, dead zone in pilot duty, dead time, first-order spool, power-law
// metering, omega_m of the joint model) at 0.1 ms, sampled at 100 Hz with inclinometer noise,
// written as the inclinometer angles collect-timing records. The fit must recover the timing within
// tolerance, and refuse data it cannot use with a reason that names the joint and direction.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <random>
#include <string>

#include "exc/calib/valve_timing.hpp"
#include "exc/core/arm_model.hpp"

namespace exc::calib {
namespace {

struct Truth {
  double dead_time_s, lag_s, hysteresis, deadzone, gain, exponent;
};

// Appends one run on the boom (its duty profile as the daemon's sweep task commands it, then
// after_s neutral) to `d`, simulating the chain from rest.
void append_run(TimingData& d, const core::MachineConfig& m, const Truth& tr, int run, double first,
                double step, double step_s, int steps, double& theta, std::mt19937& rng) {
  const double sign = first > 0 ? 1.0 : -1.0;
  const double total = (2.0 * steps + 1.0) * step_s;
  const double lead = 0.2, after = 0.5;
  constexpr double h = 1e-4;
  std::normal_distribution<double> noise(0.0, 2e-4);  // inclinometer noise [rad]
  double pilot = 0.0, spool = 0.0;
  std::deque<double> delay(static_cast<std::size_t>(std::lround(tr.dead_time_s / h)) + 1, 0.0);
  const double t0 = d.samples.empty() ? 0.0 : d.samples.back().t_s + 1.0;
  double next_sample = 0.0;
  for (double t = 0.0; t < lead + total + after; t += h) {
    const double tr_s = t - lead + 1e-7;  // the duty changes at a sample (the daemon's cycle)
    double duty = 0.0;
    if (tr_s >= 0.0 && tr_s < total) {
      const double k = std::floor(tr_s / step_s);
      duty = sign * (std::abs(first) + std::min(k, 2.0 * steps - k) * step);
    }
    if (t + 1e-9 >= next_sample) {
      TimingSample s;
      s.t_s = t0 + t;
      core::JointVector th(theta + noise(rng), -1.6, 1.9);
      const core::SensorAngles phi = core::sensors_from_joint_angles(m.arm, th, 0.0);
      for (int i = 0; i < 4; ++i) s.phi[static_cast<std::size_t>(i)] = phi[i];
      s.duty = {duty, 0.0, 0.0};
      s.run = tr_s >= -0.05 ? run : 0;
      d.samples.push_back(s);
      next_sample += 0.01;
    }
    const double half = 0.5 * tr.hysteresis;
    const double in = duty * sign;
    if (in > pilot + half) pilot = in - half;
    if (in < pilot - half) pilot = in + half;
    const double target = pilot > tr.deadzone ? (pilot - tr.deadzone) / (1.0 - tr.deadzone) : 0.0;
    delay.push_back(target);
    const double delayed = delay.front();
    delay.pop_front();
    spool += (delayed - spool) * h / tr.lag_s;
    const double wm = std::abs(m.joint_model[0].omega_m(theta, sign));
    theta += h * sign * tr.gain * wm * std::pow(std::max(spool, 0.0), tr.exponent);
  }
}

TimingData synthetic(const core::MachineConfig& m, const Truth& tr, bool with_stairs, double stair_top) {
  TimingData d;
  d.label = "synthetic";
  std::mt19937 rng(7);
  double theta = 0.3;
  int run = 0;
  for (const double p : {0.5, 0.8})
    for (const double s : {1.0, -1.0}) append_run(d, m, tr, ++run, s * p, 0.0, 0.7, 0, theta, rng);
  if (with_stairs)
    for (int posture = 0; posture < 2; ++posture)
      for (const double s : {1.0, -1.0})
        append_run(d, m, tr, ++run, s * (stair_top - 0.19), 0.01, 0.25, 19, theta, rng);
  return d;
}

TEST(ValveTimingFit, RecoversKnownTimingFromSyntheticResponses) {
  const core::MachineConfig m;  // the nominal ze205e: its joint model's omega_m
  for (const Truth tr : {Truth{0.05, 0.08, 0.04, 0.18, 1.3, 1.3}, Truth{0.09, 0.14, 0.08, 0.26, 1.1, 1.1}}) {
    const TimingData d = synthetic(m, tr, true, tr.deadzone + 0.08);
    const ValveTimingFit f = fit_valve_timing(d, m);
    for (int dir = 0; dir < 2; ++dir) {
      const DirectionTimingFit& x = f.joints[0][static_cast<std::size_t>(dir)];
      ASSERT_TRUE(x.fitted);
      std::printf("dir %d: dead %.4f lag %.4f h %.4f dz %.4f span %.4f gain %.3f n %.3f rms %.5f\n", dir,
                  x.timing.dead_time_s, x.timing.lag_s, x.timing.hysteresis, x.timing.deadzone,
                  x.timing.deadzone_span, x.gain, x.exponent, x.rms_rad_s);
      EXPECT_NEAR(x.timing.dead_time_s, tr.dead_time_s, 0.01);
      EXPECT_NEAR(x.timing.lag_s, tr.lag_s, 0.015);
      EXPECT_NEAR(x.timing.hysteresis, tr.hysteresis, 0.01);
      EXPECT_NEAR(x.timing.deadzone, tr.deadzone, 0.01);
      EXPECT_LT(x.timing.deadzone_span, 0.01);
    }
    EXPECT_FALSE(f.joints[1][0].fitted);
    EXPECT_GT(f.seconds_of_motion[0], 0.0);
  }
}

TEST(ValveTimingFit, RefusesDataWithoutStaircaseNamingTheDirection) {
  const core::MachineConfig m;
  const Truth tr{0.05, 0.08, 0.04, 0.18, 1.3, 1.3};
  try {
    (void)fit_valve_timing(synthetic(m, tr, false, 0.0), m);
    FAIL() << "fitted without a staircase";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("boom positive: no staircase"), std::string::npos) << e.what();
  }
}

TEST(ValveTimingFit, RefusesAStaircaseThatNeverLeavesTheDeadZone) {
  const core::MachineConfig m;
  const Truth tr{0.05, 0.08, 0.04, 0.30, 1.3, 1.3};
  try {
    (void)fit_valve_timing(synthetic(m, tr, true, 0.25), m);
    FAIL() << "fitted a staircase that never moved the joint";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no motion in the staircase"), std::string::npos) << e.what();
  }
}

TEST(ValveTimingFit, RefusesDataWithNoExcitation) {
  const core::MachineConfig m;
  TimingData d;
  d.label = "empty";
  for (int i = 0; i < 50; ++i) {
    TimingSample s;
    s.t_s = 0.01 * i;
    d.samples.push_back(s);
  }
  EXPECT_THROW((void)fit_valve_timing(d, m), DataError);
}

TEST(ValveTimingData, CsvRoundTripAndResumeRuns) {
  const core::MachineConfig m;
  const TimingData d = synthetic(m, Truth{0.05, 0.08, 0.04, 0.18, 1.3, 1.3}, false, 0.0);
  const std::string csv = to_csv(d);
  const TimingData back = parse_timing_data(parse_csv(csv, "mem"));
  ASSERT_EQ(back.samples.size(), d.samples.size());
  EXPECT_EQ(timing_runs_in(back), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_THROW((void)parse_timing_data(parse_csv("format,exc-valve-timing,1\nt_s\n", "bad")), DataError);
}

}  // namespace
}  // namespace exc::calib
