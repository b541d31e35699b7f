#include "exc/sim/inclinometer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "exc/can/j1939.hpp"
#include "exc/sim/sim_bus.hpp"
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

TEST(Inclinometer, OutputWrapsToPlusMinus180LikeARealSensor) {
  // A bucket link turns through the +-180 deg seam of its sensor (a link at +135 deg with a sign
  // -1 mounting, or past the vertical): a real inclinometer's output is its angle in [-180, 180]
  // deg, never -225 deg; the J1939 SSI2 range (-250 .. +251 deg) would carry either, so the
  // wrapping is the sensor's, not the encoder's.
  for (const InclinometerModel model : {InclinometerModel::kFused, InclinometerModel::kAccelerometer}) {
    for (const int sign : {1, -1}) {
      for (double deg = 100.0; deg <= 260.0; deg += 20.0) {
        InclinometerConfig ic;
        ic.model = model;
        ic.noise_rad = 0.0;
        SensorConfig sc = bucket_like();
        sc.sign = sign;
        sc.bias_rad = 0.5 * kDeg;  // a bias must not push the output past the seam either
        Inclinometer s(sc, ic, 7);
        const double phi = deg * kDeg;
        s.reset(gravity_at(phi));
        const Collected c = run(s, 0.5, gravity_at(phi));
        ASSERT_FALSE(c.frames.empty());
        exc::can::SlopeReading r;
        ASSERT_EQ(exc::can::decode_ssi2(c.frames.back(), r), exc::can::DecodeStatus::kOk);
        const double expect = std::remainder(sign * (phi + sc.bias_rad), 2.0 * 3.14159265358979323846);
        EXPECT_LE(std::abs(r.roll_rad), 3.14159265358979323846 + ic.quant_rad) << deg << " sign " << sign;
        EXPECT_NEAR(std::remainder(r.roll_rad - expect, 2.0 * 3.14159265358979323846), 0.0,
                    3.0 * ic.quant_rad)
            << deg << " sign " << sign;
      }
    }
  }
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
  ic.model = InclinometerModel::kAccelerometer;  // noise_rad: the accelerometer model's output noise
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
  ic.model = InclinometerModel::kAccelerometer;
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

TEST(Inclinometer, LegacyCompensationRemovesItsFractionOfTheAccelerationError) {
  InclinometerConfig ic;
  ic.model = InclinometerModel::kAccelerometer;  // the first stand-in for gyro fusion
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
  ic.model = InclinometerModel::kAccelerometer;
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

// ---- the fused (gyro-aided) model ----------------------------------------------------------
// A sensor on a link turning about its pin: site (x_s, z_s) in the link frame, link angle phi(t)
// to the horizontal. Specific force in the site frame = link-frame acceleration of the site plus
// gravity's reaction: f = g (sin phi, cos phi) + phi'' (-z_s, x_s) - phi'^2 (x_s, z_s).
struct LinkMotion {
  double x_s = 3.0, z_s = 0.45;  // a boom inclinometer's site (ze205e)
  double phi = 0.0, omega = 0.0;
  std::array<double, 3> force(double alpha) const {
    return {9.81 * std::sin(phi) - alpha * z_s - omega * omega * x_s, 0.0,
            9.81 * std::cos(phi) + alpha * x_s - omega * omega * z_s};
  }
  std::array<double, 3> gravity() const { return gravity_at(phi); }
};

struct DynamicRun {
  double max_err_start = 0.0;      // while accelerating and the 0.3 s after [rad]
  double max_err_stop = 0.0;       // while braking and the 0.5 s after [rad]
  double max_err_hold = 0.0;       // at constant speed, from 1 s after the start [rad]
  double min_signed_start = 0.0;   // most negative (wrong-way) error of the first 0.1 s [rad]
  double max_rate_err_hold = 0.0;  // rate frame vs true rate at constant speed [rad/s]
  int rate_frames = 0;
};

// Start from rest at 30 deg, accelerate at `alpha` to `omega` (a valve opening: ~0.15 s), hold
// 2 s, brake at -alpha to rest, hold 1 s; 1 ms steps, 100 Hz frames.
DynamicRun run_start_hold_stop(const InclinometerConfig& ic, double alpha, double omega_max) {
  SensorConfig sc;
  Inclinometer s(sc, ic, 3);
  LinkMotion m;
  m.phi = 30.0 * kDeg;
  s.reset(m.gravity());
  const double t_acc = omega_max / alpha;
  const double t_stop = t_acc + 2.0;
  DynamicRun out;
  exc::can::CanFrame fr;
  std::int64_t t_ns = 0;
  for (int k = 1; k <= static_cast<int>((t_stop + t_acc + 1.0) * 1000); ++k) {
    const double t = k * 1e-3;
    const double a = t <= t_acc ? alpha : (t > t_stop && t <= t_stop + t_acc ? -alpha : 0.0);
    m.omega += a * 1e-3;
    m.phi += m.omega * 1e-3;
    t_ns += 1'000'000;
    if (!s.update(t_ns, 1e-3, m.force(a), m.gravity(), fr)) continue;
    exc::can::SlopeReading r;
    EXPECT_EQ(exc::can::decode_ssi2(fr, r), exc::can::DecodeStatus::kOk);
    const double err = r.pitch_rad - m.phi;
    if (t <= t_acc + 0.3) out.max_err_start = std::max(out.max_err_start, std::abs(err));
    if (t <= 0.1) out.min_signed_start = std::min(out.min_signed_start, err);
    if (t > t_acc + 1.0 && t <= t_stop) out.max_err_hold = std::max(out.max_err_hold, std::abs(err));
    if (t > t_stop) out.max_err_stop = std::max(out.max_err_stop, std::abs(err));
    exc::can::CanFrame rf;
    if (s.rate_frame(rf)) {
      ++out.rate_frames;
      exc::can::AngularRate ar;
      EXPECT_EQ(exc::can::decode_ari(rf, ar), exc::can::DecodeStatus::kOk);
      EXPECT_EQ(rf.timestamp_ns, fr.timestamp_ns);
      if (t > t_acc + 1.0 && t <= t_stop)
        out.max_rate_err_hold = std::max(out.max_rate_err_hold, std::abs(ar.pitch_rate_rad_s - m.omega));
    }
  }
  return out;
}

InclinometerConfig plain() {
  InclinometerConfig ic;
  ic.model = InclinometerModel::kAccelerometer;
  ic.dynamic_compensation = 0.0;
  return ic;
}

TEST(FusedInclinometer, StaticReadingOnTheConfiguredAxisAndSign) {
  InclinometerConfig ic;
  ASSERT_EQ(ic.model, InclinometerModel::kFused);  // the in-class default
  Inclinometer s(bucket_like(), ic, 7);
  const double phi = 25.0 * kDeg;
  s.reset(gravity_at(phi));
  exc::can::CanFrame fr;
  int frames = 0;
  for (std::int64_t t_ns = 1'000'000; t_ns <= 2'000'000'000; t_ns += 1'000'000)
    frames += s.update(t_ns, 1e-3, gravity_at(phi), gravity_at(phi), fr) ? 1 : 0;
  EXPECT_EQ(frames, 200);  // 100 Hz
  exc::can::SlopeReading r;
  ASSERT_EQ(exc::can::decode_ssi2(fr, r), exc::can::DecodeStatus::kOk);
  EXPECT_NEAR(-r.roll_rad, phi, 2.0 * ic.quant_rad);
  EXPECT_NEAR(r.pitch_rad, 0.0, 2.0 * ic.quant_rad);
  EXPECT_NEAR(r.latency_s, 1.0 / (2.0 * 3.14159265358979 * ic.output_lpf_hz), 5e-4);
}

TEST(FusedInclinometer, DynamicErrorAtAStartAndAStopIsSmallWhereThePlainOneMisreads) {
  // 1 rad/s^2 for 0.15 s to 0.15 rad/s: 3 m/s^2 tangential at the 3 m site, 0.07 m/s^2 centripetal.
  InclinometerConfig fused;
  const DynamicRun f = run_start_hold_stop(fused, 1.0, 0.15);
  const DynamicRun p = run_start_hold_stop(plain(), 1.0, 0.15);
  // The plain sensor reads the acceleration as tilt: atan2 of (g sin phi, g cos phi + 3) is
  // ~9 deg low at 30 deg; after its 10 Hz filter still most of it, the wrong way first.
  EXPECT_GT(p.max_err_start, 4.0 * kDeg);
  EXPECT_LT(p.min_signed_start, -3.0 * kDeg);
  EXPECT_GT(p.max_err_stop, 4.0 * kDeg);
  // The fused one: the accelerometer is rejected while |f| != g and the gyro carries the angle;
  // what remains is the output filter's lag (~8 ms at 0.15 rad/s: 0.07 deg) and, at constant
  // speed, the centripetal 0.07 m/s^2 (|f| ~ g: not rejected) leaking in below the crossover:
  // 0.4 deg after the 2 s hold, carried into the stop.
  EXPECT_LT(f.max_err_start, 0.6 * kDeg);
  EXPECT_LT(f.max_err_stop, 0.8 * kDeg);
  EXPECT_LT(f.max_err_hold, 0.6 * kDeg);
  EXPECT_LT(f.max_err_start, 0.1 * p.max_err_start);
  EXPECT_LT(f.max_err_stop, 0.1 * p.max_err_stop);
  EXPECT_EQ(f.rate_frames, 0);  // rate_frame is off by default
}

TEST(FusedInclinometer, PlainLegacyOptionStillMisreadsAsBefore) {
  // model: accelerometer with dynamic_compensation 0.9 is the first dynamic-sensor model: 10 % of the
  // plain sensor's acceleration error (in the linear regime: 0.2 rad/s^2, 0.6 m/s^2), the same
  // filter, the same noise stream.
  InclinometerConfig legacy = plain();
  legacy.dynamic_compensation = 0.9;
  legacy.noise_rad = 0.0;
  legacy.quant_rad = 0.0;
  InclinometerConfig raw = plain();
  raw.noise_rad = 0.0;
  raw.quant_rad = 0.0;
  const DynamicRun l = run_start_hold_stop(legacy, 0.2, 0.03);
  const DynamicRun p = run_start_hold_stop(raw, 0.2, 0.03);
  EXPECT_GT(p.max_err_start, 1.5 * kDeg);
  EXPECT_NEAR(l.max_err_start, 0.1 * p.max_err_start, 0.03 * p.max_err_start);
  EXPECT_LT(l.min_signed_start, 0.0);  // the wrong way first, as reported for the first model
}

TEST(FusedInclinometer, RateFrameCarriesTheLinkRateOnTheConfiguredAxis) {
  InclinometerConfig ic;
  ic.rate_frame = true;
  const DynamicRun f = run_start_hold_stop(ic, 2.0, 0.3);
  EXPECT_GT(f.rate_frames, 300);  // every sample
  EXPECT_LT(f.max_rate_err_hold, 0.01);
  // Roll axis, sign -1: the in-plane rate goes to the roll rate with its sign.
  Inclinometer s(bucket_like(), ic, 9);
  s.reset(gravity_at(0.0));
  std::int64_t t_ns = 0;
  double phi = 0.0;
  exc::can::CanFrame fr, rf;
  exc::can::AngularRate ar;
  int n = 0;
  for (int k = 0; k < 1000; ++k) {
    phi += 0.2e-3;  // 0.2 rad/s
    t_ns += 1'000'000;
    if (!s.update(t_ns, 1e-3, gravity_at(phi), gravity_at(phi), fr)) continue;
    ASSERT_TRUE(s.rate_frame(rf));
    ASSERT_EQ(exc::can::decode_ari(rf, ar), exc::can::DecodeStatus::kOk);
    EXPECT_EQ(exc::can::parse_id(rf.id).source, 0xE4);
    ++n;
  }
  EXPECT_EQ(n, 100);
  EXPECT_NEAR(ar.roll_rate_rad_s, -0.2, 0.01);
  EXPECT_NEAR(ar.pitch_rate_rad_s, 0.0, 0.01);
  EXPECT_NEAR(ar.yaw_rate_rad_s, 0.0, 0.01);
  EXPECT_EQ(ar.roll_status, exc::can::SensorStatus::kOk);
  s.set_fault(SensorFault::kError);
  bool sampled = false;
  for (int k = 0; k < 20 && !sampled; ++k) {
    t_ns += 1'000'000;
    sampled = s.update(t_ns, 1e-3, gravity_at(phi), gravity_at(phi), fr);
  }
  ASSERT_TRUE(sampled);
  ASSERT_TRUE(s.rate_frame(rf));
  ASSERT_EQ(exc::can::decode_ari(rf, ar), exc::can::DecodeStatus::kOk);
  EXPECT_EQ(ar.roll_status, exc::can::SensorStatus::kError);
}

TEST(FusedInclinometer, DriftAtStandstillIsBounded) {
  // Five minutes at rest: bias instability (5 deg/h) and angle random walk (0.2 deg/rt h) held by
  // the accelerometer below the crossover, the bias estimator tracking the slow part.
  InclinometerConfig ic;
  ic.quant_rad = 0.0;
  ic.gyro_bias_instability_rad_s *= 10.0;  // a poor gyro, to make the bound mean something
  SensorConfig sc;
  Inclinometer s(sc, ic, 21);
  const double phi = 10.0 * kDeg;
  s.reset(gravity_at(phi));
  exc::can::CanFrame fr;
  double max_err = 0.0, max_rate = 0.0;
  std::int64_t t_ns = 0;
  for (int k = 0; k < 300'000; ++k) {
    t_ns += 1'000'000;
    if (!s.update(t_ns, 1e-3, gravity_at(phi), gravity_at(phi), fr)) continue;
    max_err = std::max(max_err, std::abs(s.filtered_angle_rad() - phi));
    max_rate = std::max(max_rate, std::abs(s.filtered_rate_rad_s()));
  }
  EXPECT_LT(max_err, 0.03 * kDeg);
  EXPECT_GT(max_err, 0.0);          // it is a noisy sensor
  EXPECT_LT(max_rate, 0.2 * kDeg);  // rate noise after the 20 Hz output filter, bias removed
}

TEST(FusedInclinometer, PlantKeysLoadAndBadValuesAreNamed) {
  std::ifstream in(test::plant_file("ze205e"));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const PlantConfig c = load_plant_from_string(text, "ze205e.yaml");
  EXPECT_EQ(c.inclinometer.model, InclinometerModel::kFused);
  EXPECT_DOUBLE_EQ(c.inclinometer.crossover_hz, 0.1);
  EXPECT_NEAR(c.inclinometer.gyro_arw_rad_rts, 0.2 * kDeg / 60.0, 1e-12);
  EXPECT_NEAR(c.inclinometer.accel_noise_mps2_rthz, 60 * 9.80665e-6, 1e-12);
  EXPECT_NEAR(c.inclinometer.gyro_bias_instability_rad_s, 5.0 * kDeg / 3600.0, 1e-12);
  EXPECT_FALSE(c.inclinometer.rate_frame);
  const auto error = [&](const std::string& from, const std::string& to) -> std::string {
    std::string t = text;
    const auto pos = t.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    t.replace(pos, from.size(), to);
    try {
      (void)load_plant_from_string(t, "edited.yaml");
    } catch (const PlantConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(
      error("model: fused", "model: kalman").find("inclinometer.model: must be one of: fused, accelerometer"),
      std::string::npos);
  EXPECT_NE(error("rate_frame: false", "rate_frame: yes please")
                .find("inclinometer.rate_frame: must be one of: true, false"),
            std::string::npos);
  EXPECT_NE(error("model: fused", "model: accelerometer").find("no error"), std::string::npos);
  EXPECT_NE(error("rate_frame: false", "rate_frame: true").find("no error"), std::string::npos);
  {  // an accelerometer-only sensor has no gyro to send a rate from
    std::string t = text;
    t.replace(t.find("model: fused"), 12, "model: accelerometer");
    t.replace(t.find("rate_frame: false"), 17, "rate_frame: true");
    try {
      (void)load_plant_from_string(t, "edited.yaml");
      ADD_FAILURE() << "rate_frame without a gyro accepted";
    } catch (const PlantConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("inclinometer.rate_frame: needs model: fused"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_NE(error("crossover_hz: 0.1", "crossover_hz: 50").find("crossover_hz"), std::string::npos);
  EXPECT_NE(error("bias_estimator_tau_s: 30", "bias_estimator_tau_s: 2").find("bias_estimator_tau_s"),
            std::string::npos);
  EXPECT_NE(error("gyro_arw_deg_rth: 0.2", "gyro_arw_deg_rth: -1").find("edited.yaml:"), std::string::npos);
}

TEST(FusedInclinometer, SimBusSendsTheRateFrameBehindEachSsi2WhenThePlantAsks) {
  PlantConfig c = test::no_load();
  c.inclinometer.rate_frame = true;
  SimBus bus(c, 5);
  // A gentle boom-up command would need the PLC; the standing arm is enough for the frame flow,
  // and set_pose() moving the boom between two drains shows the rate sign.
  std::array<exc::can::CanFrame, 256> rx{};
  std::array<int, 4> ssi2{}, ari{};
  bus.advance(100'000'000);
  const std::size_t n = bus.drain(rx);
  for (std::size_t i = 0; i < n; ++i) {
    const exc::can::J1939Id id = exc::can::parse_id(rx[i].id);
    if (id.source < 0xE2 || id.source > 0xE5) continue;  // the PLC's status frames
    const int s = id.source - 0xE2;
    if (id.pgn == exc::can::kPgnSsi2) ++ssi2[static_cast<std::size_t>(s)];
    if (id.pgn == exc::can::kPgnAri) {
      ++ari[static_cast<std::size_t>(s)];
      ASSERT_GT(i, 0u);  // right behind its own SSI2 frame, same arrival time
      EXPECT_EQ(exc::can::parse_id(rx[i - 1].id).pgn, exc::can::kPgnSsi2);
      EXPECT_EQ(rx[i - 1].timestamp_ns, rx[i].timestamp_ns);
      exc::can::AngularRate ar;
      ASSERT_EQ(exc::can::decode_ari(rx[i], ar), exc::can::DecodeStatus::kOk);
      EXPECT_NEAR(ar.pitch_rate_rad_s, 0.0, 0.02);  // at rest (held by the closed valves)
      EXPECT_NEAR(ar.roll_rate_rad_s, 0.0, 0.02);
    }
  }
  for (std::size_t s = 0; s < 4; ++s) {
    EXPECT_GE(ssi2[s], 9) << s;
    EXPECT_EQ(ari[s], ssi2[s]) << s;
  }
  // Off by default: the shipped plant sends SSI2 only.
  SimBus plain_bus(test::no_load(), 5);
  plain_bus.advance(100'000'000);
  const std::size_t m = plain_bus.drain(rx);
  for (std::size_t i = 0; i < m; ++i) EXPECT_NE(exc::can::parse_id(rx[i].id).pgn, exc::can::kPgnAri);
}

}  // namespace
}  // namespace exc::sim
