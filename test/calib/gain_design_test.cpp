// The gain rule (exc/calib/gain_design.hpp): model in -> gains out by SIMC's formulas, monotone in
// dead time and lag where the rule says so, every modelled loop at least at the rule's margins,
// degenerate models refused with the field named, and the provenance of a derivation (overrides
// kept and named) through a save and a load.
#include "exc/calib/gain_design.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace exc::calib {
namespace {

constexpr double kPi = std::numbers::pi;

core::MachineConfig base() {
  core::MachineConfig m;
  return m;
}

PlantModel plant(double dead, double lag) {
  PlantModel p;
  for (JointPlant& j : p.joint) {
    j.dead_time_s = dead;
    j.lag_s = lag;
  }
  return p;
}

std::string refusal(const PlantModel& p) {
  try {
    (void)derive_gains(p, base());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(GainDesign, LoopMarginsMatchTheClosedFormOfAnIntegratorWithDelay) {
  // L = kp e^{-theta s} / s: crossover kp, phase margin 90 deg - kp theta, gain margin
  // (pi / 2) / (kp theta) at w = pi / (2 theta).
  core::PidGains c;
  c.kp = 3.0;
  c.ki = 0.0;
  const double theta = 0.1;
  const LoopMargins m = loop_margins(c, 1.0, theta, 0.0, true);
  EXPECT_NEAR(m.crossover_rad_s, 3.0, 1e-6);
  EXPECT_NEAR(m.phase_margin_deg, 90.0 - 3.0 * theta * 180.0 / kPi, 1e-4);
  EXPECT_NEAR(m.gain_margin, (kPi / 2.0) / (3.0 * theta), 1e-4);
}

TEST(GainDesign, VelocityAndPositionGainsAreSimcOnTheModel) {
  const PlantModel p = plant(0.04, 0.09);
  // SIMC's formulas as they are: the velocity loops at SIMC's own tau_c (not lowered to the
  // margins, TheVelocityLoopIsTheTightestTheMarginsAllow) and the lock as a set-point loop (not the
  // regulator's margin, TheBucketLockIsTheTightestRegulatorTheMarginsAllow), the dig/grade loop
  // at the set-point loops' 60 deg.
  GainRule simc;
  simc.velocity_tightest = false;
  simc.regulator_min_phase_margin_deg = simc.min_phase_margin_deg;
  simc.task_min_phase_margin_deg = simc.min_phase_margin_deg;
  const DerivedGains d = derive_gains(p, base(), simc);
  const double theta = 0.04 + p.command_period_s + p.sensor_delay_s + 0.5 * p.sensor_period_s;
  for (std::size_t j = 0; j < 3; ++j) {
    SCOPED_TRACE(j);
    EXPECT_NEAR(d.velocity_theta_s[j], theta, 1e-12);
    // FF-PID: k = 1, tau_c = theta: kc = tau / (2 theta), ti = tau + theta / 3.
    EXPECT_NEAR(d.gains.velocity[j].kp, 0.09 / (2 * theta), 1e-12);
    EXPECT_NEAR(d.gains.velocity[j].ki, d.gains.velocity[j].kp / (0.09 + theta / 3), 1e-9);
    EXPECT_EQ(d.gains.velocity[j].kd, 0.0);
    // PID alone: the plant's gain is v_n's slope.
    EXPECT_NEAR(d.gains.velocity_pid[j].kp, d.gains.velocity[j].kp / p.joint[j].vn_slope_per_duty, 1e-12);
    // The closed velocity loop as the outer loops see it: T_v = theta + (lead target or lag).
    const double tau_eff = p.lead_enabled[j] ? d.gains.velocity_lead[j].target_s : 0.09;
    EXPECT_NEAR(d.velocity_delay_s[j], theta + tau_eff, 1e-12);
  }
  // Tip-path loops: the slowest joint's T (the boom's, no lead), tau_c = T, P alone; the
  // dig/grade loop with SIMC's integral ti = 4 (tau_c + T).
  const double tmax = theta + 0.09;
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_NEAR(d.gains.trajectory[j].kp, 1.0 / (2.0 * tmax), 1e-12);
    EXPECT_EQ(d.gains.trajectory[j].ki, 0.0);
    EXPECT_EQ(d.gains.cartesian[j].kp, d.gains.trajectory[j].kp);
    EXPECT_EQ(d.gains.cartesian[j].ki, 0.0);
    // SIMC PI, tau_c raised from T until the margin holds: kp = 1 / (tau_c + T), ti = 4 / kp.
    EXPECT_LT(d.task_pi[j].kp, 1.0 / (2.0 * tmax));
    EXPECT_NEAR(d.task_pi[j].ki, d.task_pi[j].kp * d.task_pi[j].kp / 4.0, 1e-12);
    const LoopMargins tm =
        loop_margins(core::PidGains{d.task_pi[j].kp, d.task_pi[j].ki, 0.0}, 1.0, theta, 0.09, true);
    EXPECT_GE(tm.phase_margin_deg, simc.task_min_phase_margin_deg - 1e-9);
    EXPECT_LT(tm.phase_margin_deg,
              simc.task_min_phase_margin_deg + 3.0);  // the smallest tau_c that does
  }
  // The bucket lock: the bucket joint's own T, SIMC's tight tau_c = T or tighter while it keeps
  // 60 deg.
  EXPECT_GE(d.gains.bucket_lock.kp, 1.0 / (2.0 * d.velocity_delay_s[2]) - 1e-12);
  EXPECT_GE(d.bucket_lock.phase_margin_deg, 60.0);
  EXPECT_EQ(d.gains.bucket_lock.ki, 0.0);
  // With SIMC's integral for input disturbances: ti = 4 (tau_c + T) = 8 T.
  GainRule pi = simc;
  pi.position_integral = true;
  const DerivedGains with_integral = derive_gains(p, base(), pi);
  EXPECT_NEAR(with_integral.gains.trajectory[0].ki,
              with_integral.gains.trajectory[0].kp * with_integral.gains.trajectory[0].kp / 4.0, 1e-12);
  EXPECT_LT(with_integral.gains.trajectory[0].kp, d.gains.trajectory[0].kp);  // tau_c raised for the margin
  // Clamps are the file's, not the rule's.
  EXPECT_EQ(d.gains.trajectory[0].output_max, base().gains.trajectory[0].output_max);
}

TEST(GainDesign, MoreDeadTimeLowersTheVelocityLoopAndMoreDeadTimeOrLagThePositionLoop) {
  const DerivedGains ref = derive_gains(plant(0.03, 0.08), base());
  const DerivedGains dead = derive_gains(plant(0.06, 0.08), base());
  const DerivedGains lag = derive_gains(plant(0.03, 0.15), base());
  for (std::size_t j = 0; j < 3; ++j) {
    SCOPED_TRACE(j);
    EXPECT_LT(dead.gains.velocity[j].kp, ref.gains.velocity[j].kp);
    EXPECT_LT(dead.gains.velocity[j].ki, ref.gains.velocity[j].ki);
    EXPECT_LT(dead.velocity[j].crossover_rad_s, ref.velocity[j].crossover_rad_s);
    EXPECT_LT(dead.gains.trajectory[j].kp, ref.gains.trajectory[j].kp);
    EXPECT_LT(dead.position[j].crossover_rad_s, ref.position[j].crossover_rad_s);
    // A slower spool: the closed velocity loop the outer loops see is slower, so are they. (The
    // velocity PI's own kc grows with the lag, kc = tau / (2 theta): it cancels the lag.)
    EXPECT_LT(lag.gains.trajectory[j].kp, ref.gains.trajectory[j].kp);
    EXPECT_LT(lag.position[j].crossover_rad_s, ref.position[j].crossover_rad_s);
    EXPECT_LE(lag.velocity[j].crossover_rad_s, ref.velocity[j].crossover_rad_s * 1.1);
  }
  EXPECT_LT(dead.gains.bucket_lock.kp, ref.gains.bucket_lock.kp);
  EXPECT_LT(lag.gains.bucket_lock.kp, ref.gains.bucket_lock.kp);
}

TEST(GainDesign, EveryModelledLoopMeetsTheRulesMargins) {
  const GainRule rule;
  for (double dead : {0.0, 0.02, 0.06, 0.12}) {
    for (double lag : {0.02, 0.08, 0.15, 0.3}) {
      SCOPED_TRACE("dead " + std::to_string(dead) + " lag " + std::to_string(lag));
      const PlantModel p = plant(dead, lag);
      const DerivedGains d = derive_gains(p, base());
      const LoopMargins lock = loop_margins(d.gains.bucket_lock, 1.0, d.velocity_theta_s[2],
                                            d.velocity_delay_s[2] - d.velocity_theta_s[2], true);
      EXPECT_GE(lock.phase_margin_deg, rule.regulator_min_phase_margin_deg);  // a regulator's
      EXPECT_GE(lock.gain_margin, rule.min_gain_margin);
      for (std::size_t j = 0; j < 3; ++j) {
        // Recomputed here from the written gains and the model, not taken from d.
        const double theta = d.velocity_theta_s[j];
        const LoopMargins v = loop_margins(d.gains.velocity[j], 1.0, theta, lag, false);
        EXPECT_GE(v.phase_margin_deg, rule.min_phase_margin_deg);
        EXPECT_GE(v.gain_margin, rule.min_gain_margin);
        const LoopMargins pid =
            loop_margins(d.gains.velocity_pid[j], p.joint[j].vn_slope_per_duty, theta, lag, false);
        EXPECT_GE(pid.phase_margin_deg, rule.min_phase_margin_deg);
        const double tau_eff = p.lead_enabled[j] ? d.gains.velocity_lead[j].target_s : lag;
        const LoopMargins pos = loop_margins(d.gains.trajectory[j], 1.0, theta, tau_eff, true);
        EXPECT_GE(pos.phase_margin_deg, rule.min_phase_margin_deg);
        EXPECT_GE(pos.gain_margin, rule.min_gain_margin);
        const core::PidGains task{d.task_pi[j].kp, d.task_pi[j].ki, 0.0};
        const LoopMargins dig = loop_margins(task, 1.0, theta, tau_eff, true);
        EXPECT_GE(dig.phase_margin_deg, rule.task_min_phase_margin_deg);
        EXPECT_GE(dig.gain_margin, rule.min_gain_margin);
      }
    }
  }
}

TEST(GainDesign, TheVelocityLoopIsTheTightestTheMarginsAllow) {
  // ze205e's stick as fit-timing identified it, delay-dominant (84 ms dead in all, 42 ms lag), a
  // lag-dominant chain and one without valve dead time: ti = theta + tau (the chain's response
  // time), kc the largest gain with PM >= 60 deg and GM >= 2 on the model, so 5 % more misses one.
  const GainRule rule;
  for (const auto& [dead, lag] : {std::pair{0.064, 0.042}, std::pair{0.03, 0.08}, std::pair{0.0, 0.3}}) {
    SCOPED_TRACE("dead " + std::to_string(dead) + " lag " + std::to_string(lag));
    const PlantModel p = plant(dead, lag);
    const DerivedGains d = derive_gains(p, base());
    GainRule simc;
    simc.velocity_tightest = false;
    const DerivedGains loose = derive_gains(p, base(), simc);
    for (std::size_t j = 1; j < 3; ++j) {  // stick and bucket (no mode)
      const double theta = d.velocity_theta_s[j];
      const core::PidGains& g = d.gains.velocity[j];
      EXPECT_NEAR(g.ki, g.kp / (theta + lag), 1e-9);
      // Never looser than SIMC's; on the delay-dominant stick far tighter (0.25 -> 0.68 on ze205e).
      EXPECT_GE(g.kp, loose.gains.velocity[j].kp);
      if (dead + 0.02 > lag) {
        EXPECT_GT(g.kp, loose.gains.velocity[j].kp * 2.0);
      }
      const LoopMargins m = loop_margins(g, 1.0, theta, lag, false);
      EXPECT_GE(m.phase_margin_deg, rule.min_phase_margin_deg);
      EXPECT_GE(m.gain_margin, rule.min_gain_margin);
      const core::PidGains more{1.05 * g.kp, 1.05 * g.ki, 0.0};
      const LoopMargins t = loop_margins(more, 1.0, theta, lag, false);
      EXPECT_TRUE(t.phase_margin_deg < rule.min_phase_margin_deg || t.gain_margin < rule.min_gain_margin)
          << "5 % more gain still has PM " << t.phase_margin_deg << ", GM " << t.gain_margin;
      // PID alone: the same loop through v_n's slope, held to the same margins.
      const LoopMargins pid =
          loop_margins(d.gains.velocity_pid[j], p.joint[j].vn_slope_per_duty, theta, lag, false);
      EXPECT_GE(pid.phase_margin_deg, rule.min_phase_margin_deg);
      EXPECT_GE(pid.gain_margin, rule.min_gain_margin);
    }
  }
  // The split between dead time and lag, which the timing fit trades within its noise, moves the
  // design far less than SIMC's: ze205e's stick identified (64 ms valve dead time, 42 ms lag) and
  // as the plant has it (25 ms, 80 ms; the same sum within 2 ms).
  GainRule simc;
  simc.velocity_tightest = false;
  const double ratio = derive_gains(plant(0.025, 0.080), base()).gains.velocity[1].kp /
                       derive_gains(plant(0.064, 0.042), base()).gains.velocity[1].kp;
  const double simc_ratio = derive_gains(plant(0.025, 0.080), base(), simc).gains.velocity[1].kp /
                            derive_gains(plant(0.064, 0.042), base(), simc).gains.velocity[1].kp;
  EXPECT_LT(ratio, 2.5);
  EXPECT_LT(ratio, 0.65 * simc_ratio) << "SIMC: " << simc_ratio;
  EXPECT_GT(simc_ratio, 3.0);
  // Monotone: more dead time, a lower velocity gain and integral; more lag, a lower integral.
  double prev_kp = 1e9, prev_ki = 1e9;
  for (double dead : {0.0, 0.02, 0.04, 0.08, 0.16}) {
    const DerivedGains d = derive_gains(plant(dead, 0.08), base());
    EXPECT_LT(d.gains.velocity[1].kp, prev_kp) << "dead " << dead;
    EXPECT_LT(d.gains.velocity[1].ki, prev_ki) << "dead " << dead;
    prev_kp = d.gains.velocity[1].kp;
    prev_ki = d.gains.velocity[1].ki;
  }
}

TEST(GainDesign, TheBucketLockIsTheTightestRegulatorTheMarginsAllow) {
  // The lock's set-point never steps: it is designed as a regulator, the tightest P loop with
  // PM >= regulator_min_phase_margin_deg (45) and GM >= 2, tighter than the set-point loops' 60.
  const GainRule rule;
  double prev_dead = 1e9, prev_lag = 1e9;
  for (double dead : {0.0, 0.02, 0.04, 0.08}) {
    const PlantModel p = plant(dead, 0.06);
    const DerivedGains d = derive_gains(p, base());
    const double th = d.velocity_theta_s[2], tau = d.velocity_delay_s[2] - th;
    const LoopMargins m = loop_margins(d.gains.bucket_lock, 1.0, th, tau, true);
    EXPECT_GE(m.phase_margin_deg, rule.regulator_min_phase_margin_deg);
    EXPECT_LT(m.phase_margin_deg, rule.regulator_min_phase_margin_deg + 3.0) << "dead " << dead;
    EXPECT_GE(m.gain_margin, rule.min_gain_margin);
    EXPECT_EQ(d.gains.bucket_lock.ki, 0.0);
    EXPECT_GT(d.gains.bucket_lock.kp, 1.15 / (2.0 * d.velocity_delay_s[2]));  // SIMC's tight 1 / (2 T)
    EXPECT_LT(d.gains.bucket_lock.kp, prev_dead) << "dead " << dead;
    prev_dead = d.gains.bucket_lock.kp;
  }
  for (double lag : {0.02, 0.08, 0.15, 0.3}) {  // the bucket's lead is on: its target follows the lag
    const DerivedGains d = derive_gains(plant(0.03, lag), base());
    EXPECT_LE(d.gains.bucket_lock.kp, prev_lag) << "lag " << lag;
    prev_lag = d.gains.bucket_lock.kp;
  }
  EXPECT_LT(derive_gains(plant(0.03, 0.3), base()).gains.bucket_lock.kp,
            derive_gains(plant(0.03, 0.02), base()).gains.bucket_lock.kp);
}

TEST(GainDesign, TheDigGradeLoopIsDesignedAtItsMarginSlowsWithTheChainAndIsNotApplied) {
  // The dig/grade loop's PI is designed at the smallest tau_c with PM >= 50 deg (a tracker of the
  // planned path and a regulator of the soil's load); more dead time or lag, a slower loop; ki =
  // kp^2 / 4 is SIMC's ti = 4 (tau_c + T). It is reported (task_pi), not written: gains.task stays
  // the file's, since the model lacks the soil's load (gain_design.cpp).
  const GainRule rule;
  EXPECT_EQ(rule.task_min_phase_margin_deg, 50.0);
  core::MachineConfig m = base();
  for (auto& t : m.gains.task) t = {9.0, 9.0};
  const DerivedGains ref = derive_gains(plant(0.03, 0.08), m);
  const core::MachineConfig written = apply_derived_gains(m, ref);
  const double t_max = *std::max_element(ref.velocity_delay_s.begin(), ref.velocity_delay_s.end());
  for (std::size_t j = 0; j < 3; ++j) {
    SCOPED_TRACE(j);
    EXPECT_EQ(written.gains.task[j].kp_per_s, 9.0);
    EXPECT_EQ(written.gains.task[j].ki_per_s2, 9.0);
    const core::PidGains& pi = ref.task_pi[j];
    const LoopMargins lm =
        loop_margins(pi, 1.0, ref.velocity_theta_s[0], t_max - ref.velocity_theta_s[0], true);
    EXPECT_GE(lm.phase_margin_deg, rule.task_min_phase_margin_deg - 1e-9);
    EXPECT_LT(lm.phase_margin_deg, rule.task_min_phase_margin_deg + 3.0);
    EXPECT_GE(lm.gain_margin, rule.min_gain_margin);
    EXPECT_NEAR(ref.task.phase_margin_deg, lm.phase_margin_deg, 1e-9);
    EXPECT_NEAR(pi.ki, pi.kp * pi.kp / 4.0, 1e-12);
    EXPECT_LT(pi.kp, 1.0 / (2.0 * t_max));
  }
  const DerivedGains dead = derive_gains(plant(0.06, 0.08), m);
  const DerivedGains lag = derive_gains(plant(0.03, 0.15), m);
  EXPECT_LT(dead.task_pi[0].kp, ref.task_pi[0].kp);
  EXPECT_LT(dead.task_pi[0].ki, ref.task_pi[0].ki);
  EXPECT_LT(lag.task_pi[0].kp, ref.task_pi[0].kp);
  EXPECT_LT(lag.task_pi[0].ki, ref.task_pi[0].ki);
}

TEST(GainDesign, TheEstimatorsProcessNoiseGivesAVelocityLagOfOneSensorPeriod) {
  // The steady-state Kalman filter of an angle with a random-walk rate is a second-order loop with
  // w_n = sqrt(q / (sigma sqrt(T_s))), damping 1/sqrt(2); its rate lags by sqrt(2) / w_n. The rule
  // sets that lag to one sensor period and writes q to velocity_estimate.noise.accel_noise.
  core::MachineConfig m = base();
  m.velocity_estimate.accel_noise = 7.0;
  PlantModel p = plant(0.03, 0.08);
  const DerivedGains d = derive_gains(p, m);
  const double ts = p.sensor_period_s;
  const double wn = std::sqrt(d.accel_noise / (d.angle_noise_rad * std::sqrt(ts)));
  EXPECT_NEAR(std::sqrt(2.0) / wn, ts, 1e-9);
  // The datasheet class (0.014 deg) at 100 Hz: the 0.5 the estimator experiment found best by hand.
  EXPECT_NEAR(d.accel_noise, 0.5, 0.01);
  const core::MachineConfig written = apply_derived_gains(m, d);
  EXPECT_NEAR(written.velocity_estimate.accel_noise, d.accel_noise, 6e-3 * d.accel_noise);
  // Noisier samples: a larger q for the same lag (the ratio q / sqrt(R) sets the filter); slower
  // samples: a slower filter, a smaller q. The valve timing does not enter it.
  PlantModel noisy = p;
  for (JointPlant& j : noisy.joint) j.sensor_noise_rad *= 4.0;
  EXPECT_GT(derive_gains(noisy, m).accel_noise, 3.0 * d.accel_noise);
  PlantModel slow = p;
  slow.sensor_period_s = 0.02;
  EXPECT_LT(derive_gains(slow, m).accel_noise, d.accel_noise);
  EXPECT_DOUBLE_EQ(derive_gains(plant(0.06, 0.15), m).accel_noise, d.accel_noise);
}

TEST(GainDesign, TheStopModelsDecelerationFollowsTheValveChainAndTheMode) {
  // A joint with a mode at w_r: a = w_top w_r / 2 (its oil column's coast w / w_r at full speed),
  // written to limits.joints.<joint>.deceleration_rad_s2; a joint without one stops with its flow
  // (the reaction time T carries its valve chain), so the model gives no a and the file's stays.
  core::MachineConfig m = base();
  m.limits.joint_deceleration_rad_s2 = Eigen::Vector3d(77.0, 77.0, 77.0);
  PlantModel p = plant(0.03, 0.08);
  p.joint[0].mode_hz = 1.6;
  p.joint[0].omega_max_rad_s = 0.8;
  p.joint[2].omega_max_rad_s = 2.0;
  const DerivedGains d = derive_gains(p, m);
  EXPECT_NEAR(d.stop_deceleration_rad_s2[0], 0.5 * 0.8 * 2.0 * kPi * 1.6, 1e-12);
  EXPECT_TRUE(std::isnan(d.stop_deceleration_rad_s2[1]));
  EXPECT_TRUE(std::isnan(d.stop_deceleration_rad_s2[2]));
  // Matched at the fastest the joint is let to move: a soft-limit cap below the model's full-duty
  // speed sets it.
  PlantModel capped = p;
  capped.joint[0].max_speed_rad_s = 0.5;
  EXPECT_NEAR(derive_gains(capped, m).stop_deceleration_rad_s2[0], 0.5 * 0.5 * 2.0 * kPi * 1.6, 1e-12);
  capped.joint[0].max_speed_rad_s = 3.0;
  EXPECT_NEAR(derive_gains(capped, m).stop_deceleration_rad_s2[0], 0.5 * 0.8 * 2.0 * kPi * 1.6, 1e-12);
  const core::MachineConfig written = apply_derived_gains(m, d);
  EXPECT_NEAR(written.limits.joint_deceleration_rad_s2(0), d.stop_deceleration_rad_s2[0],
              6e-3 * d.stop_deceleration_rad_s2[0]);
  EXPECT_EQ(written.limits.joint_deceleration_rad_s2(1), 77.0);
  EXPECT_EQ(written.limits.joint_deceleration_rad_s2(2), 77.0);
  // More dead time or lag: a longer predicted stop, through the reaction time T (never shorter).
  PlantModel dead = p, lag = p;
  for (JointPlant& j : dead.joint) j.dead_time_s = 0.06;
  for (JointPlant& j : lag.joint) j.lag_s = 0.15;
  const DerivedGains dd = derive_gains(dead, m), dl = derive_gains(lag, m);
  for (std::size_t j = 0; j < 3; ++j) {
    SCOPED_TRACE(j);
    EXPECT_GT(dd.stop_reaction_s[j], d.stop_reaction_s[j]);
    EXPECT_GT(dl.stop_reaction_s[j], d.stop_reaction_s[j]);
  }
  EXPECT_EQ(dd.stop_deceleration_rad_s2[0], d.stop_deceleration_rad_s2[0]);
  EXPECT_EQ(dl.stop_deceleration_rad_s2[0], d.stop_deceleration_rad_s2[0]);
  // A hand value stays and is named.
  m.provenance.gains.overrides =
      "limits.joints.boom.deceleration_rad_s2, velocity_estimate.noise.accel_noise";
  const core::MachineConfig kept = apply_derived_gains(m, d);
  EXPECT_EQ(kept.limits.joint_deceleration_rad_s2(0), 77.0);
  EXPECT_EQ(kept.velocity_estimate.accel_noise, m.velocity_estimate.accel_noise);
  EXPECT_NE(kept.provenance.gains.overrides.find("limits.joints.boom.deceleration_rad_s2"),
            std::string::npos);
}

TEST(GainDesign, TheLeadsTargetIsAThirdOfTheLagTheLeadModels) {
  // fit-timing identified a slower spool (0.12 s) than the joint-level lag the lead and the
  // estimator model (0.08 s, kept by fit-timing): the lead's overdrive is a ratio to its own lag,
  // so its target is 0.08 / 3, at least three periods (0.03 s), not 0.12 / 3.
  core::MachineConfig m = base();
  m.provenance.valves.source = "exc-fit-joints fit-timing";
  for (core::ValveTimingConfig& vt : m.velocity_estimate.valve) {
    vt.dead_time_s = 0.03;
    vt.lag_s = 0.08;
    vt.positive.dead_time_s = vt.negative.dead_time_s = 0.05;
    vt.positive.lag_s = vt.negative.lag_s = 0.12;
  }
  m.gains.velocity_lead[1].lag_s = 0.0;   // the estimator's lag
  m.gains.velocity_lead[2].lag_s = 0.15;  // its own
  const PlantModel p = valve_model_from(m);
  EXPECT_EQ(p.lead_lag_s[1], 0.08);
  EXPECT_EQ(p.lead_lag_s[2], 0.15);
  const core::MachineConfig d = rederive_gains(m);
  EXPECT_NEAR(d.gains.velocity_lead[1].target_s, 0.03, 1e-12);
  EXPECT_NEAR(d.gains.velocity_lead[2].target_s, 0.05, 1e-12);
  // Without a lag of its own in the model, the joint's identified lag.
  PlantModel q = plant(0.03, 0.15);
  EXPECT_NEAR(derive_gains(q, base()).gains.velocity_lead[1].target_s, 0.05, 1e-12);
}

TEST(GainDesign, AModeBelowTheLoopKeepsThatJointsVelocityLoopAFactorBelowIt) {
  PlantModel p = plant(0.03, 0.08);
  const DerivedGains free = derive_gains(p, base());
  p.joint[0].mode_hz = 1.6;
  const DerivedGains ringing = derive_gains(p, base());
  const GainRule rule;
  const double wr = 2 * kPi * 1.6;
  EXPECT_GE(ringing.velocity_tau_c_s[0] + ringing.velocity_theta_s[0],
            rule.mode_bandwidth_factor / wr - 1e-12);
  EXPECT_LT(ringing.velocity[0].crossover_rad_s, 1.5 * wr / rule.mode_bandwidth_factor);
  EXPECT_LT(ringing.gains.velocity[0].kp, 0.2 * free.gains.velocity[0].kp);
  // The other joints and the boom's position loop are not the mode's business.
  EXPECT_EQ(ringing.gains.velocity[1].kp, free.gains.velocity[1].kp);
  EXPECT_EQ(ringing.gains.trajectory[0].kp, free.gains.trajectory[0].kp);
}

TEST(GainDesign, ADegenerateModelIsRefusedNamingTheField) {
  PlantModel p = plant(0.03, 0.08);
  p.joint[1].lag_s = 0.0;
  EXPECT_NE(refusal(p).find("stick.lag_s"), std::string::npos) << refusal(p);
  p = plant(0.03, 0.08);
  p.joint[0].dead_time_s = std::nan("");
  EXPECT_NE(refusal(p).find("boom.dead_time_s"), std::string::npos) << refusal(p);
  p = plant(0.03, 0.08);
  p.joint[2].omega_ref_rad_s = 0.0;
  EXPECT_NE(refusal(p).find("bucket.omega_ref_rad_s"), std::string::npos) << refusal(p);
  p = plant(0.03, 0.08);
  p.joint[2].vn_slope_per_duty = -1.0;
  EXPECT_NE(refusal(p).find("bucket.vn_slope_per_duty"), std::string::npos) << refusal(p);
  p = plant(0.03, 0.08);
  p.command_period_s = 0.0;
  EXPECT_NE(refusal(p).find("command_period_s"), std::string::npos) << refusal(p);
  // A rule that asks more margin than SIMC gives is refused, not written.
  GainRule greedy;
  greedy.min_gain_margin = 1e6;
  try {
    (void)derive_gains(plant(0.03, 0.08), base(), greedy);
    ADD_FAILURE() << "a design below the margins was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("misses the rule's margins"), std::string::npos) << e.what();
  }
}

TEST(GainDesign, TheAdapterReadsTheValveTimingAndTheJointModel) {
  core::MachineConfig m = base();
  m.velocity_estimate.valve[1].dead_time_s = 0.05;
  m.velocity_estimate.valve[1].lag_s = 0.12;
  m.gains.velocity_edge[1].hysteresis = 0.03;
  m.joint_mode_hz[0] = 1.6;
  const PlantModel p = valve_model_from(m);
  EXPECT_EQ(p.joint[1].dead_time_s, 0.05);
  EXPECT_EQ(p.joint[1].lag_s, 0.12);
  EXPECT_EQ(p.joint[1].hysteresis, 0.03);
  EXPECT_EQ(p.joint[0].mode_hz, 1.6);
  // Nominal v_n = -0.5 + 2.5 p: slope 2.5; boom omega_m 0.4 up / 0.7 down.
  EXPECT_NEAR(p.joint[0].vn_slope_per_duty, 2.5, 1e-6);
  EXPECT_NEAR(p.joint[0].omega_ref_rad_s, 0.4, 1e-9);
  EXPECT_EQ(p.command_period_s, m.plc.command_period_s);
}

TEST(GainDesign, IdentifiedValveTimingFeedsTheRuleAndTheDitherFollowsThePlay) {
  core::MachineConfig m = base();
  m.provenance.valves.source = "exc-fit-joints fit-timing";
  core::ValveTimingConfig& vt = m.velocity_estimate.valve[0];
  vt.positive.dead_time_s = 0.060;  // command frame -> first motion: holds the loop's own delay
  vt.negative.dead_time_s = 0.045;
  vt.positive.lag_s = 0.10;
  vt.negative.lag_s = 0.14;
  vt.positive.hysteresis = 0.05;
  vt.negative.hysteresis = 0.07;
  vt.negative.deadzone_span = 0.10;
  const PlantModel p = valve_model_from(m);
  const double loop = p.command_period_s + p.sensor_delay_s + 0.5 * p.sensor_period_s;
  EXPECT_NEAR(p.joint[0].dead_time_s, 0.060 - loop, 1e-12);  // the slower direction, loop taken off
  EXPECT_NEAR(p.joint[0].lag_s, 0.12, 1e-12);
  EXPECT_EQ(p.joint[0].hysteresis, 0.07);
  EXPECT_EQ(p.joint[0].deadzone_span, 0.10);
  // Nominal valve provenance: the joint-level timing and the edge knob, as before.
  core::MachineConfig n = m;
  n.provenance.valves.source = "nominal";
  EXPECT_EQ(valve_model_from(n).joint[0].dead_time_s, n.velocity_estimate.valve[0].dead_time_s);

  // The dither's levels clear the play and the edge's spread; more play, wider levels; off stays off.
  m.gains.velocity_dither[0].margin = 0.04;
  m.gains.velocity_dither[1].margin = 0.0;
  const core::MachineConfig d = rederive_gains(m);
  EXPECT_NEAR(d.gains.velocity_dither[0].margin, 0.5 * 0.07 + 0.5 * 0.10, 1e-12);
  EXPECT_NEAR(d.gains.velocity_dither[0].off_margin, 2.0 * (0.5 * 0.07 + 0.5 * 0.10), 1e-12);
  EXPECT_EQ(d.gains.velocity_dither[1].margin, 0.0);
  vt.negative.hysteresis = 0.09;
  vt.negative.deadzone_span = 0.0;
  EXPECT_GT(rederive_gains(m).gains.velocity_dither[0].margin, 0.5 * 0.07 + 0.5 * 0.07);
}

TEST(GainDesign, OverridesAreKeptNamedAndSurviveASaveAndALoad) {
  core::MachineConfig m = base();
  m.gains.trajectory[0].kp = 7.25;  // set by hand
  m.gains.bucket_lock.ki = 0.2;     // set by hand
  m.provenance.gains.overrides = "gains.trajectory.boom.kp ,gains.bucket_lock.ki";
  const core::MachineConfig d = rederive_gains(m);
  EXPECT_EQ(d.gains.trajectory[0].kp, 7.25);
  EXPECT_EQ(d.gains.bucket_lock.ki, 0.2);
  EXPECT_NE(d.gains.trajectory[1].kp, m.gains.trajectory[1].kp);  // not overridden: derived
  EXPECT_NE(d.gains.bucket_lock.kp, m.gains.bucket_lock.kp);
  EXPECT_EQ(d.provenance.gains.source, "derived");
  EXPECT_EQ(d.provenance.gains.rule, gain_rule_name());
  EXPECT_EQ(d.provenance.gains.overrides, "gains.trajectory.boom.kp, gains.bucket_lock.ki");
  EXPECT_FALSE(d.provenance.gains.note.empty());
  // Through the file: every field, the record included, comes back; a second derivation changes
  // nothing (the rule's output is a fixed point) and still keeps the overrides.
  const core::MachineConfig back = core::parse_machine_config(core::to_yaml_string(d), "derived.yaml");
  EXPECT_EQ(core::first_difference(back, d), "");
  EXPECT_EQ(core::first_difference(rederive_gains(back), d), "");
  // A key the derivation does not write cannot be an override (a typo would keep nothing).
  m.provenance.gains.overrides = "gains.trajectory.boom.kq";
  try {
    (void)rederive_gains(m);
    ADD_FAILURE() << "an unknown override was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gains.trajectory.boom.kq"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace exc::calib

namespace exc::calib {
namespace {

// The shipped machine files carry what the rule gives on them: `exc-fit-joints derive` on
// config/machines/<m>.yaml changes no value it writes (every gain, lead target, dither level, the
// estimator's noise and the stop decelerations), and their provenance names the rule. (They used to
// carry gains derived on a commissioned model while keeping nominal valve timing, so derive on the
// shipped file gave other gains.)
TEST(GainDesign, DeriveOnAShippedMachineFileReproducesIt) {
  for (const char* name : {"ze205e", "xe75d"}) {
    SCOPED_TRACE(name);
    const core::MachineConfig shipped =
        core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/" + name + ".yaml");
    EXPECT_EQ(shipped.provenance.gains.source, "derived");
    EXPECT_EQ(shipped.provenance.gains.rule, gain_rule_name());
    const core::MachineConfig again = rederive_gains(shipped);
    EXPECT_EQ(again.gains.task[0].kp_per_s, shipped.gains.task[0].kp_per_s);
    EXPECT_EQ(again.velocity_estimate.accel_noise, shipped.velocity_estimate.accel_noise);
    EXPECT_EQ(again.limits.joint_deceleration_rad_s2, shipped.limits.joint_deceleration_rad_s2);
    for (std::size_t j = 0; j < 3; ++j) {
      SCOPED_TRACE(j);
      EXPECT_EQ(again.gains.velocity[j].kp, shipped.gains.velocity[j].kp);
      EXPECT_EQ(again.gains.velocity[j].ki, shipped.gains.velocity[j].ki);
      EXPECT_EQ(again.gains.velocity_pid[j].kp, shipped.gains.velocity_pid[j].kp);
      EXPECT_EQ(again.gains.velocity_lead[j].target_s, shipped.gains.velocity_lead[j].target_s);
      EXPECT_EQ(again.gains.trajectory[j].kp, shipped.gains.trajectory[j].kp);
      EXPECT_EQ(again.gains.cartesian[j].kp, shipped.gains.cartesian[j].kp);
      EXPECT_EQ(again.gains.task[j].kp_per_s, shipped.gains.task[j].kp_per_s);
      EXPECT_EQ(again.gains.task[j].ki_per_s2, shipped.gains.task[j].ki_per_s2);
      EXPECT_EQ(again.gains.velocity_dither[j].margin, shipped.gains.velocity_dither[j].margin);
    }
    EXPECT_EQ(again.gains.bucket_lock.kp, shipped.gains.bucket_lock.kp);
    EXPECT_EQ(again.gains.velocity_edge[0].hysteresis, shipped.gains.velocity_edge[0].hysteresis);
  }
}

}  // namespace
}  // namespace exc::calib
