// The estimator against a known motion: Eq. (1) angles, velocities from the slope fit, health.
#include "exc/core/estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace exc::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

EstimatorConfig config() {
  EstimatorConfig c;
  c.arm.l1_m = 5.7;
  c.arm.l2_m = 2.925;
  c.arm.alpha1_rad = 0.03;
  c.arm.alpha2_rad = -0.02;
  c.arm.alpha3_rad = 0.05;
  return c;
}

JointVector motion(double t) {
  return {0.2 + 0.3 * t, 1.6 - 0.2 * t, 0.9 + 0.5 * t};
}

// Feeds all four sensors of the exact motion, each on its own phase, up to time t_end.
void feed(Estimator& e, const EstimatorConfig& c, double t_end,
          std::array<bool, 3> moving = {true, true, true}) {
  for (int k = 0; k * 10 <= static_cast<int>(t_end * 1000); ++k) {
    for (int s = 0; s < 4; ++s) {
      const double t = k * 0.01 + s * 0.0023;
      const SensorAngles phi = sensors_from_joint_angles(c.arm, motion(t), 0.01);
      e.add_sample(static_cast<Sensor>(s), {phi[s], static_cast<std::int64_t>(t * 1e9), false});
    }
    e.update(static_cast<std::int64_t>((k * 0.01 + 0.009) * 1e9), moving);
  }
}

TEST(Estimator, NeverSeenUntilFramesArrive) {
  Estimator e(config());
  const EstimatedState& s = e.update(0, {false, false, false});
  EXPECT_FALSE(s.valid);
  for (SensorHealth h : s.health) EXPECT_EQ(h, SensorHealth::kNeverSeen);
}

// A sensor never heard has no age and no angle: what depends on it is NaN, not a made-up pose
// (the zero angle it used to stand in for gave theta = [0 pi 0] on a bus with no frames).
TEST(Estimator, ANeverHeardSensorHasNoAgeAndTheAnglesItFeedsAreUnknown) {
  Estimator e(config());
  const EstimatedState& none = e.update(0, {false, false, false});
  for (std::int64_t age : none.sample_age_ns) EXPECT_EQ(age, kNeverHeardNs);
  EXPECT_FALSE(none.theta.array().isFinite().any());
  EXPECT_FALSE(none.pose.bucket_tip_m.allFinite());
  // Boom, stick and cab heard, the bucket not: theta_1 and theta_2 are known, theta_3 is not.
  for (int k = 1; k <= 3; ++k) {
    const std::int64_t t = k * 10'000'000;
    e.add_sample(kBoomSensor, {0.3, t, false, t});
    e.add_sample(kStickSensor, {1.2, t, false, t});
    e.add_sample(kCabSensor, {0.0, t, false, t});
  }
  const EstimatedState& s = e.update(30'000'000, {false, false, false});
  EXPECT_FALSE(s.valid);
  EXPECT_EQ(s.health[kBucketSensor], SensorHealth::kNeverSeen);
  EXPECT_EQ(s.sample_age_ns[kBucketSensor], kNeverHeardNs);
  EXPECT_EQ(s.sample_age_ns[kBoomSensor], 0);
  EXPECT_TRUE(std::isfinite(s.theta[0]));
  EXPECT_TRUE(std::isfinite(s.theta[1]));
  EXPECT_TRUE(std::isnan(s.theta[2]));
  EXPECT_TRUE(s.pose.stick_end_m.allFinite());  // Eq. (2) to the stick end needs theta_1, theta_2 only
  EXPECT_FALSE(s.pose.bucket_tip_m.allFinite());
}

TEST(Estimator, TracksARampWithTheRightVelocities) {
  const EstimatorConfig c = config();
  Estimator e(c);
  feed(e, c, 1.0);
  const EstimatedState& s = e.state();
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.omega[0], 0.3, 1e-6);
  EXPECT_NEAR(s.omega[1], -0.2, 1e-6);
  EXPECT_NEAR(s.omega[2], 0.5, 1e-6);
  // Angles are each sensor's fit at its newest sample: within one period of motion of the truth.
  EXPECT_NEAR(s.theta[0], motion(1.0)[0], 0.3 * 0.011);
  EXPECT_TRUE(s.pose.stick_end_m.allFinite());
}

TEST(Estimator, StaleSensorIsReportedAfterTwoAndAHalfPeriods) {
  const EstimatorConfig c = config();
  Estimator e(c);
  feed(e, c, 0.5);
  ASSERT_TRUE(e.state().valid);
  const std::int64_t last = static_cast<std::int64_t>(0.509 * 1e9);
  EXPECT_EQ(e.update(last + 20 * kMs, {true, true, true}).health[kBoomSensor], SensorHealth::kStale);
  EXPECT_FALSE(e.state().valid);
}

