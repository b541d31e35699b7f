// exc-fit-joints' two-stage fit on synthetic constant-duty runs of a known Eq. (9) model, with
// transients, end stops and dead-zone runs the fit must clean by itself; and Eq. (10)'s inverse.
#include "exc/calib/joint_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace exc::calib {
namespace {

core::MachineConfig nominal() {
  return core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml");
}

// The "plant": omega = omega_m(theta) * v(p) with a curved v, dead zones 0.25 / 0.3.
double true_v(double ap, double dz) {
  return ap <= dz ? 0.0 : std::pow((ap - dz) / (0.6 - dz), 1.2);
}
double true_wm(double th, double sign) {
  return sign > 0 ? 0.5 + 0.15 * std::sin(th) : -(0.7 - 0.1 * th);
}

// noise: on the omega column [rad/s]; theta_noise: on theta [rad] (what the inclinometers give);
// omega_bias: the omega column is this factor times the truth (an estimate leaning on a wrong
// model); glitch: one sample of the -p_ref run reads 1 rad off and the next 5 are lost.
SweepData synthetic_sweeps(std::size_t joint, const core::JointLimits& lim, double noise, std::uint64_t seed,
                           double theta_noise = 0.0, double omega_bias = 1.0, bool glitch = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::normal_distribution<double> nt(0.0, theta_noise > 0 ? theta_noise : 1e-300);
  SweepData d;
  d.label = "sweeps.csv";
  double t = 0.0;
  const auto j = static_cast<Eigen::Index>(joint);
  auto run = [&](double p, double th0, double seconds, bool with_glitch = false) {
    double th = th0, w = 0.0;
    int i = 0;
    const double dz = p > 0 ? 0.25 : 0.3;
    for (double s = 0.0; s < seconds; s += 0.01) {
      const double target = (p > 0 ? 1 : -1) * 0 + true_wm(th, p) * true_v(std::abs(p), dz);
      w += (target - w) * 0.1;  // first-order lag: the transient after the change of duty
      // End stop: the joint stops dead at the limit and keeps the duty for a moment.
      if (th >= lim.upper[j] && w > 0) w = 0.0;
      if (th <= lim.lower[j] && w < 0) w = 0.0;
      th += w * 0.01;
      ++i;
      if (with_glitch && i > 150 && i <= 155) {  // lost samples after the glitch
        t += 0.01;
        continue;
      }
      SweepSample smp;
      smp.t_s = t;
      smp.theta_rad = {0.2, 1.6, 0.8};
      smp.theta_rad[joint] = th + (theta_noise > 0 ? nt(rng) : 0.0) + (with_glitch && i == 150 ? 1.0 : 0.0);
      smp.omega_rad_s[joint] = omega_bias * w + n(rng);
      smp.duty[joint] = p;
      d.samples.push_back(smp);
      d.lines.push_back(static_cast<int>(d.samples.size()) + 2);
      t += 0.01;
    }
    return th;
  };
  double th = run(0.6, lim.lower[j], 12.0);  // through the range and into the end stop
  (void)run(-0.6, th, 12.0, glitch);
  for (double p : {0.15, 0.22, 0.28, 0.32, 0.36, 0.4, 0.5, 0.7, 0.85, 1.0}) {
    (void)run(p, lim.lower[j] + 0.2, 2.0);
    (void)run(-p, lim.upper[j] - 0.2, 2.0);
  }
  return d;
}

TEST(JointFit, RecoversAKnownModelFromRunsWithTransientsEndStopsAndDeadZone) {
  const core::MachineConfig m = nominal();
  const SweepData d = synthetic_sweeps(1, m.limits.joints, 0.005, 4);
  const JointFitResult r = fit_joints(d, m);
  const JointFit& f = r.joints[1];
  ASSERT_TRUE(f.fitted) << format_joint_report(r);
  EXPECT_FALSE(r.joints[0].fitted);
  EXPECT_NEAR(f.model.positive.deadzone, 0.25, 0.03);
  EXPECT_NEAR(f.model.negative.deadzone, 0.30, 0.03);
  for (double th = f.model.theta_min_rad; th <= f.model.theta_max_rad; th += 0.2) {
    EXPECT_NEAR(f.model.positive.omega_m(th), true_wm(th, 1), 0.01) << th;
    EXPECT_NEAR(f.model.negative.omega_m(th), true_wm(th, -1), 0.01) << th;
    for (double p : {0.4, 0.7, 1.0}) {
      EXPECT_NEAR(f.model.velocity(th, p), true_wm(th, 1) * true_v(p, 0.25), 0.03) << th << " " << p;
    }
  }
  EXPECT_LT(f.pwm_error_p95, 0.02);
  EXPECT_GT(f.holdout_samples, 100);
  EXPECT_GT(f.seconds_of_motion, 10.0);
  EXPECT_NO_THROW(core::validate_machine_config(apply_joint_fit(m, r, "ab", "2026-12-15")));
  // Provenance: one block, assembled in one place, written by one function.
  const core::MachineConfig out = apply_joint_fit(m, r, "ab", "2026-12-15");
  EXPECT_EQ(out.provenance.source, "exc-fit-joints");
  EXPECT_EQ(out.provenance.input_digest, "sha256:ab");
  EXPECT_EQ(out.provenance.date, "2026-12-15");
  const JointModelProvenance p = joint_model_provenance(r, "ab", "2026-12-15");
  EXPECT_TRUE(p.joints[1].fitted);
  EXPECT_FALSE(p.joints[0].fitted);
  EXPECT_EQ(p.joints[1].pwm_error_p95, f.pwm_error_p95);
  EXPECT_EQ(p.joints[1].omega_degree[0], f.direction[0].omega_degree);
  EXPECT_EQ(p.joints[1].seconds_of_motion, f.seconds_of_motion);
  EXPECT_GE(p.joints[1].seconds_of_runs, p.joints[1].seconds_of_motion);
  EXPECT_EQ(to_json(p)["joints"]["stick"]["holdout_samples"], f.holdout_samples);
}

TEST(JointFit, TheVelocityComesFromNoisyThetaNotFromABiasedOmegaAndGlitchesEndARun) {
  const core::MachineConfig m = nominal();
  // 2 mrad of noise on theta (the plant's inclinometers: ~1 mrad), an omega column 30 % off, and a
  // sensor glitch with lost samples in the middle of the -p_ref run.
  const SweepData d = synthetic_sweeps(2, m.limits.joints, 0.02, 7, 0.002, 1.3, true);
  const JointFitResult r = fit_joints(d, m);
  const JointFit& f = r.joints[2];
  ASSERT_TRUE(f.fitted) << format_joint_report(r);
  for (double th = f.model.theta_min_rad; th <= f.model.theta_max_rad; th += 0.2) {
    EXPECT_NEAR(f.model.positive.omega_m(th), true_wm(th, 1), 0.015) << th;
    EXPECT_NEAR(f.model.negative.omega_m(th), true_wm(th, -1), 0.015) << th;
  }
  EXPECT_NEAR(f.model.positive.deadzone, 0.25, 0.03);
  EXPECT_NEAR(f.model.negative.deadzone, 0.30, 0.03);
  EXPECT_LT(f.pwm_error_p95, 0.01);
  // The same data with the omega column used as is: the 30 % bias goes straight into omega_m.
  JointFitOptions raw;
  raw.velocity_window_s = 0.0;
  const JointFitResult b =
      fit_joints(synthetic_sweeps(2, m.limits.joints, 0.02, 7, 0.002, 1.3, false), m, raw);
  EXPECT_GT(std::abs(b.joints[2].model.positive.omega_m(1.0) / true_wm(1.0, 1) - 1.0), 0.1);
  EXPECT_LT(std::abs(f.model.positive.omega_m(1.0) / true_wm(1.0, 1) - 1.0), 0.03);
}

TEST(JointFit, DataWithoutARunAtPRefIsRefused) {
  const core::MachineConfig m = nominal();
  SweepData d = synthetic_sweeps(0, m.limits.joints, 0.0, 1);
  JointFitOptions o;
  o.p_ref = 0.45;  // no run at 0.45
  try {
    (void)fit_joints(d, m, o);
    FAIL() << "accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("sweeps.csv:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no joint could be fitted"), std::string::npos) << e.what();
  }
}

TEST(Eq10Inverse, FeedforwardIsMonotoneAndDefinedEverywhereEvenForAWigglyVn) {
  core::JointModel m = core::nominal_joint_model(0.5, 0.7, 0.2, 0.6);
  // A v_n that rises, dips, and rises again (a degree-5 fit gone wrong): bisection alone would
  // give a duty that jumps back and forth as the demand grows.
  m.positive.v_n.degree = 3;
  // v(p) = 1 + 6 (p - 0.6) - 60 (p - 0.6)^2 + 120 (p - 0.6)^3 expanded
  const double a = 6.0, b = -60.0, c = 120.0, q = 0.6;
  m.positive.v_n.c = {1 - a * q + b * q * q - c * q * q * q, a - 2 * b * q + 3 * c * q * q, b - 3 * c * q, c};
  double prev = 0.0;
  for (double w = 0.0; w <= 1.5; w += 0.0005) {
    const double p = m.feedforward_duty(0.3, w);
    ASSERT_TRUE(std::isfinite(p));
    ASSERT_GE(p, prev - 1e-12) << "omega " << w;
    ASSERT_LE(p, 1.0);
    prev = p;
  }
  // Zero demand is zero duty; the smallest demand opens the valve where v_n first leaves zero
  // (this v_n is negative, i.e. clamped to no motion, up to |p| = 0.516).
  EXPECT_EQ(m.feedforward_duty(0.3, 0.0), 0.0);
  EXPECT_NEAR(m.feedforward_duty(0.3, 1e-9), 0.5159, 1e-3);
  EXPECT_EQ(m.feedforward_duty(0.3, 100.0), 1.0);
  // Negative side: the mirror image, and theta far outside the fit's range is clamped, not NaN.
  EXPECT_LT(m.feedforward_duty(0.3, -0.3), 0.0);
  EXPECT_TRUE(std::isfinite(m.feedforward_duty(40.0, 0.3)));
}

}  // namespace
}  // namespace exc::calib
