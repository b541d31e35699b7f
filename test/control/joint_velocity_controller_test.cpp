// The FF-PID joint velocity controller of Eq. (10)-(12), alone and closed around a simulated joint.
#include "exc/control/joint_velocity_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "sim_joint.hpp"

namespace exc::control {
namespace {

using testing::SimArm;
using testing::test_models;

const core::JointVector kMid(0.2, 1.5, 0.9);

JointVelocitySettings settings(VelocityControlMode m) {
  JointVelocitySettings s;
  s.mode = m;
  return s;
}

Eigen::Vector3d demand(double boom, double stick, double bucket) {
  return {boom, stick, bucket};
}

TEST(JointVelocityController, ZeroDemandIsExactlyZeroDuty) {
  JointVelocityController c(test_models(), settings(VelocityControlMode::kFfPid));
  const JointVelocityResult r = c.update(demand(0, 0, 0), kMid, demand(0.3, -0.2, 0.1), 0.01);
  for (double d : r.duty) EXPECT_EQ(d, 0.0);
}

TEST(JointVelocityController, FeedforwardOnlyIsEq10) {
  const core::JointModels m = test_models();
  JointVelocityController c(m, settings(VelocityControlMode::kFeedforward));
  const JointVelocityResult r = c.update(demand(0.2, -0.3, 0.5), kMid, demand(0, 0, 0), 0.01);
  EXPECT_DOUBLE_EQ(r.duty[0], m[0].feedforward_duty(kMid[0], 0.2));
  EXPECT_DOUBLE_EQ(r.duty[1], m[1].feedforward_duty(kMid[1], -0.3));
  EXPECT_DOUBLE_EQ(r.duty[2], m[2].feedforward_duty(kMid[2], 0.5));
  for (double f : r.feedback) EXPECT_EQ(f, 0.0);
}

TEST(JointVelocityController, TheFeedbackActsOnTheNormalisedError) {
  // Eq. (11): the same error relative to omega_m(theta) gives the same duty increment, whatever the
  // joint's speed: a joint twice as fast needs twice the rad/s error for the same correction.
  core::JointModels slow = test_models(), fast = test_models();
  slow[1] = core::nominal_joint_model(0.4, 0.4, 0.2, 0.6);
  fast[1] = core::nominal_joint_model(0.8, 0.8, 0.2, 0.6);
  JointVelocityController a(slow, settings(VelocityControlMode::kPid));
  JointVelocityController b(fast, settings(VelocityControlMode::kPid));
  const JointVelocityResult ra = a.update(demand(0, 0.2, 0), kMid, demand(0, 0.1, 0), 0.01);
  const JointVelocityResult rb = b.update(demand(0, 0.4, 0), kMid, demand(0, 0.2, 0), 0.01);
  EXPECT_GT(ra.feedback[1], 0.0);
  EXPECT_NEAR(ra.feedback[1], rb.feedback[1], 1e-12);
}

TEST(JointVelocityController, SaturatesAtFullDutyWithoutWindingUp) {
  // Demand beyond the valve's reach while the joint lags behind: full duty, but the integrator
  // stops at what the valve has left, so the duty comes off the stop as soon as the demand drops.
  JointVelocitySettings s = settings(VelocityControlMode::kFfPid);
  JointVelocityController c(test_models(), s);
  s.joint[1].pid.anti_windup = core::AntiWindup::kNone;
  JointVelocityController wound(test_models(), s);
  for (int i = 0; i < 300; ++i) {
    const JointVelocityResult r = c.update(demand(0, 3.0, 0), kMid, demand(0, 0.5, 0), 0.01);
    (void)wound.update(demand(0, 3.0, 0), kMid, demand(0, 0.5, 0), 0.01);
    EXPECT_LE(r.duty[1], 1.0);
    if (i > 50) {
      EXPECT_DOUBLE_EQ(r.duty[1], 1.0);
    }
  }
  // Now the joint is too fast for a smaller demand.
  const JointVelocityResult r = c.update(demand(0, 0.4, 0), kMid, demand(0, 0.6, 0), 0.01);
  const JointVelocityResult w = wound.update(demand(0, 0.4, 0), kMid, demand(0, 0.6, 0), 0.01);
  EXPECT_LT(r.duty[1], r.feedforward[1]) << "anti-windup: off the stop at once, below the feedforward";
  EXPECT_GT(w.duty[1], r.duty[1] + 0.3) << "without anti-windup the wound integrator keeps pushing";
}

TEST(JointVelocityController, ADirectionChangeJumpsTheDeadZoneAndClearsTheIntegrator) {
  JointVelocityController c(test_models(), settings(VelocityControlMode::kFfPid));
  for (int i = 0; i < 100; ++i) (void)c.update(demand(0, 0.4, 0), kMid, demand(0, 0.3, 0), 0.01);
  const JointVelocityResult before = c.update(demand(0, 0.4, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_GT(before.feedback[1], 0.05) << "the integrator has learnt the positive side";
  const JointVelocityResult r = c.update(demand(0, -0.4, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_LE(r.duty[1], -test_models()[1].negative.deadzone) << "straight across the dead zone";
  // Nothing carried over from the other direction: the PID's output u is this cycle's integral
  // step only, and it corrects the normalised demand that goes through v_n^-1.
  const double wm = std::abs(test_models()[1].omega_m(kMid[1], -1.0));
  const double e_n = (-0.4 - 0.3) / wm;
  const double u = JointVelocityGains{}.pid.ki * e_n * 0.01;
  EXPECT_NEAR(r.duty[1], test_models()[1].feedforward_duty(kMid[1], -0.4 + u * wm), 1e-12);
  EXPECT_NEAR(r.feedback[1], r.duty[1] - r.feedforward[1], 1e-12);
}

TEST(JointVelocityController, FfPidCorrectsTheSpeedByTheSameAmountWhateverTheValveCurve) {
  // Two models of the stick that agree at p_ref but whose v_n is linear (slope 2.5) or steep at
  // high duty (the shape exc-fit-joints finds): for the same normalised error the PID changes the
  // speed the model predicts by the same u |omega_m| on both, where summing duties (Eq. 12 as
  // printed) would change it by the local slope times the duty.
  core::JointModels linear = test_models(), steep = test_models();
  steep[1].positive.v_n.c = {-0.25, 0.0, 1.25 / 0.36};  // v_n(0.6) = 1, dv_n/dp = 5.6 at 0.8
  steep[1].positive.v_n.degree = 2;
  steep[1].positive.deadzone = std::sqrt(0.25 * 0.36 / 1.25);
  for (const core::JointModels& m : {linear, steep}) {
    JointVelocityController c(m, settings(VelocityControlMode::kFfPid));
    const JointVelocityResult r = c.update(demand(0, 0.5, 0), kMid, demand(0, 0.3, 0), 0.01);
    const double wm = std::abs(m[1].omega_m(kMid[1], 1.0));
    const double u = JointVelocityGains{}.pid.ki * (0.5 - 0.3) / wm * 0.01;  // first update: ki e dt
    EXPECT_NEAR(m[1].velocity(kMid[1], r.duty[1]), 0.5 + u * wm, 1e-6);
    EXPECT_GT(r.duty[1], r.feedforward[1]);
  }
}

TEST(JointVelocityController, AJointFasterThanDemandedIsClosedNeverPushedBack) {
  // Gravity pulls the joint at 0.8 rad/s while 0.2 is demanded: the PID takes the opening down to
  // a closed valve (zero duty) and stops there: no duty of the other sign, no kick across the dead
  // zone the wrong way.
  JointVelocityController c(test_models(), settings(VelocityControlMode::kFfPid));
  double last = 1.0;
  for (int i = 0; i < 200; ++i) {
    const JointVelocityResult r = c.update(demand(0, 0.2, 0), kMid, demand(0, 0.8, 0), 0.01);
    EXPECT_GE(r.duty[1], 0.0) << "cycle " << i;
    last = r.duty[1];
  }
  EXPECT_EQ(last, 0.0);
  // And when the joint falls behind again the duty comes back at once: nothing wound up below.
  const JointVelocityResult r = c.update(demand(0, 0.2, 0), kMid, demand(0, 0.1, 0), 0.01);
  EXPECT_GT(r.duty[1], 0.0);
}

TEST(JointVelocityController, BumplessTakeOverStartsFromTheOutgoingDuty) {
  JointVelocityController c(test_models(), settings(VelocityControlMode::kFfPid));
  c.bumpless(1, 0.45, kMid[1], 0.3);
  const JointVelocityResult r = c.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_NEAR(r.duty[1], 0.45, 1e-9);
  EXPECT_GT(std::abs(r.feedforward[1] - 0.45), 0.01) << "the feedforward alone would have jumped";
}

// ---- spool-lag compensation (SpoolLead) -------------------------------------------------------

JointVelocitySettings with_lead(VelocityControlMode m) {
  JointVelocitySettings s = settings(m);
  for (auto& j : s.joint) {
    j.lead.lag_s = 0.08;
    j.lead.target_s = 0.03;
  }
  return s;
}

TEST(JointVelocityController, SpoolLeadStartsWithABurstThatFadesIntoTheFfPidDuty) {
  // The estimate is held at the demand (no feedback action): what is left is the lead alone.
  JointVelocityController plain(test_models(), settings(VelocityControlMode::kFfPid));
  JointVelocityController lead(test_models(), with_lead(VelocityControlMode::kFfPid));
  const JointVelocityResult first = lead.update(demand(0, 0.4, 0), kMid, demand(0, 0.4, 0), 0.01);
  const JointVelocityResult ref = plain.update(demand(0, 0.4, 0), kMid, demand(0, 0.4, 0), 0.01);
  // From a closed spool the opening sent is lag/target = 2.67 times the feedforward's.
  const double dz = test_models()[1].positive.deadzone;
  const double o = (ref.duty[1] - dz) / (1.0 - dz);
  EXPECT_NEAR(first.duty[1], dz + std::min(1.0, 0.08 / 0.03 * o) * (1.0 - dz), 1e-9);
  EXPECT_GT(first.duty[1], ref.duty[1] + 0.1) << "a burst at the start";
  EXPECT_NEAR(first.lead[1], first.duty[1] - ref.duty[1], 1e-12);
  double prev = first.duty[1];
  JointVelocityResult r = first;
  for (int i = 0; i < 40; ++i) {
    r = lead.update(demand(0, 0.4, 0), kMid, demand(0, 0.4, 0), 0.01);
    EXPECT_LE(r.duty[1], prev + 1e-12) << "the burst only fades, cycle " << i;
    EXPECT_GE(r.duty[1], ref.duty[1] - 1e-12) << "never below the uncompensated duty, cycle " << i;
    prev = r.duty[1];
  }
  EXPECT_NEAR(r.duty[1], ref.duty[1], 2e-3) << "after 0.4 s the modelled spool has arrived";
}

TEST(JointVelocityController, SpoolLeadBrakesAStopThenTheDutyIsExactlyZero) {
  JointVelocityController c(test_models(), with_lead(VelocityControlMode::kFfPid));
  for (int i = 0; i < 100; ++i) (void)c.update(demand(0, 0.4, 0), kMid, demand(0, 0.4, 0), 0.01);
  const JointVelocityResult brake = c.update(demand(0, 0, 0), kMid, demand(0, 0.4, 0), 0.01);
  EXPECT_LE(brake.duty[1], -test_models()[1].negative.deadzone) << "driven past the centre";
  int zero_from = -1;
  for (int i = 0; i < 100; ++i) {
    const JointVelocityResult r = c.update(demand(0, 0, 0), kMid, demand(0, 0.2, 0), 0.01);
    EXPECT_LE(r.duty[1], 0.0) << "a brake, never a push on in the old direction, cycle " << i;
    if (r.duty[1] == 0.0 && zero_from < 0) zero_from = i;
    if (zero_from >= 0) {
      EXPECT_EQ(r.duty[1], 0.0) << "once closed, a stop stays a closed valve, cycle " << i;
    }
  }
  ASSERT_GE(zero_from, 0);
  EXPECT_LT(zero_from, 25) << "the brake ends when the modelled spool is shut";
}

TEST(JointVelocityController, SpoolLeadFromRestIsNothingAndNonFiniteInputDropsIt) {
  JointVelocityController c(test_models(), with_lead(VelocityControlMode::kFfPid));
  const JointVelocityResult rest = c.update(demand(0, 0, 0), kMid, demand(0, 0, 0), 0.01);
  for (double d : rest.duty) EXPECT_EQ(d, 0.0);
  for (int i = 0; i < 50; ++i) (void)c.update(demand(0, 0.4, 0), kMid, demand(0, 0.4, 0), 0.01);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const JointVelocityResult r = c.update(demand(0, nan, 0), kMid, demand(0, 0.4, 0), 0.01);
  EXPECT_EQ(r.duty[1], 0.0) << "nothing to trust: no brake either";
  const JointVelocityResult after = c.update(demand(0, 0, 0), kMid, demand(0, 0.4, 0), 0.01);
  EXPECT_EQ(after.duty[1], 0.0) << "the modelled spool was dropped with the input";
}

TEST(JointVelocityController, SpoolLeadIsOffForFfAndPidAlone) {
  for (VelocityControlMode m : {VelocityControlMode::kFeedforward, VelocityControlMode::kPid}) {
    JointVelocityController a(test_models(), settings(m));
    JointVelocityController b(test_models(), with_lead(m));
    for (int i = 0; i < 30; ++i) {
      const double wd = i < 15 ? 0.4 : 0.0;
      const JointVelocityResult ra = a.update(demand(0, wd, 0), kMid, demand(0, 0.1, 0), 0.01);
      const JointVelocityResult rb = b.update(demand(0, wd, 0), kMid, demand(0, 0.1, 0), 0.01);
      EXPECT_EQ(ra.duty[1], rb.duty[1]) << to_string(m) << " cycle " << i;
      EXPECT_EQ(rb.lead[1], 0.0);
    }
  }
}

TEST(JointVelocityController, SpoolLeadKeepsTheBumplessTakeOver) {
  JointVelocityController c(test_models(), with_lead(VelocityControlMode::kFfPid));
  c.bumpless(1, 0.45, kMid[1], 0.3);
  const JointVelocityResult r = c.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_NEAR(r.duty[1], 0.45, 1e-9);
  EXPECT_EQ(r.lead[1], 0.0) << "the modelled spool starts where the feedforward asks";
}

TEST(JointVelocityController, SpoolLeadSettingsAreValidated) {
  JointVelocitySettings s = with_lead(VelocityControlMode::kFfPid);
  s.joint[2].lead.target_s = 0.0;
  EXPECT_NE(validate(s), nullptr);
  s = with_lead(VelocityControlMode::kFfPid);
  s.joint[0].lead.lag_s = std::numeric_limits<double>::infinity();
  EXPECT_NE(validate(s), nullptr);
  s = with_lead(VelocityControlMode::kFfPid);
  s.joint[1].lead.release = 1.0;
  EXPECT_NE(validate(s), nullptr);
}

TEST(JointVelocityController, InvalidSettingsGiveZeroDuty) {
  JointVelocitySettings s;
  s.joint[0].pid.kp = -1.0;
  EXPECT_NE(validate(s), nullptr);
  JointVelocityController c(test_models(), s);
  EXPECT_FALSE(c.ok());
  const JointVelocityResult r = c.update(demand(0.3, 0.3, 0.3), kMid, demand(0, 0, 0), 0.01);
  for (double d : r.duty) EXPECT_EQ(d, 0.0);
}

TEST(JointVelocityController, NonFiniteInputsGiveZeroDuty) {
  JointVelocityController c(test_models(), settings(VelocityControlMode::kFfPid));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const JointVelocityResult r =
      c.update(demand(nan, 0.3, 0.3), core::JointVector(0.2, nan, 0.9), demand(0, 0, nan), 0.01);
  for (double d : r.duty) EXPECT_EQ(d, 0.0);
}

// ---- closed loop ----------------------------------------------------------------------------

struct StepFigures {
  double mean_abs_error = 0.0;      // over the whole run after the first 0.2 s [rad/s]
  double steady_state_error = 0.0;  // mean |error| over the last second [rad/s]
  double settling_time_s = 99.0;    // into +-10 % of the demand for good
};

// A 0.4 rad/s stick step (the paper's figure) from rest, 4 s, loop at 100 Hz.
StepFigures stick_step(const JointVelocitySettings& s, double gravity = 0.2, double target = 0.4) {
  JointVelocityController c(test_models(), s);
  std::array<testing::SimJointParams, 3> p{};
  for (auto& q : p) q.gravity = gravity;
  SimArm arm(kMid, p);
  StepFigures f;
  int n = 0;
  double sum = 0.0, tail = 0.0;
  int tail_n = 0;
  double last_outside = 0.0;
  for (int i = 0; i < 400; ++i) {
    const core::EstimatedState e = arm.estimate();
    const JointVelocityResult r = c.update(demand(0, target, 0), e.theta, e.omega, 0.01);
    arm.step(r.duty, 0.01);
    const double t = (i + 1) * 0.01;
    const double err = std::abs(arm.omega()[1] - target);
    if (err > 0.1 * target) last_outside = t;
    if (t > 0.2) {
      sum += err;
      ++n;
    }
    if (t > 3.0) {
      tail += err;
      ++tail_n;
    }
  }
  f.mean_abs_error = sum / n;
  f.steady_state_error = tail / tail_n;
  f.settling_time_s = last_outside;
  return f;
}

TEST(JointVelocityClosedLoop, FfPidStepSettlesAndBeatsFfAndPidAlone) {
  const StepFigures ff = stick_step(settings(VelocityControlMode::kFeedforward));
  const StepFigures pid = stick_step(settings(VelocityControlMode::kPid));
  const StepFigures ffpid = stick_step(settings(VelocityControlMode::kFfPid));
  std::printf(
      "stick 0.4 rad/s step, mean |error| / steady-state / settling: ff %.4f / %.4f / %.2f s, pid %.4f / "
      "%.4f / %.2f s, ffpid %.4f / %.4f / %.2f s\n",
      ff.mean_abs_error, ff.steady_state_error, ff.settling_time_s, pid.mean_abs_error,
      pid.steady_state_error, pid.settling_time_s, ffpid.mean_abs_error, ffpid.steady_state_error,
      ffpid.settling_time_s);
  EXPECT_LT(ffpid.mean_abs_error, ff.mean_abs_error);
  EXPECT_LT(ffpid.mean_abs_error, pid.mean_abs_error);
  EXPECT_LT(ffpid.steady_state_error, 0.01) << "the integrator removes the model's error";
  EXPECT_GT(ff.steady_state_error, 0.03) << "the plant really differs from the model";
  EXPECT_LT(ffpid.settling_time_s, 1.5);
}

TEST(JointVelocityClosedLoop, SpoolLeadCutsTheStartAndStopTransientsWithoutAReversal) {
  // +0.4 rad/s for 1.5 s, then a stop, on the simulated valve (dead time 30 ms, lag 80 ms): the
  // error in the 0.3 s after the start and after the stop, with and without the compensation.
  struct Transients {
    double start = 0.0, stop = 0.0, min_after_stop = 0.0;
  };
  auto run = [](const JointVelocitySettings& s) {
    JointVelocityController c(test_models(), s);
    SimArm arm(kMid);
    Transients t;
    for (int i = 0; i < 300; ++i) {
      const double wd = i < 150 ? 0.4 : 0.0;
      const core::EstimatedState e = arm.estimate();
      const JointVelocityResult r = c.update(demand(0, wd, 0), e.theta, e.omega, 0.01);
      arm.step(r.duty, 0.01);
      const double err = std::abs(arm.omega()[1] - wd);
      if (i < 30) t.start += err * 0.01;
      if (i >= 150 && i < 180) t.stop += err * 0.01;
      if (i >= 150) t.min_after_stop = std::min(t.min_after_stop, arm.omega()[1]);
    }
    return t;
  };
  const Transients plain = run(settings(VelocityControlMode::kFfPid));
  const Transients lead = run(with_lead(VelocityControlMode::kFfPid));
  std::printf(
      "integrated |error| [rad] start / stop: without %.4f / %.4f, with %.4f / %.4f; min omega after stop "
      "%.4f\n",
      plain.start, plain.stop, lead.start, lead.stop, lead.min_after_stop);
  EXPECT_LT(lead.start, 0.8 * plain.start);
  EXPECT_LT(lead.stop, 0.8 * plain.stop);
  EXPECT_GT(lead.min_after_stop, -0.02) << "the brake closes the valve, it does not drive the joint back";
}

TEST(JointVelocityClosedLoop, AdaptationLearnsTheSlowerMachine) {
  // Feedforward only, on a plant 15 % slower than its model (and slower still against gravity):
  // the adapted gain moves below 1 and the steady-state error shrinks.
  JointVelocitySettings plain = settings(VelocityControlMode::kFeedforward);
  JointVelocitySettings adapt = plain;
  for (auto& j : adapt.joint) j.adapt.enabled = true;
  const StepFigures a = stick_step(plain);
  const StepFigures b = stick_step(adapt);
  std::printf("ff without / with adaptation: steady-state error %.4f / %.4f rad/s\n", a.steady_state_error,
              b.steady_state_error);
  EXPECT_LT(b.steady_state_error, 0.5 * a.steady_state_error);
}

TEST(JointVelocityClosedLoop, ReversalsTrackInBothDirections) {
  // A square wave +-0.3 rad/s: after each reversal the FF-PID reaches the new direction's speed.
  JointVelocityController c(test_models(), settings(VelocityControlMode::kFfPid));
  SimArm arm(kMid);
  double late_error = 0.0;
  int late_n = 0;
  for (int i = 0; i < 600; ++i) {
    const double target = (i / 150) % 2 == 0 ? 0.3 : -0.3;
    const core::EstimatedState e = arm.estimate();
    const JointVelocityResult r = c.update(demand(0, target, 0), e.theta, e.omega, 0.01);
    arm.step(r.duty, 0.01);
    if (i % 150 > 100) {
      late_error += std::abs(arm.omega()[1] - target);
      ++late_n;
    }
  }
  // Mean |error| over the last half second of each 1.5 s half-wave.
  EXPECT_LT(late_error / late_n, 0.02);
}

// ---- low speed: the learnt dead-zone edge and the hysteresis inverse (DeadZoneEdge) ----------

JointVelocitySettings with_edge(double gain, double hysteresis) {
  JointVelocitySettings s = settings(VelocityControlMode::kFfPid);
  for (auto& j : s.joint) {
    j.edge.gain_per_s = gain;
    j.edge.hysteresis = hysteresis;
  }
  return s;
}

TEST(JointVelocityController, TheHysteresisInverseLandsThePilotOnTheDutyAndKeepsAStopZero) {
  // The valve's play of width h: a duty away from the pilot is sent h/2 beyond it; a duty the
  // pilot already sits at is sent as it is; zero demand is exactly zero duty.
  JointVelocityController plain(test_models(), settings(VelocityControlMode::kFfPid));
  JointVelocityController c(test_models(), with_edge(0.0, 0.04));
  const JointVelocityResult a = plain.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  const JointVelocityResult b = c.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_NEAR(b.duty[1], a.duty[1] + 0.02, 1e-12) << "opening from the centre: h/2 beyond";
  const JointVelocityResult b2 = c.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  const JointVelocityResult a2 = plain.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_NEAR(b2.duty[1], a2.duty[1], 1e-12) << "the same duty again: the pilot is already there";
  // Slower: the duty falls, so the correction turns: h/2 below the new duty.
  const JointVelocityResult a3 = plain.update(demand(0, 0.1, 0), kMid, demand(0, 0.1, 0), 0.01);
  const JointVelocityResult b3 = c.update(demand(0, 0.1, 0), kMid, demand(0, 0.1, 0), 0.01);
  ASSERT_GT(a3.duty[1], 0.0);
  EXPECT_NEAR(b3.duty[1], a3.duty[1] - 0.02, 1e-12);
  const JointVelocityResult b4 = c.update(demand(0, 0, 0), kMid, demand(0, 0.1, 0), 0.01);
  EXPECT_EQ(b4.duty[1], 0.0);
  // FF and PID alone stay the paper's: no correction.
  JointVelocitySettings ff = with_edge(0.0, 0.04);
  ff.mode = VelocityControlMode::kFeedforward;
  JointVelocityController f(test_models(), ff);
  const JointVelocityResult rf = f.update(demand(0, 0.3, 0), kMid, demand(0, 0.3, 0), 0.01);
  EXPECT_DOUBLE_EQ(rf.duty[1], test_models()[1].feedforward_duty(kMid[1], 0.3));
}

TEST(JointVelocityController, ThePlayInverseOffSendsThePlainDutyWhileItsPilotFollowsThePlay) {
  // Off (ModeManager: Cartesian teleop), the duty goes out as the stage computed it; the model
  // pilot still follows the valve's play, so switched on again the inverse corrects from where the
  // pilot really is: after 0.3 then 0.1 rad/s sent plain, the pilot sits h/2 above the 0.1 duty,
  // and the next 0.1 is sent h/2 below it (a pilot left at the centre would send it h/2 above).
  JointVelocityController plain(test_models(), settings(VelocityControlMode::kFfPid));
  JointVelocityController c(test_models(), with_edge(0.0, 0.04));
  c.set_play_inverse(false);
  for (double w : {0.3, 0.3, 0.1}) {
    const JointVelocityResult a = plain.update(demand(0, w, 0), kMid, demand(0, w, 0), 0.01);
    const JointVelocityResult b = c.update(demand(0, w, 0), kMid, demand(0, w, 0), 0.01);
    EXPECT_DOUBLE_EQ(b.duty[1], a.duty[1]) << "plain duty at " << w << " rad/s";
  }
  c.set_play_inverse(true);
  const JointVelocityResult a = plain.update(demand(0, 0.1, 0), kMid, demand(0, 0.1, 0), 0.01);
  const JointVelocityResult b = c.update(demand(0, 0.1, 0), kMid, demand(0, 0.1, 0), 0.01);
  ASSERT_GT(a.duty[1], 0.04);
  EXPECT_NEAR(b.duty[1], a.duty[1] - 0.02, 1e-12);
}

TEST(JointVelocityController, ADirectionChangeCrossesTheDeadZoneWithoutAKick) {
  // +0.2 -> -0.2 rad/s with the hysteresis inverse on: the first duty of the new direction is the
  // new direction's feedforward plus h/2 (the play), no proportional or integral kick from the
  // old direction's error.
  JointVelocityController c(test_models(), with_edge(0.0, 0.04));
  for (int i = 0; i < 50; ++i) (void)c.update(demand(0, 0.2, 0), kMid, demand(0, 0.15, 0), 0.01);
  const JointVelocityResult r = c.update(demand(0, -0.2, 0), kMid, demand(0, 0.15, 0), 0.01);
  EXPECT_NEAR(r.duty[1], r.feedforward[1] + r.feedback[1] - 0.02, 1e-12);
  // One integral step of the new error (ki 10, (-0.2 - 0.15) / |omega_m|, 10 ms) and nothing of
  // the old: the corrected demand is -0.2 + 10 * -0.35 * 0.01 rad/s (|omega_m| cancels).
  EXPECT_NEAR(r.feedforward[1] + r.feedback[1], test_models()[1].feedforward_duty(kMid[1], -0.235), 1e-9);
  EXPECT_LT(r.duty[1], -test_models()[1].negative.deadzone) << "straight across the dead zone";
}

TEST(JointVelocityController, TheLearntEdgeIsKeptAcrossStopsAndBounded) {
  // A joint running faster than demanded at the edge lowers the edge, within the band; a stop and
  // a restart keep it (the integrator is cleared, the edge is the valve's); reset_adaptation clears it.
  JointVelocitySettings s = with_edge(5.0, 0.0);
  s.joint[1].edge.band = 0.03;
  s.joint[1].pid.kp = s.joint[1].pid.ki = 0.0;  // the edge alone (the PID would close the valve)
  JointVelocityController c(test_models(), s);
  for (int i = 0; i < 300; ++i) (void)c.update(demand(0, 0.02, 0), kMid, demand(0, 0.06, 0), 0.01);
  EXPECT_DOUBLE_EQ(c.edge_offset(1, +1), -0.03) << "too fast at the edge: lowered to the band";
  EXPECT_EQ(c.edge_offset(1, -1), 0.0) << "the other direction's edge is its own";
  (void)c.update(demand(0, 0, 0), kMid, demand(0, 0, 0), 0.01);
  const JointVelocityResult r = c.update(demand(0, 0.02, 0), kMid, demand(0, 0, 0), 0.01);
  EXPECT_DOUBLE_EQ(c.edge_offset(1, +1), -0.03);
  EXPECT_NEAR(r.feedforward[1], test_models()[1].feedforward_duty(kMid[1], 0.02) - 0.03, 0.002)
      << "the feedforward starts at the learnt edge";
  // Not learnt at speed: a fast demand leaves the edge alone.
  JointVelocityController fast(test_models(), s);
  for (int i = 0; i < 300; ++i) (void)fast.update(demand(0, 0.5, 0), kMid, demand(0, 0.6, 0), 0.01);
  EXPECT_EQ(fast.edge_offset(1, +1), 0.0);
  c.reset_adaptation();
  EXPECT_EQ(c.edge_offset(1, +1), 0.0);
}

TEST(JointVelocityController, EdgeAndHysteresisKeepTheBumplessTakeOver) {
  JointVelocitySettings s = with_edge(5.0, 0.04);
  s.joint[1].pid.kp = s.joint[1].pid.ki = 0.0;
  JointVelocityController c(test_models(), s);
  for (int i = 0; i < 300; ++i) (void)c.update(demand(0, 0.02, 0), kMid, demand(0, 0.06, 0), 0.01);
  ASSERT_LT(c.edge_offset(1, +1), 0.0);
  c.bumpless(1, 0.35, kMid[1], 0.05);
  const JointVelocityResult r = c.update(demand(0, 0.05, 0), kMid, demand(0, 0.05, 0), 0.01);
  EXPECT_NEAR(r.duty[1], 0.35, 1e-9);
}

TEST(JointVelocityController, PidAloneUsesItsOwnGains) {
  // PID alone has its own gains (the paper's plain PID: normalised error -> duty); unset, the
  // FF-PID's, as files from before behave.
  JointVelocitySettings s = settings(VelocityControlMode::kPid);
  JointVelocityController shared(test_models(), s);
  s.joint[1].pid_only = {0.0, 20.0, 0.0, -1.0, 1.0, core::AntiWindup::kConditionalIntegration, 0.0};
  JointVelocityController own(test_models(), s);
  const JointVelocityResult a = shared.update(demand(0, 0.3, 0), kMid, demand(0, 0, 0), 0.01);
  const JointVelocityResult b = own.update(demand(0, 0.3, 0), kMid, demand(0, 0, 0), 0.01);
  const double e_n = 0.3 / std::abs(test_models()[1].omega_m(kMid[1], 1.0));
  EXPECT_NEAR(a.duty[1], 10.0 * e_n * 0.01, 1e-12) << "the default JointVelocityGains::pid, ki 10";
  EXPECT_NEAR(b.duty[1], 20.0 * e_n * 0.01, 1e-12) << "pid_only's ki 20";
  EXPECT_EQ(b.feedforward[1], 0.0) << "no feedforward smuggled in";
  // The FF-PID ignores pid_only.
  s.mode = VelocityControlMode::kFfPid;
  JointVelocitySettings t = settings(VelocityControlMode::kFfPid);
  JointVelocityController x(test_models(), s), y(test_models(), t);
  EXPECT_EQ(x.update(demand(0, 0.3, 0), kMid, demand(0, 0.1, 0), 0.01).duty[1],
            y.update(demand(0, 0.3, 0), kMid, demand(0, 0.1, 0), 0.01).duty[1]);
  // The plain PID's bumpless take-over is not cut by the FF-PID's +-0.5 clamp.
  JointVelocitySettings u = settings(VelocityControlMode::kPid);
  u.joint[1].pid_only = {0.5, 5.0, 0.0, -1.0, 1.0, core::AntiWindup::kConditionalIntegration, 0.0};
  JointVelocityController z(test_models(), u);
  z.bumpless(1, 0.8, kMid[1], 0.5);
  EXPECT_NEAR(z.update(demand(0, 0.5, 0), kMid, demand(0, 0.5, 0), 0.01).duty[1], 0.8, 1e-9);
}

TEST(JointVelocityController, EdgeAndPidOnlySettingsAreValidated) {
  JointVelocitySettings s = with_edge(1.0, 0.04);
  EXPECT_EQ(validate(s), nullptr);
  s.joint[0].edge.band = 0.6;
  EXPECT_NE(validate(s), nullptr);
  s = with_edge(-1.0, 0.0);
  EXPECT_NE(validate(s), nullptr);
  s = with_edge(1.0, 0.3);
  EXPECT_NE(validate(s), nullptr);
  s = with_edge(1.0, 0.0);
  s.joint[2].edge.max_fraction = 0.0;
  EXPECT_NE(validate(s), nullptr);
  s = settings(VelocityControlMode::kPid);
  s.joint[1].pid_only.output_min = 0.2;  // the clamp must contain 0
  EXPECT_NE(validate(s), nullptr);
}

TEST(JointVelocityClosedLoop, ALowSpeedDemandCreepsInsteadOfStickingAndSlipping) {
  // A slow demand wandering between 0.005 and 0.035 rad/s (line tracking's boom) for 8 s, with the
  // boom's weak machine-file gains (kp 0.1, ki 1), on the simulated valve whose dead zone is 0.03
  // below the model's (the fitted edge already runs the joint too fast) and whose spool has
  // +-0.03 of backlash (each turn of the duty crosses 0.06 doing nothing). With the learnt edge
  // and the hysteresis inverse the mean |error| falls and the joint keeps moving forward.
  auto run = [](const JointVelocitySettings& base) {
    JointVelocitySettings s = base;
    s.joint[1].pid.kp = 0.1;
    s.joint[1].pid.ki = 1.0;
    JointVelocityController c(test_models(), s);
    std::array<testing::SimJointParams, 3> p{};
    for (auto& q : p) {
      q.gravity = 0.0;
      q.gain = 1.0;
      q.deadzone = 0.17;
    }
    SimArm arm(kMid, p);
    double err = 0.0;
    int n = 0;
    for (int i = 0; i < 800; ++i) {
      const double t = i * 0.01;
      const double wd = 0.02 + 0.015 * std::sin(2.0 * M_PI * t / 2.0);
      const core::EstimatedState e = arm.estimate();
      const JointVelocityResult r = c.update(demand(0, wd, 0), e.theta, e.omega, 0.01);
      arm.step(r.duty, 0.01);
      if (i >= 200) {
        err += std::abs(arm.omega()[1] - wd);
        ++n;
      }
    }
    return err / n;
  };
  const double plain = run(settings(VelocityControlMode::kFfPid));
  const double edge = run(with_edge(1.0, 0.06));
  std::printf("0.005-0.035 rad/s: mean |error| without / with edge and hysteresis %.4f / %.4f rad/s\n", plain,
              edge);
  EXPECT_LT(edge, 0.7 * plain);
}

// ---- low speed: the dither at the dead-zone edge (EdgeDither) -------------------------------

// The test models' dead zone 0.2 with margin 0.04 and off_margin 0.08, as the controller sums them.
constexpr double kOn = 0.2 + 0.04;
constexpr double kOff = 0.2 - 0.08;

JointVelocitySettings with_dither(double margin, double off_margin, double min_on_s = 0.0) {
  JointVelocitySettings s = settings(VelocityControlMode::kFfPid);
  for (auto& j : s.joint) j.dither = {margin, off_margin, min_on_s};
  return s;
}

TEST(JointVelocityController, TheDitherPulsesBetweenItsTwoLevelsAtTheDemandedDensity) {
  // Stick, model dead zone 0.2: on-level 0.24, off-level 0.12. A demand of 0.3 times the
  // on-level's model speed is on 30 % of the cycles, the first at once; no other duty is sent,
  // and nothing beyond the on-level whatever the PID asks (bounded amplitude).
  const core::JointModels m = test_models();
  JointVelocitySettings s = with_dither(0.04, 0.08);
  s.joint[1].pid.kp = s.joint[1].pid.ki = 0.0;  // the feedforward's density alone
  JointVelocityController c(m, s);
  const double w_on = m[1].velocity(kMid[1], kOn);
  ASSERT_GT(w_on, 0.0);
  int on = 0;
  for (int i = 0; i < 100; ++i) {
    const JointVelocityResult r = c.update(demand(0, 0.3 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
    if (i == 0) {
      EXPECT_DOUBLE_EQ(r.duty[1], kOff) << "a start: half a pulse period (1 / 0.6 cycles) first";
    }
    if (i == 1) {
      EXPECT_DOUBLE_EQ(r.duty[1], kOn);
    }
    EXPECT_TRUE(r.duty[1] == kOn || r.duty[1] == kOff) << r.duty[1];
    EXPECT_NEAR(r.dither[1], 0.3, 1e-12);
    on += r.duty[1] == kOn ? 1 : 0;
  }
  EXPECT_NEAR(on, 30, 1);
  // With the PID pushing (the joint reads standing still), the density rises, never the level.
  JointVelocityController p(m, with_dither(0.04, 0.08));
  double largest = 0.0;
  for (int i = 0; i < 100; ++i) {
    const JointVelocityResult r = p.update(demand(0, 0.3 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
    if (r.dither[1] > 0.0) largest = std::max(largest, r.duty[1]);
  }
  EXPECT_DOUBLE_EQ(largest, kOn);
  // Just above the on-level's speed the continuous duty takes over at (nearly) the same duty.
  JointVelocityController q(m, s);
  const JointVelocityResult r = q.update(demand(0, 1.001 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
  EXPECT_EQ(r.dither[1], 0.0);
  EXPECT_NEAR(r.duty[1], kOn, 0.002);
}

TEST(JointVelocityController, TheDitherStopsAtZeroDutyAndReversesFromTheOtherSide) {
  const core::JointModels m = test_models();
  JointVelocitySettings s = with_dither(0.04, 0.08);
  s.joint[1].pid.kp = s.joint[1].pid.ki = 0.0;  // the feedforward's density alone
  JointVelocityController c(m, s);
  const double w_on = m[1].velocity(kMid[1], kOn);
  for (int i = 0; i < 37; ++i) (void)c.update(demand(0, 0.4 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
  // A stop: exactly zero duty, at once, whatever phase the pulses were in.
  const JointVelocityResult stop = c.update(demand(0, 0, 0), kMid, demand(0, 0.01, 0), 0.01);
  EXPECT_EQ(stop.duty[1], 0.0);
  EXPECT_EQ(stop.dither[1], 0.0);
  // A slow demand the other way: only the other side's levels (its dead zone 0.2), the first
  // pulse after half a pulse period (density 0.2: the third cycle).
  const double w_on_neg = std::abs(m[1].velocity(kMid[1], -kOn));
  for (int i = 0; i < 3; ++i) {
    const JointVelocityResult back = c.update(demand(0, -0.2 * w_on_neg, 0), kMid, demand(0, 0, 0), 0.01);
    EXPECT_DOUBLE_EQ(back.duty[1], i < 2 ? -kOff : -kOn) << i;
  }
  for (int i = 0; i < 50; ++i) {
    const JointVelocityResult r = c.update(demand(0, -0.2 * w_on_neg, 0), kMid, demand(0, 0, 0), 0.01);
    EXPECT_TRUE(r.duty[1] == -kOn || r.duty[1] == -kOff) << r.duty[1];
  }
  // A direct reversal (no stop between): at once the new side's levels, never the old side's.
  for (int i = 0; i < 3; ++i) {
    const JointVelocityResult rev = c.update(demand(0, 0.2 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
    EXPECT_DOUBLE_EQ(rev.duty[1], i < 2 ? kOff : kOn) << i;
  }
  // A tiny demand whose sign flips every cycle (a position loop at rest on its path) fires nothing.
  for (int i = 0; i < 20; ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    const JointVelocityResult r = c.update(demand(0, sign * 0.1 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
    EXPECT_DOUBLE_EQ(std::abs(r.duty[1]), kOff) << i;
  }
  // Off (margin 0): the plain FF-PID, never a duty inside the dead zone.
  JointVelocityController off(m, settings(VelocityControlMode::kFfPid));
  const JointVelocityResult r0 = off.update(demand(0, 0.2 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
  EXPECT_EQ(r0.dither[1], 0.0);
  EXPECT_GE(r0.duty[1], 0.2);
}

TEST(JointVelocityController, TheDitherHoldsItsShortestPulseAndValidates) {
  // min_on_s 0.03 at 10 ms: pulses of three cycles, density kept (0.25 -> 3 on, 9 off), the
  // first after half a pulse period.
  const core::JointModels m = test_models();
  JointVelocitySettings s = with_dither(0.04, 1.0, 0.03);
  s.joint[1].pid.kp = s.joint[1].pid.ki = 0.0;
  JointVelocityController c(m, s);
  const double w_on = m[1].velocity(kMid[1], kOn);
  std::string seq;
  for (int i = 0; i < 24; ++i) {
    const JointVelocityResult r = c.update(demand(0, 0.25 * w_on, 0), kMid, demand(0, 0, 0), 0.01);
    seq += r.duty[1] == kOn ? '1' : (r.duty[1] == 0.0 ? '0' : '?');
  }
  EXPECT_EQ(seq, "000001110000000001110000") << "off_margin >= the dead zone: the off-level is zero";
  JointVelocitySettings bad = with_dither(0.5, 0.08);
  EXPECT_NE(validate(bad), nullptr);
  bad = with_dither(0.04, -0.1);
  EXPECT_NE(validate(bad), nullptr);
  bad = with_dither(0.04, 0.08, 0.6);
  EXPECT_NE(validate(bad), nullptr);
  bad = with_dither(std::numeric_limits<double>::quiet_NaN(), 0.08);
  EXPECT_NE(validate(bad), nullptr);
  EXPECT_EQ(validate(with_dither(0.04, 0.08, 0.02)), nullptr);
}

TEST(JointVelocityClosedLoop, TheDitherLowersTheSpeedErrorOfASlowDemandOnAnOverlappedSpool) {
  // The simulated spool has its dead zone behind its lag (an overlapped spool: each pulse must
  // carry the spool across the overlap) and 0.03 of backlash; its dead zone is 0.03 below the
  // model's, so the fitted edge already runs the joint too fast. A slow demand (0.005-0.035 rad/s)
  // with the boom's weak gains: the mean speed error is lower with the dither than without (where
  // the joint can only stick and slip). Measured: 0.0088 -> 0.0067 rad/s, but the largest angle
  // drift from the demand's integral grows (0.018 -> 0.024 rad): on a spool whose overlap lies
  // behind its lag the pulses move the mean spool only slowly through the edge.
  auto run = [](const JointVelocitySettings& base, double* mean_err) {
    JointVelocitySettings s = base;
    s.joint[1].pid.kp = 0.1;
    s.joint[1].pid.ki = 1.0;
    JointVelocityController c(test_models(), s);
    std::array<testing::SimJointParams, 3> p{};
    for (auto& q : p) {
      q.gravity = 0.0;
      q.gain = 1.0;
      q.deadzone = 0.17;
    }
    SimArm arm(kMid, p);
    double target = kMid[1], worst = 0.0, err = 0.0;
    int n = 0;
    for (int i = 0; i < 800; ++i) {
      const double t = i * 0.01;
      const double wd = 0.02 + 0.015 * std::sin(2.0 * M_PI * t / 2.0);
      const core::EstimatedState e = arm.estimate();
      const JointVelocityResult r = c.update(demand(0, wd, 0), e.theta, e.omega, 0.01);
      arm.step(r.duty, 0.01);
      target += wd * 0.01;
      if (i >= 200) {
        err += std::abs(arm.omega()[1] - wd);
        ++n;
      }
      worst = std::max(worst, std::abs(arm.estimate().theta[1] - target));
    }
    *mean_err = err / n;
    return worst;
  };
  double e_plain = 0.0, e_dither = 0.0;
  const double plain = run(settings(VelocityControlMode::kFfPid), &e_plain);
  const double dither = run(with_dither(0.04, 0.08), &e_dither);
  std::printf(
      "0.005-0.035 rad/s: mean |omega error| without / with the dither %.4f / %.4f rad/s; largest "
      "angle drift %.4f / %.4f rad\n",
      e_plain, e_dither, plain, dither);
  EXPECT_LT(e_dither, 0.85 * e_plain);
}

}  // namespace
}  // namespace exc::control
