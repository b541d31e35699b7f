// Stillness in exc-calibrate-arm collect, judged on what the inclinometers say (measure_stillness
// over the averaging window), not on the daemon's filtered omega. A scripted machine link plays
// EXC_STATE at 100 Hz with the sensor class's noise (0.01 deg RMS through its 10 Hz bandwidth,
// quantised to 0.01 deg, as sim/plants/*.yaml model it): a still arm passes for every seed, a
// creep at 0.01 rad/s (and at twice the threshold, on any one sensor) is waited on and then
// refused, a creep that ends is waited out and only the still window is averaged, a swinging
// arm is caught by the RMS about the line, and a bucket reading across +/-pi is one angle.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "exc/calib/collect.hpp"

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDt = 0.01;  // EXC_STATE at 100 Hz

// The angle each inclinometer would read without noise, at daemon time t [rad].
using Motion = std::function<std::array<double, 4>(double t)>;

// One sensor's output noise: white noise through a first-order 10 Hz low-pass (stationary RMS
// sigma), then quantised to 0.01 deg.
class SensorNoise {
 public:
  SensorNoise(std::uint64_t seed, double sigma_rad) : rng_(seed), sigma_(sigma_rad) {}
  double read(double angle) {
    x_ = a_ * x_ + std::sqrt(1.0 - a_ * a_) * sigma_ * n_(rng_);
    const double q = 0.01 * kDeg;
    return std::remainder(q * std::round((angle + x_) / q), 2.0 * std::numbers::pi);
  }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  double sigma_;
  double a_ = std::exp(-kDt * 2.0 * std::numbers::pi * 10.0);
  double x_ = 0.0;
};

std::vector<lcm::ArmStateSnapshot> play(const Motion& motion, std::uint64_t seed, double sigma_rad, double t0,
                                        double seconds) {
  std::array<SensorNoise, 4> noise{SensorNoise(seed * 4 + 0, sigma_rad), SensorNoise(seed * 4 + 1, sigma_rad),
                                   SensorNoise(seed * 4 + 2, sigma_rad),
                                   SensorNoise(seed * 4 + 3, sigma_rad)};
  std::vector<lcm::ArmStateSnapshot> out;
  for (double t = t0; t < t0 + seconds - 1e-9; t += kDt) {
    lcm::ArmStateSnapshot s;
    s.time_ns = std::llround(t * 1e9);
    const std::array<double, 4> a = motion(t);
    for (std::size_t k = 0; k < 4; ++k) s.phi[k] = noise[k].read(a[k]);
    out.push_back(s);
  }
  return out;
}

// A still arm at a typical pose (boom 20 deg, stick -70 deg, bucket -150 deg, cab 0.5 deg).
std::array<double, 4> pose() {
  return {20 * kDeg, -70 * kDeg, -150 * kDeg, 0.5 * kDeg};
}
Motion still_at(std::array<double, 4> p = pose()) {
  return [p](double) { return p; };
}
Motion creeping(std::size_t sensor, double rate_rad_s, double until_s = 1e9) {
  return [=](double t) {
    std::array<double, 4> p = pose();
    p[sensor] += rate_rad_s * std::min(t, until_s);
    return p;
  };
}

constexpr double kSpec = 0.01 * kDeg;  // the sensor class's RMS noise

TEST(MeasureStillness, AStillArmWithTheSensorsNoisePassesForEverySeed) {
  const ArmCollectOptions o;
  double worst_slope = 0.0, worst_rms = 0.0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const Stillness s = measure_stillness(play(still_at(), seed, kSpec, 10.0, o.average_s));
    EXPECT_TRUE(s.still(o)) << "seed " << seed << ": " << s.describe(o);
    for (std::size_t k = 0; k < 4; ++k) {
      worst_slope = std::max(worst_slope, std::abs(s.slope_rad_s[k]));
      worst_rms = std::max(worst_rms, s.rms_rad[k]);
    }
  }
  // Margin: the worst of 800 sensor windows stays well inside both thresholds.
  EXPECT_LT(worst_slope, 0.5 * o.still_slope_rad_s);
  EXPECT_LT(worst_rms, 0.5 * o.still_rms_rad);
  // And three times the specified noise still passes (a worse sensor, engine vibration).
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const Stillness s = measure_stillness(play(still_at(), seed, 3.0 * kSpec, 10.0, o.average_s));
    EXPECT_TRUE(s.still(o)) << "3x noise, seed " << seed << ": " << s.describe(o);
  }
}

TEST(MeasureStillness, ACreepAtTheOldThresholdOrTwiceTheNewOneOnAnySensorIsNotStill) {
  const ArmCollectOptions o;
  for (std::size_t sensor = 0; sensor < 4; ++sensor)
    for (const double rate : {0.01, -0.01, 2.0 * o.still_slope_rad_s})
      for (std::uint64_t seed = 1; seed <= 25; ++seed) {
        const Stillness s = measure_stillness(play(creeping(sensor, rate), seed, kSpec, 10.0, o.average_s));
        EXPECT_FALSE(s.still(o)) << "sensor " << sensor << " at " << rate << " rad/s, seed " << seed;
        EXPECT_NEAR(s.slope_rad_s[sensor], rate, 0.25 * o.still_slope_rad_s) << "seed " << seed;
      }
  const Stillness s = measure_stillness(play(creeping(1, 0.01), 1, kSpec, 10.0, o.average_s));
  EXPECT_NE(s.describe(o).find("stick phi moves at 0.01"), std::string::npos) << s.describe(o);
}

