#include "exc/sim/inclinometer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "exc/can/j1939.hpp"
#include "sim_test_util.hpp"

namespace exc::sim {
namespace {

using test::kDeg;

std::array<double, 3> gravity_at(double angle_rad) {
  return {9.81 * std::sin(angle_rad), 0.0, 9.81 * std::cos(angle_rad)};
}

struct Collected {
  std::vector<exc::can::CanFrame> frames;
};

// Runs `seconds` more of 1 ms steps; the clock continues across calls for the same sensor.
// f: the specific force the accelerometer sees; static_f: gravity alone in the site frame
// (equal to f for a sensor at rest, the default).
Collected run(Inclinometer& s, double seconds, const std::array<double, 3>& f,
              const std::array<double, 3>* static_f = nullptr) {
  static const Inclinometer* last = nullptr;
  static std::int64_t t_ns = 0;
  if (last != &s) t_ns = 0, last = &s;
  Collected c;
  exc::can::CanFrame fr;
  for (int k = 1; k <= static_cast<int>(seconds * 1000); ++k) {
    t_ns += 1'000'000;
    if (s.update(t_ns, 1e-3, f, static_f != nullptr ? *static_f : f, fr)) c.frames.push_back(fr);
  }
  return c;
}

SensorConfig bucket_like() {
  SensorConfig sc;
  sc.address = 0xE4;
  sc.axis = SensorAxis::kRoll;
  sc.sign = -1;
  sc.phase_s = 6.1e-3;
  return sc;
}

TEST(Inclinometer, StaticAngleOnTheConfiguredAxisAndSign) {
  InclinometerConfig ic;
  ic.noise_rad = 0.0;
  Inclinometer s(bucket_like(), ic, 7);
  const double phi = 25.0 * kDeg;
  s.reset(gravity_at(phi));
  const Collected c = run(s, 0.2, gravity_at(phi));
  ASSERT_EQ(c.frames.size(), 20u);  // 100 Hz
  exc::can::SlopeReading r;
  ASSERT_EQ(exc::can::decode_ssi2(c.frames.back(), r), exc::can::DecodeStatus::kOk);
  EXPECT_EQ(r.source, 0xE4);
  EXPECT_NEAR(-r.roll_rad, phi, ic.quant_rad);  // roll, sign -1
  EXPECT_NEAR(r.pitch_rad, 0.0, ic.quant_rad);  // the other axis: level
}

TEST(Inclinometer, OwnPhaseAndCanDelay) {
  InclinometerConfig ic;
  Inclinometer s(bucket_like(), ic, 7);
  const Collected c = run(s, 0.1, gravity_at(0.1));
  ASSERT_GE(c.frames.size(), 2u);
  // First sample at the first 1 ms step after the 6.1 ms phase; arrival 5 ms later.
  EXPECT_EQ(c.frames[0].timestamp_ns, 6'100'000 + 5'000'000);
  EXPECT_EQ(c.frames[1].timestamp_ns - c.frames[0].timestamp_ns, 10'000'000);
}

TEST(Inclinometer, NoiseHasTheConfiguredSpread) {
  InclinometerConfig ic;
  ic.quant_rad = 0.0;
  SensorConfig sc;
  Inclinometer s(sc, ic, 11);
  s.reset(gravity_at(0.3));
  const Collected c = run(s, 20.0, gravity_at(0.3));
  double sum = 0.0, sq = 0.0;
  for (const auto& f : c.frames) {
    exc::can::SlopeReading r;
    ASSERT_EQ(exc::can::decode_ssi2(f, r), exc::can::DecodeStatus::kOk);
    sum += r.pitch_rad - 0.3;
    sq += (r.pitch_rad - 0.3) * (r.pitch_rad - 0.3);
  }
  const double n = static_cast<double>(c.frames.size());
  const double rms = std::sqrt(sq / n - (sum / n) * (sum / n));
  EXPECT_NEAR(rms, ic.noise_rad, 0.15 * ic.noise_rad);
}

TEST(Inclinometer, AccelerationDisturbsTheReading) {
  InclinometerConfig ic;
  ic.noise_rad = 0.0;
  ic.dynamic_compensation = 0.0;  // a plain accelerometer inclinometer
  SensorConfig sc;
  Inclinometer s(sc, ic, 1);
  s.reset(gravity_at(0.0));
  const std::array<double, 3> at_rest = gravity_at(0.0);
  // 0.05 g forward acceleration of a level sensor reads about 0.05 rad (~3 deg).
  const Collected c = run(s, 1.0, {0.05 * 9.81, 0.0, 9.81}, &at_rest);
  exc::can::SlopeReading r;
  ASSERT_EQ(exc::can::decode_ssi2(c.frames.back(), r), exc::can::DecodeStatus::kOk);
  EXPECT_NEAR(r.pitch_rad, std::atan(0.05), 1e-3);
}

TEST(Inclinometer, GyroFusionRemovesMostOfTheAccelerationError) {
  InclinometerConfig ic;
  ic.noise_rad = 0.0;
  ic.quant_rad = 0.0;
  ic.dynamic_compensation = 0.9;
  SensorConfig sc;
  Inclinometer s(sc, ic, 1);
  s.reset(gravity_at(0.0));
  const std::array<double, 3> at_rest = gravity_at(0.0);
  const Collected c = run(s, 1.0, {0.2 * 9.81, 0.0, 9.81}, &at_rest);
  exc::can::SlopeReading r;
  ASSERT_EQ(exc::can::decode_ssi2(c.frames.back(), r), exc::can::DecodeStatus::kOk);
  // 10 % of the 0.2 g disturbance remains.
  EXPECT_NEAR(r.pitch_rad, std::atan(0.1 * 0.2), 1e-4);
}

TEST(Inclinometer, LowPassDelaysAStep) {
  InclinometerConfig ic;
  ic.noise_rad = 0.0;
  SensorConfig sc;
  Inclinometer s(sc, ic, 1);
  s.reset(gravity_at(0.0));
  const Collected c = run(s, 0.03, gravity_at(0.2));
  exc::can::SlopeReading r;
  ASSERT_EQ(exc::can::decode_ssi2(c.frames.front(), r), exc::can::DecodeStatus::kOk);
  EXPECT_LT(r.pitch_rad, 0.2 * 0.6);  // the first sample, 1 ms after the step, lags far behind
}

TEST(Inclinometer, FaultsStopFreezeJumpAndError) {
  InclinometerConfig ic;
  ic.noise_rad = 0.0;
  SensorConfig sc;
  Inclinometer s(sc, ic, 1);
  s.reset(gravity_at(0.1));
  s.set_fault(SensorFault::kStopped);
  EXPECT_TRUE(run(s, 0.1, gravity_at(0.1)).frames.empty());
  s.set_fault(SensorFault::kFrozen);
  const Collected frozen = run(s, 0.5, gravity_at(0.4));
  ASSERT_FALSE(frozen.frames.empty());
  exc::can::SlopeReading r;
  ASSERT_EQ(exc::can::decode_ssi2(frozen.frames.back(), r), exc::can::DecodeStatus::kOk);
  EXPECT_NEAR(r.pitch_rad, 0.0, 1e-3);  // the last value sent before the fault (none yet: 0)
  s.set_fault(SensorFault::kNone);
  s.add_jump(5.0 * kDeg);
  const Collected jumped = run(s, 0.5, gravity_at(0.4));
  ASSERT_FALSE(jumped.frames.empty());
  ASSERT_EQ(exc::can::decode_ssi2(jumped.frames.back(), r), exc::can::DecodeStatus::kOk);
  EXPECT_NEAR(r.pitch_rad, 0.4 + 5.0 * kDeg, 2e-3);
  s.set_fault(SensorFault::kError);
  const Collected err = run(s, 0.1, gravity_at(0.4));
  ASSERT_FALSE(err.frames.empty());
  ASSERT_EQ(exc::can::decode_ssi2(err.frames.back(), r), exc::can::DecodeStatus::kOk);
  EXPECT_EQ(r.pitch_status, exc::can::SensorStatus::kError);
}

}  // namespace
}  // namespace exc::sim
