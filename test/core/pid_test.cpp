// PID in positional and incremental (Eq. 11) form: one behaviour per TEST.
#include "exc/core/pid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace exc::core {
namespace {

constexpr double kDt = 0.01;

PidGains gains(double kp, double ki, double kd, AntiWindup aw = AntiWindup::kConditionalIntegration) {
  PidGains g;
  g.kp = kp;
  g.ki = ki;
  g.kd = kd;
  g.anti_windup = aw;
  return g;
}

// A first-order plant y' = (u - y) / tau, used to see windup as overshoot after saturation.
struct Lag {
  double y = 0.0;
  double step(double u, double dt, double tau = 0.1) { return y += (u - y) * dt / tau; }
};

TEST(PidValidate, RefusesNegativeGainsAndEmptyOutputRange) {
  EXPECT_EQ(validate(gains(1, 1, 0)), nullptr);
  EXPECT_NE(validate(gains(-1, 0, 0)), nullptr);
  EXPECT_NE(validate(gains(0, std::nan(""), 0)), nullptr);
  PidGains g = gains(1, 0, 0);
  g.output_min = 1.0;
  g.output_max = 1.0;
  EXPECT_NE(validate(g), nullptr);
  Pid pid(gains(1, 0, 0));
  EXPECT_FALSE(pid.set_gains(g));
  EXPECT_EQ(pid.gains().output_max, 1.0);
  EXPECT_EQ(pid.gains().output_min, -1.0);
}

TEST(Pid, ProportionalOnlyIsGainTimesError) {
  Pid pid(gains(0.4, 0, 0));
  EXPECT_DOUBLE_EQ(pid.update(0.5, kDt), 0.2);
  EXPECT_DOUBLE_EQ(pid.update(-1.0, kDt), -0.4);
}

TEST(Pid, IntegralAccumulatesKiTimesErrorTimesDt) {
  Pid pid(gains(0, 2.0, 0));
  double u = 0.0;
  for (int k = 0; k < 10; ++k) u = pid.update(0.1, kDt);
  EXPECT_NEAR(u, 2.0 * 0.1 * 10 * kDt, 1e-12);
  EXPECT_NEAR(pid.integral(), u, 1e-12);
}

TEST(Pid, DerivativeIsZeroOnFirstUpdateThenRateOfError) {
  Pid pid(gains(0, 0, 0.01));
  EXPECT_EQ(pid.update(0.3, kDt), 0.0);  // no kick from the unknown previous error
  EXPECT_NEAR(pid.update(0.5, kDt), 0.01 * 0.2 / kDt, 1e-12);
}

TEST(Pid, OutputIsClampedToLimits) {
  PidGains g = gains(10, 0, 0);
  g.output_min = -0.3;
  g.output_max = 0.5;
  Pid pid(g);
  EXPECT_EQ(pid.update(1.0, kDt), 0.5);
  EXPECT_EQ(pid.update(-1.0, kDt), -0.3);
}

TEST(Pid, WithoutAntiWindupTheIntegralGrowsWhileSaturated) {
  Pid pid(gains(1, 5, 0, AntiWindup::kNone));
  for (int k = 0; k < 200; ++k) (void)pid.update(2.0, kDt);
  EXPECT_NEAR(pid.integral(), 5 * 2.0 * 200 * kDt, 1e-9);  // 20, far beyond the output limit 1
  EXPECT_EQ(pid.output(), 1.0);
}

TEST(Pid, ConditionalIntegrationFreezesTheIntegralWhileSaturatedInTheErrorDirection) {
  Pid pid(gains(1, 5, 0, AntiWindup::kConditionalIntegration));
  for (int k = 0; k < 200; ++k) (void)pid.update(2.0, kDt);
  EXPECT_LE(pid.integral(), 1e-12);  // P alone saturates (2 > 1), so it never integrated
  // An error of the other sign still integrates at once.
  (void)pid.update(-0.1, kDt);
  EXPECT_NEAR(pid.integral(), -5 * 0.1 * kDt, 1e-12);
}

TEST(Pid, BackCalculationBoundsTheIntegralWhileSaturated) {
  PidGains g = gains(0.5, 5, 0, AntiWindup::kBackCalculation);
  g.tracking_gain = 20.0;
  Pid pid(g);
  for (int k = 0; k < 500; ++k) (void)pid.update(1.5, kDt);
  // Steady state: ki e = kb (u_unsat - u_sat), u_unsat = kp e + I + ki e dt (this step's
  // integration is in u_unsat) -> I = u_max - kp e + ki e / kb - ki e dt; without the correction
  // it would be 5 * 1.5 * 5 s = 37.5.
  EXPECT_NEAR(pid.integral(), 1.0 - 0.5 * 1.5 + 5 * 1.5 / 20.0 - 5 * 1.5 * kDt, 1e-9);
}

TEST(Pid, AntiWindupLetsTheLoopRecoverAfterSaturation) {
  // 3 s at an unreachable set-point (the output saturates), then a reachable one: the mean error
  // over the last 5 s shows whether the integral wound up.
  auto late_error = [](AntiWindup aw) {
    PidGains g = gains(0.5, 4.0, 0, aw);
    g.output_max = 0.8;
    Pid pid(g);
    Lag plant;
    double sum = 0.0;
    for (int k = 0; k < 1000; ++k) {
      const double target = k < 300 ? 2.0 : 0.7;
      plant.step(pid.update(target - plant.y, kDt), kDt);
      if (k >= 500) sum += std::abs(plant.y - 0.7);
    }
    return sum / 500.0;
  };
  EXPECT_GT(late_error(AntiWindup::kNone), 0.05);  // still pinned at the limit
  EXPECT_LT(late_error(AntiWindup::kConditionalIntegration), 0.005);
  EXPECT_LT(late_error(AntiWindup::kBackCalculation), 0.005);
}

TEST(Pid, ResetClearsIntegralHistoryAndOutput) {
  Pid pid(gains(1, 1, 0.01));
  (void)pid.update(0.5, kDt);
  (void)pid.update(0.6, kDt);
  pid.reset();
  EXPECT_EQ(pid.output(), 0.0);
  EXPECT_EQ(pid.integral(), 0.0);
  EXPECT_NEAR(pid.update(0.2, kDt), 0.2 + 0.2 * kDt, 1e-12);  // no derivative kick after reset
}

TEST(Pid, BadInputChangesNothing) {
  Pid pid(gains(1, 1, 0));
  const double u = pid.update(0.3, kDt);
  EXPECT_EQ(pid.update(std::numeric_limits<double>::quiet_NaN(), kDt), u);
  EXPECT_FALSE(pid.update_ok());
  EXPECT_EQ(pid.update(0.3, 0.0), u);
  EXPECT_EQ(pid.update(0.3, -kDt), u);
  EXPECT_EQ(pid.integral(), 0.3 * kDt);
  (void)pid.update(0.3, kDt);
  EXPECT_TRUE(pid.update_ok());
}

TEST(IncrementalPid, ConstantErrorRampsAtKiTimesErrorWithNoProportionalKick) {
  IncrementalPid pid(gains(0.5, 2.0, 0));
  // First update: du = kp (e - e) + ki e dt.
  EXPECT_NEAR(pid.update(0.1, kDt), 2.0 * 0.1 * kDt, 1e-12);
  EXPECT_NEAR(pid.update(0.1, kDt), 2 * 2.0 * 0.1 * kDt, 1e-12);
}

TEST(IncrementalPid, EqualsPositionalFormWhileUnsaturated) {
  // Eq. (11): the running sum of increments is the positional PID (less its first-sample P and D).
  PidGains g = gains(0.3, 1.5, 0.002, AntiWindup::kNone);
  IncrementalPid inc(g);
  Pid pos(g);
  const double e0 = 0.2;
  (void)inc.update(e0, kDt);
  (void)pos.update(e0, kDt);
  for (int k = 1; k < 100; ++k) {
    const double e = 0.2 * std::sin(0.1 * k);
    const double ui = inc.update(e, kDt);
    const double up = pos.update(e, kDt);
    // The incremental form misses the first sample's P term kp e0 (no kick); D terms agree after
    // two samples except for the first difference, which positional dropped as well.
    EXPECT_NEAR(ui, up - g.kp * e0, 1e-9) << "k " << k;
  }
}

TEST(IncrementalPid, ProportionalIncrementFollowsErrorChange) {
  IncrementalPid pid(gains(0.5, 0, 0));
  (void)pid.update(0.1, kDt);
  EXPECT_NEAR(pid.update(0.3, kDt), 0.5 * 0.2, 1e-12);
  EXPECT_NEAR(pid.update(0.3, kDt), 0.5 * 0.2, 1e-12);  // no change in error: no change in output
}

TEST(IncrementalPid, WithoutAntiWindupTheAccumulatorWindsUp) {
  IncrementalPid pid(gains(0, 5.0, 0, AntiWindup::kNone));
  for (int k = 0; k < 200; ++k) (void)pid.update(1.0, kDt);
  EXPECT_NEAR(pid.accumulator(), 10.0, 1e-9);
  EXPECT_EQ(pid.output(), 1.0);
  // It then takes a long reversed error to come back off the limit.
  (void)pid.update(-1.0, kDt);
  EXPECT_EQ(pid.output(), 1.0);
}

TEST(IncrementalPid, BackCalculationKeepsTheAccumulatorAtTheLimit) {
  IncrementalPid pid(gains(0, 5.0, 0, AntiWindup::kBackCalculation));
  for (int k = 0; k < 200; ++k) (void)pid.update(1.0, kDt);
  EXPECT_EQ(pid.accumulator(), 1.0);
  EXPECT_LT(pid.update(-1.0, kDt), 1.0);  // comes off the limit at the first reversed error
}

TEST(IncrementalPid, ConditionalIntegrationClampsAtTheLimitThenFreezesTheIntegral) {
  PidGains g = gains(0.5, 5.0, 0, AntiWindup::kConditionalIntegration);
  IncrementalPid pid(g);
  pid.reset_to(0.99);
  // du = kp (0.5 - 0.5) + ki 0.5 dt = 0.025 crosses the limit 1: clamped to it, reached exactly
  // (dropping the crossing step would leave the output short of the limit for good).
  EXPECT_EQ(pid.update(0.5, kDt), 1.0);
  // At the limit a further push integrates nothing: the proportional decrease alone is applied.
  EXPECT_NEAR(pid.update(0.3, kDt), 1.0 + 0.5 * (0.3 - 0.5), 1e-12);
  // Off the limit, a negative error integrates at once.
  EXPECT_NEAR(pid.update(-0.5, kDt), 0.9 + 0.5 * (-0.5 - 0.3) - 5.0 * 0.5 * kDt, 1e-12);
  // A proportional increment is applied even when the integral one would cross (and clamped).
  EXPECT_EQ(pid.update(1.5, kDt), 1.0);
}

TEST(IncrementalPid, ResetToStartsFromAGivenOutputClamped) {
  IncrementalPid pid(gains(0, 1.0, 0));
  pid.reset_to(0.4);
  EXPECT_EQ(pid.output(), 0.4);
  EXPECT_NEAR(pid.update(0.5, kDt), 0.4 + 0.5 * kDt, 1e-12);
  pid.reset_to(7.0);
  EXPECT_EQ(pid.output(), 1.0);
  pid.reset();
  EXPECT_EQ(pid.output(), 0.0);
}

TEST(IncrementalPid, BadInputChangesNothing) {
  IncrementalPid pid(gains(0.2, 1.0, 0));
  const double u = pid.update(0.3, kDt);
  EXPECT_EQ(pid.update(std::numeric_limits<double>::infinity(), kDt), u);
  EXPECT_FALSE(pid.update_ok());
  EXPECT_EQ(pid.update(0.3, std::nan("")), u);
  EXPECT_NEAR(pid.update(0.3, kDt), u + 0.3 * kDt, 1e-12);  // history untouched by the bad calls
}

TEST(AntiWindupNames, AreHuman) {
  EXPECT_STREQ(to_string(AntiWindup::kBackCalculation), "back-calculation");
  EXPECT_STREQ(to_string(AntiWindup::kConditionalIntegration), "conditional integration");
}

}  // namespace
}  // namespace exc::core
