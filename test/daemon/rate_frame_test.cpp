// Angular-rate frames (ARI, PGN 61482) through the daemon's sensor front end: decoded only from a
// sensor whose machine file says `rate_frame: true`, the in-plane axis with the configured sign,
// dated like the angle (arrival minus the latency byte), judged by the estimator (implausible ->
// kJump, missing -> kRateStale, which the supervisor latches as a stale sensor) and fed to the
// Kalman filter; everything else counted and dropped. And the machine-file key itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "exc/can/j1939.hpp"
#include "exc/control/supervisor.hpp"
#include "exc/core/config_schema.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/joint_kalman.hpp"
#include "exc/core/machine_config.hpp"
#include "sensor_frontend.hpp"

namespace exc::daemon {
namespace {

constexpr std::int64_t kMs = 1'000'000;

can::CanFrame ari(std::uint8_t source, double pitch_rate, double roll_rate, std::int64_t arrival_ns,
                  double latency_s = 0.008, can::SensorStatus status = can::SensorStatus::kOk) {
  can::AngularRate r;
  r.pitch_rate_rad_s = pitch_rate;
  r.roll_rate_rad_s = roll_rate;
  r.yaw_rate_rad_s = 0.0;
  r.pitch_status = status;
  r.roll_status = status;
  r.yaw_status = can::SensorStatus::kOk;
  r.latency_s = latency_s;
  can::CanFrame f = can::encode_ari(r, source, 3);
  f.timestamp_ns = arrival_ns;
  return f;
}

can::CanFrame ssi2(std::uint8_t source, double pitch, double roll, std::int64_t arrival_ns) {
  can::SlopeReading r;
  r.pitch_rad = pitch;
  r.roll_rad = roll;
  r.pitch_status = can::SensorStatus::kOk;
  r.roll_status = can::SensorStatus::kOk;
  r.latency_s = 0.008;
  can::CanFrame f = can::encode_ssi2(r, source, 3);
  f.timestamp_ns = arrival_ns;
  return f;
}

/// The shipped ze205e file: boom/stick/cab pitch +1, bucket roll -1; rates on for boom and bucket.
core::MachineConfig machine_with_rates() {
  core::MachineConfig m = core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  m.sensors.sensor[core::kBoomSensor].rate_frame = true;
  m.sensors.sensor[core::kBucketSensor].rate_frame = true;
  return m;
}

struct Fixture {
  explicit Fixture(const core::MachineConfig& m = machine_with_rates())
      : machine(m),
        frontend(m.sensors),
        estimator(core::estimator_config(m)),
        kalman(core::joint_kalman_config(m)) {}
  core::MachineConfig machine;
  SensorFrontend frontend;
  core::Estimator estimator;
  core::JointKalman kalman;
};

TEST(RateFrames, TheInPlaneAxisWithItsSignIsFedDatedByTheLatencyByte) {
  Fixture fx;
  // Bucket: roll axis, sign -1. The pitch (out-of-plane) rate must not be taken.
  const std::int64_t arrival = 1000 * kMs;
  ASSERT_TRUE(fx.frontend.handle(ari(0xE4, 0.7, 0.3, arrival, 0.0125), fx.estimator, &fx.kalman));
  EXPECT_EQ(fx.frontend.counts().rate_frames[core::kBucketSensor], 1u);
  const core::RateSample& b = fx.frontend.last_rate_sample(core::kBucketSensor);
  EXPECT_NEAR(b.rate_rad_s, -0.3, 1e-3);  // 1/128 deg/s per bit
  EXPECT_EQ(b.receive_time_ns, arrival);
  EXPECT_EQ(b.time_ns, arrival - 12'500'000);  // byte 7: 0.5 ms/bit, 12.5 ms
  // Boom: pitch axis, sign +1.
  ASSERT_TRUE(fx.frontend.handle(ari(0xE2, -0.25, 0.9, arrival, 0.008), fx.estimator, &fx.kalman));
  const core::RateSample& m = fx.frontend.last_rate_sample(core::kBoomSensor);
  EXPECT_NEAR(m.rate_rad_s, -0.25, 1e-3);
  EXPECT_EQ(m.time_ns, arrival - 8 * kMs);
  // Rate frames are not angle frames: the angle counters and the sensor-group trigger see none.
  EXPECT_EQ(fx.frontend.counts().frames[core::kBoomSensor], 0u);
}

/// A still arm seen by its angles; from cycle 30 on the boom's gyro says 0.4 rad/s. Returns the
/// filter's boom omega at the end.
double boom_omega_after_gyro(Fixture& fx) {
  const core::JointVector theta(0.3, 1.7, 1.2);
  const core::SensorAngles phi = core::sensors_from_joint_angles(fx.machine.arm, theta, 0.0);
  const std::array<std::uint8_t, 4> addr{0xE2, 0xE3, 0xE4, 0xE5};
  const std::array<int, 4> sign{1, 1, -1, 1};
  for (int n = 0; n < 60; ++n) {
    const std::int64_t t = 1000 * kMs + n * 10 * kMs;
    for (std::size_t i = 0; i < 4; ++i) {
      // The link angle as the sensor reports it (the bucket's on its roll axis, negated).
      const double reading = sign[i] * phi[static_cast<Eigen::Index>(i)];
      const can::CanFrame f = i == 2 ? ssi2(addr[i], 0.0, reading, t) : ssi2(addr[i], reading, 0.0, t);
      EXPECT_TRUE(fx.frontend.handle(f, fx.estimator, &fx.kalman));
    }
    EXPECT_TRUE(fx.frontend.handle(ari(0xE2, n >= 30 ? 0.4 : 0.0, 0.0, t), fx.estimator, &fx.kalman));
    fx.kalman.command({0.0, 0.0, 0.0}, t);
    fx.kalman.update(t + 2 * kMs);
    if (n == 29) {
      EXPECT_NEAR(fx.kalman.state().omega[0], 0.0, 0.01);
    }
  }
  return fx.kalman.state().omega[0];
}

TEST(RateFrames, TheRatesReachTheKalmanFilterOnlyWhenConfigured) {
  Fixture with;
  EXPECT_GT(boom_omega_after_gyro(with), 0.2);  // the still angles pull the other way
  core::MachineConfig angles_only = machine_with_rates();
  angles_only.sensors.sensor[core::kBoomSensor].rate_frame = false;
  Fixture without(angles_only);
  EXPECT_NEAR(boom_omega_after_gyro(without), 0.0, 0.01);
  EXPECT_EQ(without.frontend.counts().rate_unexpected[core::kBoomSensor], 60u);
}

TEST(RateFrames, AFrameFromASensorWithoutRateFramesIsCountedAndNeverFed) {
  Fixture fx;  // the stick (0xE3) has rate_frame: false
  ASSERT_TRUE(fx.frontend.handle(ari(0xE3, 0.5, 0.5, 100 * kMs), fx.estimator, &fx.kalman));
  EXPECT_EQ(fx.frontend.counts().rate_unexpected[core::kStickSensor], 1u);
  EXPECT_EQ(fx.frontend.counts().rate_frames[core::kStickSensor], 0u);
  EXPECT_EQ(fx.frontend.last_rate_sample(core::kStickSensor).time_ns, 0);
  // The estimator was not told either: an unconfigured stream has no health to judge.
  EXPECT_FALSE(fx.estimator.add_rate_sample(core::kStickSensor, core::RateSample{0.1, 1, 1}));
}

TEST(RateFrames, AForeignRateFrameIsNotOurs) {
  Fixture fx;
  EXPECT_FALSE(fx.frontend.handle(ari(0x80, 0.5, 0.5, 100 * kMs), fx.estimator, &fx.kalman));
  const SensorFrontendCounts& c = fx.frontend.counts();
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(c.rate_frames[i] + c.rate_unexpected[i] + c.rate_not_valid[i] + c.rate_malformed[i], 0u);
  }
}

TEST(RateFrames, ErrorNotAvailableBadMeritAndMalformedAreDroppedAndCounted) {
  Fixture fx;
  const auto& c = fx.frontend.counts();
  ASSERT_TRUE(fx.frontend.handle(ari(0xE2, 0.1, 0.1, 10 * kMs, 0.008, can::SensorStatus::kError),
                                 fx.estimator, &fx.kalman));
  ASSERT_TRUE(fx.frontend.handle(ari(0xE2, 0.1, 0.1, 20 * kMs, 0.008, can::SensorStatus::kNotAvailable),
                                 fx.estimator, &fx.kalman));
  // Figure of merit "error" (bits 10) on the pitch pair, the value itself in range.
  can::CanFrame fom = ari(0xE2, 0.1, 0.1, 30 * kMs);
  fom.data[6] = static_cast<std::uint8_t>((fom.data[6] & ~0x03u) | 0x02u);
  ASSERT_TRUE(fx.frontend.handle(fom, fx.estimator, &fx.kalman));
  EXPECT_EQ(c.rate_not_valid[core::kBoomSensor], 3u);
  can::CanFrame short_frame = ari(0xE2, 0.1, 0.1, 40 * kMs);
  short_frame.len = 6;
  ASSERT_TRUE(fx.frontend.handle(short_frame, fx.estimator, &fx.kalman));
  EXPECT_EQ(c.rate_malformed[core::kBoomSensor], 1u);
  EXPECT_EQ(c.rate_frames[core::kBoomSensor], 0u);
  // Degraded is usable (as for the angles), and an error on the other (out-of-plane) axis only
  // does not touch the in-plane one.
  can::AngularRate r;
  r.pitch_rate_rad_s = 0.2;
  r.pitch_status = can::SensorStatus::kDegraded;
  r.roll_status = can::SensorStatus::kError;
  r.yaw_status = can::SensorStatus::kNotAvailable;
  can::CanFrame degraded = can::encode_ari(r, 0xE2, 3);
  degraded.timestamp_ns = 50 * kMs;
  ASSERT_TRUE(fx.frontend.handle(degraded, fx.estimator, &fx.kalman));
  EXPECT_EQ(c.rate_frames[core::kBoomSensor], 1u);
  EXPECT_NEAR(fx.frontend.last_rate_sample(core::kBoomSensor).rate_rad_s, 0.2, 1e-3);
}

TEST(RateFrames, ASensorOnSsiMaySendRateFramesToo) {
  core::MachineConfig m = machine_with_rates();
  m.sensors.sensor[core::kBoomSensor].pgn = core::SlopePgn::kSsi;
  SensorFrontend frontend(m.sensors);
  core::Estimator estimator(core::estimator_config(m));
  ASSERT_TRUE(frontend.handle(ari(0xE2, 0.3, 0.0, 100 * kMs), estimator, nullptr));
  EXPECT_EQ(frontend.counts().rate_frames[core::kBoomSensor], 1u);
}

/// Feeds every sensor's angle (all still) and the configured sensors' rates every 10 ms up to
/// t_end_ns; `rates_until_ns` stops the rate stream there.
void feed(Fixture& fx, std::int64_t from_ns, std::int64_t t_end_ns, std::int64_t rates_until_ns,
          double boom_rate = 0.0) {
  for (std::int64_t t = from_ns; t < t_end_ns; t += 10 * kMs) {
    for (const std::uint8_t a : {std::uint8_t{0xE2}, std::uint8_t{0xE3}, std::uint8_t{0xE5}})
      fx.frontend.handle(ssi2(a, 0.1, 0.0, t), fx.estimator, &fx.kalman);
    fx.frontend.handle(ssi2(0xE4, 0.0, -0.2, t), fx.estimator, &fx.kalman);
    if (t < rates_until_ns) {
      fx.frontend.handle(ari(0xE2, boom_rate, 0.0, t), fx.estimator, &fx.kalman);
      fx.frontend.handle(ari(0xE4, 0.0, 0.0, t), fx.estimator, &fx.kalman);
    }
  }
}

control::SupervisorInputs healthy_plc(std::int64_t now_ns) {
  control::SupervisorInputs in;
  in.now_ns = now_ns;
  in.plc.valid = true;
  in.plc.state = control::PlcState::kNeutral;
  in.plc.key_on = true;
  in.plc.last_valid_ns = now_ns;
  return in;
}

bool stale(const control::SupervisorOutput& o) {
  return (o.conditions & control::fault_bit(control::Fault::kSensorStale)) != 0;
}

TEST(RateFrames, AConfiguredRateStreamThatStopsIsAStaleSensorAndFaults) {
  Fixture fx;
  control::Supervisor sup(control::supervisor_config_from(fx.machine));
  const std::int64_t t0 = 1000 * kMs;
  const std::int64_t t1 = t0 + 500 * kMs;
  feed(fx, t0, t1, INT64_MAX);
  const core::EstimatedState& ok = fx.estimator.update(t1 - 5 * kMs, {false, false, false});
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(ok.health[i], core::SensorHealth::kOk) << i;
  EXPECT_TRUE(ok.valid);
  EXPECT_FALSE(stale(sup.update(ok, healthy_plc(t1 - 5 * kMs))));
  // The rates stop, the angles go on: within 2.5 periods it is still fine, after them the sensors
  // that promised rates (boom, bucket) are stale; the supervisor latches the first one.
  const std::int64_t t2 = t1 + 200 * kMs;
  feed(fx, t1, t2, t1);
  const std::int64_t last_rate = t1 - 10 * kMs;  // arrival of the last rate frame
  const core::EstimatedState& e0 = fx.estimator.update(last_rate + 24 * kMs, {false, false, false});
  EXPECT_EQ(e0.health[core::kBoomSensor], core::SensorHealth::kOk);
  const core::EstimatedState& e = fx.estimator.update(t2 - 5 * kMs, {false, false, false});
  EXPECT_EQ(e.health[core::kBoomSensor], core::SensorHealth::kRateStale);
  EXPECT_EQ(e.health[core::kBucketSensor], core::SensorHealth::kRateStale);
  EXPECT_EQ(e.health[core::kStickSensor], core::SensorHealth::kOk);  // it never promised rates
  EXPECT_FALSE(e.valid);
  EXPECT_STREQ(core::to_string(e.health[core::kBoomSensor]), "stale: no angular-rate frame for 2.5 periods");
  const control::SupervisorOutput o = sup.update(e, healthy_plc(t2 - 5 * kMs));
  EXPECT_TRUE(stale(o));
  EXPECT_EQ(o.enable_blocker, control::Fault::kSensorStale);  // an enable now is refused for it
  EXPECT_EQ(o.enable_blocker_joint, core::kBoomSensor);
  EXPECT_FALSE(o.motion_allowed);
  // The stream comes back: healthy again (the latch needs an explicit enable, as for any fault).
  feed(fx, t2, t2 + 50 * kMs, INT64_MAX);
  EXPECT_TRUE(fx.estimator.update(t2 + 45 * kMs, {false, false, false}).valid);
}

TEST(RateFrames, ARateStreamThatNeverCameIsStaleOnceTheAnglesHaveHadTheirGrace) {
  Fixture fx;
  const std::int64_t t0 = 1000 * kMs;
  feed(fx, t0, t0 + 20 * kMs, 0);  // angles only
  EXPECT_EQ(fx.estimator.update(t0 + 15 * kMs, {false, false, false}).health[core::kBoomSensor],
            core::SensorHealth::kOk);
  feed(fx, t0 + 20 * kMs, t0 + 100 * kMs, 0);
  const core::EstimatedState& e = fx.estimator.update(t0 + 95 * kMs, {false, false, false});
  EXPECT_EQ(e.health[core::kBoomSensor], core::SensorHealth::kRateStale);
  EXPECT_EQ(e.health[core::kCabSensor], core::SensorHealth::kOk);
}

TEST(RateFrames, AnImplausibleRateIsAJumpAndIsNotFed) {
  Fixture fx;
  const std::int64_t t0 = 1000 * kMs;
  feed(fx, t0, t0 + 300 * kMs, INT64_MAX);
  ASSERT_TRUE(fx.estimator.update(t0 + 295 * kMs, {false, false, false}).valid);
  const double omega_before = fx.kalman.update(t0 + 295 * kMs).omega[0];
  // The boom link turns with the boom joint alone: 4 rad/s (safety.max_sensor_rate_rad_s) is the
  // most it can; the bucket link's bound is three times that.
  ASSERT_DOUBLE_EQ(fx.machine.safety.max_sensor_rate_rad_s, 4.0);
  // (ARI carries at most 250 deg/s, 4.36 rad/s: beyond that a sensor sends the error indicator.)
  ASSERT_TRUE(fx.frontend.handle(ari(0xE2, 4.2, 0.0, t0 + 300 * kMs), fx.estimator, &fx.kalman));
  // The boom's 4.2 rad/s never reached the filter.
  EXPECT_EQ(fx.frontend.last_rate_sample(core::kBoomSensor).rate_rad_s, 0.0);
  EXPECT_NEAR(fx.kalman.update(t0 + 301 * kMs).omega[0], omega_before, 0.01);
  ASSERT_TRUE(fx.frontend.handle(ari(0xE4, 0.0, -4.2, t0 + 300 * kMs), fx.estimator, &fx.kalman));
  EXPECT_EQ(fx.frontend.counts().rate_implausible[core::kBoomSensor], 1u);
  EXPECT_EQ(fx.frontend.counts().rate_implausible[core::kBucketSensor], 0u);  // 4.2 < 12 rad/s
  const core::EstimatedState& e = fx.estimator.update(t0 + 302 * kMs, {false, false, false});
  EXPECT_EQ(e.health[core::kBoomSensor], core::SensorHealth::kJump);
  EXPECT_EQ(e.health[core::kBucketSensor], core::SensorHealth::kOk);
  control::Supervisor sup(control::supervisor_config_from(fx.machine));
  const control::SupervisorOutput o = sup.update(e, healthy_plc(t0 + 302 * kMs));
  EXPECT_EQ(o.enable_blocker, control::Fault::kSensorJump);
  EXPECT_EQ(o.enable_blocker_joint, core::kBoomSensor);
}

// ---- the machine-file key ------------------------------------------------------------------

std::string shipped() {
  std::ifstream in(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RateFrameKey, ShippedFilesSayNoRateFramesAndTheKeyRoundTrips) {
  for (const char* f : {"ze205e.yaml", "xe75d.yaml"}) {
    const core::MachineConfig m =
        core::load_machine_config(std::string(EXC_SOURCE_DIR "/config/machines/") + f);
    for (const core::SensorMapping& s : m.sensors.sensor) EXPECT_FALSE(s.rate_frame) << f;
  }
  core::MachineConfig m = machine_with_rates();
  const core::MachineConfig back = core::parse_machine_config(core::to_yaml_string(m), "memory");
  EXPECT_TRUE(back.sensors.sensor[core::kBoomSensor].rate_frame);
  EXPECT_FALSE(back.sensors.sensor[core::kStickSensor].rate_frame);
  EXPECT_TRUE(back.sensors.sensor[core::kBucketSensor].rate_frame);
  const core::EstimatorConfig ec = core::estimator_config(m);
  EXPECT_TRUE(ec.rate_frames[core::kBoomSensor]);
  EXPECT_FALSE(ec.rate_frames[core::kCabSensor]);
}

TEST(RateFrameKey, AFileWithoutTheKeyLoadsAsAnglesOnly) {
  std::string t = shipped();
  const std::string line = "    rate_frame: false  # true | false: also sends ARI (PGN 61482)\n";
  std::size_t n = 0;
  for (std::size_t at = t.find(line); at != std::string::npos; at = t.find(line)) {
    t.erase(at, line.size());
    ++n;
  }
  ASSERT_EQ(n, 4u);
  const core::MachineConfig m = core::parse_machine_config(t, "old.yaml");
  for (const core::SensorMapping& s : m.sensors.sensor) EXPECT_FALSE(s.rate_frame);
}

TEST(RateFrameKey, ABadValueIsRefusedAtItsPosition) {
  std::string t = shipped();
  // The bucket's (third) key.
  std::size_t at = 0;
  for (int k = 0; k < 3; ++k) at = t.find("rate_frame: false", k == 0 ? 0 : at + 1);
  ASSERT_NE(at, std::string::npos);
  t.replace(at, 17, "rate_frame: yes");
  const auto line = 1 + std::count(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  const std::size_t col = at - t.rfind('\n', at) + 12;  // the value, 1-based
  try {
    (void)core::parse_machine_config(t, "bad.yaml");
    ADD_FAILURE() << "rate_frame: yes accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key_path(), "sensors.bucket.rate_frame") << e.what();
    EXPECT_NE(e.rule().find("must be one of: true, false"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), static_cast<int>(col)) << e.what();
  }
  // Independent of the angle PGN: ssi with rate frames loads.
  std::string u = shipped();
  u.replace(u.find("pgn: ssi2"), 9, "pgn: ssi ");
  u.replace(u.find("rate_frame: false"), 17, "rate_frame: true ");
  const core::MachineConfig m = core::parse_machine_config(u, "ssi.yaml");
  EXPECT_EQ(m.sensors.sensor[core::kBoomSensor].pgn, core::SlopePgn::kSsi);
  EXPECT_TRUE(m.sensors.sensor[core::kBoomSensor].rate_frame);
}

}  // namespace
}  // namespace exc::daemon