TEST(Estimator, JumpAndErrorAreReported) {
  const EstimatorConfig c = config();
  Estimator e(c);
  feed(e, c, 0.3);
  e.add_sample(kStickSensor, {e.state().phi[kStickSensor] + 0.3, static_cast<std::int64_t>(0.311e9), false});
  EXPECT_EQ(e.update(static_cast<std::int64_t>(0.312e9), {true, true, true}).health[kStickSensor],
            SensorHealth::kJump);
  e.add_sample(kCabSensor, {0.0, static_cast<std::int64_t>(0.313e9), true});
  EXPECT_EQ(e.update(static_cast<std::int64_t>(0.314e9), {true, true, true}).health[kCabSensor],
            SensorHealth::kError);
}

TEST(Estimator, FrozenOnlyWhileTheJointIsCommandedToMove) {
  const EstimatorConfig c = config();
  Estimator e(c);
  // A perfectly constant reading, 1 s long.
  for (int k = 0; k <= 100; ++k) {
    for (int s = 0; s < 4; ++s) e.add_sample(static_cast<Sensor>(s), {0.4, k * 10 * kMs, false});
    e.update(k * 10 * kMs + kMs, {false, false, false});
  }
  EXPECT_TRUE(e.state().valid);
  for (int k = 101; k <= 170; ++k) {
    for (int s = 0; s < 4; ++s) e.add_sample(static_cast<Sensor>(s), {0.4, k * 10 * kMs, false});
    e.update(k * 10 * kMs + kMs, {false, false, true});  // only the bucket is commanded
  }
  EXPECT_EQ(e.state().health[kBucketSensor], SensorHealth::kFrozen);
  EXPECT_EQ(e.state().health[kBoomSensor], SensorHealth::kOk);
  EXPECT_EQ(e.state().health[kCabSensor], SensorHealth::kOk);
}

}  // namespace
}  // namespace exc::core

namespace exc::core {
namespace {

TEST(Estimator, ALinkCrossingThePlusMinusPiSeamIsNotAJump) {
  EstimatorConfig c = config();
  Estimator e(c);
  // The bucket sensor turns steadily at 1 rad/s through +-180 degrees (a curled bucket).
  double worst_rate_error = 0.0;
  for (int k = 0; k < 60; ++k) {
    const std::int64_t t = k * 10 * kMs;
    const double raw = std::remainder(3.0 + 0.01 * k, 2.0 * M_PI);  // wraps to -pi near k = 15
    e.add_sample(kBoomSensor, {0.3, t, false});
    e.add_sample(kStickSensor, {-1.0, t, false});
    e.add_sample(kBucketSensor, {raw, t, false});
    e.add_sample(kCabSensor, {0.0, t, false});
    const EstimatedState& s = e.update(t + kMs, {true, true, true});
    ASSERT_NE(s.health[kBucketSensor], SensorHealth::kJump) << "sample " << k;
    if (k > 8) worst_rate_error = std::max(worst_rate_error, std::abs(s.omega[2] - (-1.0)));
  }
  // theta_3 = phi_2 - phi_3 + ..., so its rate is -1 rad/s throughout.
  EXPECT_LT(worst_rate_error, 1e-6);
}

TEST(Estimator, ABucketSweepingThroughTheSensorSeamGivesAContinuousTheta) {
  // The plant's bucket sensor wraps its output to +-180 deg as a real one does: a bucket sweeping
  // through the seam reads +179 deg, then -179 deg. theta_3 (Eq. 1) must follow the truth through
  // it without a step, and the sensor must not be judged to have jumped.
  EstimatorConfig c = config();
  Estimator e(c);
  bool crossed = false;
  double last_raw = 0.0, worst = 0.0, worst_rate = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.01;
    // A curling bucket: phi_3 = theta_1 + theta_2 - pi - theta_3 + ... passes -180 deg near
    // theta_3 = 1.96 rad.
    const JointVector truth{0.3, 1.6, 1.5 + 0.5 * t};
    const SensorAngles phi = sensors_from_joint_angles(c.arm, truth, 0.01);
    const std::int64_t ts = static_cast<std::int64_t>(t * 1e9);
    for (int s = 0; s < 4; ++s) {
      const double raw = std::remainder(phi[s], 2.0 * M_PI);  // what the SSI2 frame carries
      if (s == kBucketSensor) {
        if (k > 0 && std::abs(raw - last_raw) > M_PI) crossed = true;
        last_raw = raw;
      }
      e.add_sample(static_cast<Sensor>(s), {raw, ts, false});
    }
    const EstimatedState& st = e.update(ts + kMs, {false, false, true});
    ASSERT_NE(st.health[kBucketSensor], SensorHealth::kJump) << "sample " << k;
    if (k > 8) {
      worst = std::max(worst, std::abs(st.theta[2] - truth[2]));  // no 2 pi step hidden either
      worst_rate = std::max(worst_rate, std::abs(st.omega[2] - 0.5));
    }
  }
  EXPECT_TRUE(crossed) << "the sweep did not cross the +-180 deg seam";
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(worst_rate, 0.01);
}

}  // namespace
}  // namespace exc::core
