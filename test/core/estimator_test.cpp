// The estimator against a known motion: Eq. (1) angles, velocities from the slope fit, health.
#include "exc/core/estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

// Sensors without a gyro (EstimatorConfig::accelerometer): the jump and rate rules tell the arm's
// own acceleration read as tilt (a swing that comes back) from a real step (that stays), and keep
// the frozen rule as it is.
namespace exc::core {
namespace {

// The stick sensor reads `offset(t)` on top of a still arm's angles; the other sensors read true.
// Returns the first time [s] the stick sensor's health was not kOk (NaN: never) and the health.
struct Verdict {
  double t_s = std::numeric_limits<double>::quiet_NaN();
  SensorHealth health = SensorHealth::kOk;
  bool misreading_seen = false;
};

template <class Offset>
Verdict run_stick(const EstimatorConfig& c, double t_end, std::array<bool, 3> moving_until_s_mask,
                  double moving_until_s, Offset offset) {
  Estimator e(c);
  Verdict v;
  const JointVector still(0.4, 1.6, 1.0);
  const SensorAngles phi = sensors_from_joint_angles(c.arm, still, 0.01);
  for (int k = 0; k * 10 <= static_cast<int>(t_end * 1000); ++k) {
    const double t = k * 0.01;
    for (int s = 0; s < 4; ++s) {
      double reading = phi[s] + (s == kStickSensor ? offset(t) : 0.0);
      // Noise the size of a real sensor's, so that a still reading is not frozen.
      reading += 1e-4 * ((k + s) % 2 == 0 ? 1.0 : -1.0);
      e.add_sample(static_cast<Sensor>(s),
                   {reading, static_cast<std::int64_t>((t + s * 0.0023) * 1e9), false});
    }
    const std::array<bool, 3> moving =
        t < moving_until_s ? moving_until_s_mask : std::array<bool, 3>{false, false, false};
    const EstimatedState& st = e.update(static_cast<std::int64_t>((t + 0.009) * 1e9), moving);
    if (st.misreading[kStickSensor]) v.misreading_seen = true;
    if (st.health[kStickSensor] != SensorHealth::kOk && std::isnan(v.t_s)) {
      v.t_s = t + 0.009;
      v.health = st.health[kStickSensor];
    }
  }
  return v;
}

EstimatorConfig accelerometer_config() {
  EstimatorConfig c = config();
  c.accelerometer = {true, true, true, true};
  return c;
}

// A hard start's misreading: 60 degrees out and back within 0.2 s (steps of up to 0.5 rad per
// frame), the bucket commanded (any joint shakes the arm).
double swing(double t) {
  const double x = (t - 0.5) / 0.2;
  return x > 0.0 && x < 1.0 ? 1.05 * std::sin(M_PI * x) * std::sin(M_PI * x) : 0.0;
}

TEST(EstimatorAccelerometer, AMisreadingWhileTheArmMovesIsNoFaultButTheSameOnAFusedSensorIs) {
  const Verdict accel = run_stick(accelerometer_config(), 2.5, {false, false, true}, 2.0, swing);
  EXPECT_TRUE(std::isnan(accel.t_s)) << "faulted at " << accel.t_s << " s: " << to_string(accel.health);
  EXPECT_TRUE(accel.misreading_seen);
  const Verdict fused = run_stick(config(), 2.5, {false, false, true}, 2.0, swing);
  EXPECT_EQ(fused.health, SensorHealth::kJump);
  EXPECT_LT(fused.t_s, 0.6);
}

TEST(EstimatorAccelerometer, AStepOnAStillArmFaultsAtTheNextUpdate) {
  // The arm last moved at 0.3 s; misreading_time_s (1 s) later a step of 10 deg (beyond 8.6).
  auto step = [](double t) { return t >= 1.5 ? 10.0 * M_PI / 180.0 : 0.0; };
  const Verdict v = run_stick(accelerometer_config(), 2.0, {true, true, true}, 0.3, step);
  EXPECT_EQ(v.health, SensorHealth::kJump);
  EXPECT_NEAR(v.t_s, 1.509, 1e-6);
}

TEST(EstimatorAccelerometer, AStepWhileTheArmMovesFaultsWhenTheReadingDoesNotComeBack) {
  // 1 rad at 0.5 s while the bucket moves, and it stays: once the reading has been plausible for a
  // quarter of misreading_time_s, it lands beyond max_jump + the stick link's speed (2.25 rad/s)
  // times the 0.31 s since its last plausible reading (0.85 rad).
  auto step = [](double t) { return t >= 0.5 ? 1.0 : 0.0; };
  const EstimatorConfig c = accelerometer_config();
  const Verdict v = run_stick(c, 2.5, {false, false, true}, 2.0, step);
  EXPECT_EQ(v.health, SensorHealth::kJump);
  EXPECT_GT(v.t_s, 0.5 + 0.25 * c.misreading_time_s);
  EXPECT_LT(v.t_s, 0.5 + 0.4 * c.misreading_time_s);
}

TEST(EstimatorAccelerometer, AnExcessThatLastsLongerThanTheWindowIsAFault) {
  // A sensor racing at 15 rad/s (beyond the stick link's 8 rad/s bound) for good.
  auto race = [](double t) { return t >= 0.5 ? std::remainder(15.0 * (t - 0.5), 2.0 * M_PI) : 0.0; };
  const EstimatorConfig c = accelerometer_config();
  const Verdict v = run_stick(c, 2.5, {true, true, true}, 2.5, race);
  EXPECT_EQ(v.health, SensorHealth::kJump);
  EXPECT_NEAR(v.t_s, 0.5 + c.misreading_time_s, 0.06);
}

TEST(EstimatorAccelerometer, AStuckSensorIsFrozenWithinFrozenTime) {
  const EstimatorConfig c = accelerometer_config();
  Estimator e(c);
  double frozen_at = std::numeric_limits<double>::quiet_NaN();
  double stuck = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.01;
    const SensorAngles phi = sensors_from_joint_angles(c.arm, motion(t), 0.01);
    if (k == 50) stuck = phi[kStickSensor];  // from 0.5 s on it repeats this reading
    for (int s = 0; s < 4; ++s) {
      const double reading = s == kStickSensor && k >= 50 ? stuck : phi[s];
      e.add_sample(static_cast<Sensor>(s), {reading, static_cast<std::int64_t>(t * 1e9), false});
    }
    const EstimatedState& st = e.update(static_cast<std::int64_t>((t + 0.009) * 1e9), {true, true, true});
    if (st.health[kStickSensor] != SensorHealth::kOk && std::isnan(frozen_at)) {
      frozen_at = t + 0.009;
      EXPECT_EQ(st.health[kStickSensor], SensorHealth::kFrozen);
    }
  }
  ASSERT_FALSE(std::isnan(frozen_at));
  EXPECT_LE(frozen_at, 0.5 + c.frozen_time_s + 0.02);
}

}  // namespace
}  // namespace exc::core