TEST(MeasureStillness, ASwingingArmHasLittleSlopeButIsNotStill) {
  const ArmCollectOptions o;
  // 2 Hz, 2 mrad: two whole periods in the window.
  const Motion swing = [](double t) {
    std::array<double, 4> p = pose();
    p[0] += 0.002 * std::sin(2.0 * std::numbers::pi * 2.0 * t);
    return p;
  };
  const Stillness s = measure_stillness(play(swing, 5, kSpec, 10.0, o.average_s));
  EXPECT_LT(std::abs(s.slope_rad_s[0]), o.still_slope_rad_s);
  EXPECT_GT(s.rms_rad[0], o.still_rms_rad);
  EXPECT_FALSE(s.still(o));
  EXPECT_NE(s.describe(o).find("boom phi"), std::string::npos) << s.describe(o);
}

TEST(MeasureStillness, ABucketReadingAcrossPlusMinusPiIsOneStillAngle) {
  const ArmCollectOptions o;
  std::array<double, 4> p = pose();
  p[2] = std::numbers::pi - 0.5 * kSpec;  // the noise takes it across +pi and back
  const std::vector<lcm::ArmStateSnapshot> w = play(still_at(p), 9, kSpec, 10.0, o.average_s);
  int negative = 0;
  for (const lcm::ArmStateSnapshot& s : w) negative += s.phi[2] < 0.0 ? 1 : 0;
  ASSERT_GT(negative, 0);  // the window really reads on both sides
  const Stillness s = measure_stillness(w);
  EXPECT_TRUE(s.still(o)) << s.describe(o);
  EXPECT_NEAR(std::remainder(s.mean_rad[2] - p[2], 2.0 * std::numbers::pi), 0.0, 1e-3);
}

// The collect procedure against a machine whose sensors play a motion (the operator brings the
// arm and types the displacements; no daemon).
class ScriptedSensorsLink final : public MachineLink {
 public:
  ScriptedSensorsLink(Motion motion, std::uint64_t seed) : motion_(std::move(motion)), seed_(seed) {}
  bool advance() override {
    if (pending_.empty()) {
      pending_ = play(motion_, seed_++, kSpec, t_, 1.0);
      t_ += 1.0;
      next_ = 0;
    }
    received_.assign(1, pending_[next_++]);
    if (next_ == pending_.size()) pending_.clear();
    state_ = received_.back();
    return true;
  }
  bool send_teleop(const std::array<double, 3>&, bool) override { return true; }
  std::int64_t send_task(int, std::span<const double>) override { return ++seq_; }
  [[nodiscard]] std::string describe() const override { return "scripted sensors"; }

 private:
  Motion motion_;
  std::uint64_t seed_;
  double t_ = 0.0;
  std::vector<lcm::ArmStateSnapshot> pending_;
  std::size_t next_ = 0;
  std::int64_t seq_ = 0;
};

class Enter final : public Operator {
 public:
  void say(const std::string&) override {}
  std::optional<std::string> ask(const std::string& prompt) override {
    return prompt.find("DX DZ") != std::string::npos ? "0.5 0.25" : "";
  }
};

Plan two_poses() {
  Plan p;
  p.poses.resize(2);
  p.poses[0].id = "P01";
  p.poses[1].id = "P02";
  // Inside the soft limits: collect refuses a plan outside them before anything happens.
  for (PlannedPose& q : p.poses) q.theta_rad = core::JointVector(0.3, 1.6, 0.8);
  return p;
}

TEST(CollectStillness, ACreepingArmIsWaitedOnThenRefusedNamingTheSensorAndItsRate) {
  ArmCollectOptions o;
  o.still_timeout_s = 5.0;
  ScriptedSensorsLink link(creeping(2, 0.01), 3);
  Enter op;
  const ArmCollectResult r = collect_arm(link, core::MachineConfig{}, two_poses(), o, op);
  EXPECT_FALSE(r.complete);
  EXPECT_TRUE(r.data.poses.empty());
  EXPECT_NE(r.reason.find("pose P01: the arm did not come to rest within 5 s: bucket phi moves at 0.01"),
            std::string::npos)
      << r.reason;
  // It waited the whole timeout before refusing.
  EXPECT_GE(time_s(*link.state()), o.still_timeout_s + o.average_s);
}

TEST(CollectStillness, ACreepThatEndsIsWaitedOutAndOnlyTheStillWindowIsAveraged) {
  ArmCollectOptions o;
  const double stop_s = 3.0;
  ScriptedSensorsLink link(creeping(1, 0.01, stop_s), 4);
  Enter op;
  const ArmCollectResult r = collect_arm(link, core::MachineConfig{}, two_poses(), o, op);
  ASSERT_TRUE(r.complete) << r.reason;
  ASSERT_EQ(r.stillness.size(), 2u);
  // The first pose waited until most of a window lay after the creep ended (the least-squares
  // slope of a window that still holds the creep's last 0.3 s is under the threshold).
  EXPECT_GT(r.wait_still_s[0], stop_s + 0.5 * o.average_s);
  EXPECT_TRUE(r.stillness[0].still(o));
  // Its phi stands for where the arm came to rest to within what the threshold promises (half the
  // 2 mrad the arm may turn across the window), not for some point along the creep (10 mrad a second).
  const double rest = pose()[1] + 0.01 * stop_s;
  EXPECT_NEAR(r.data.poses[0].phi_rad[1], rest, 0.5 * o.still_slope_rad_s * o.average_s);
  // The second pose, on a still arm, took one window.
  EXPECT_LT(r.wait_still_s[1], o.average_s + 0.05);
}

}  // namespace
}  // namespace exc::calib
