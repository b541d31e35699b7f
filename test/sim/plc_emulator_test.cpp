#include "exc/sim/plc_emulator.hpp"

#include <gtest/gtest.h>

namespace exc::sim {
namespace {

using exc::can::PlcState;
constexpr std::int64_t kMs = 1'000'000;

struct Daemon {
  std::uint8_t counter = 0;
  exc::can::CanFrame frame(std::int16_t boom, bool enable) {
    exc::can::PlcCommand c;
    c.duty = {boom, static_cast<std::int16_t>(-boom), 0};
    c.enable = enable;
    c.counter = counter;
    counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
    return exc::can::encode_plc_command(c);
  }
};

PlcEmulator make() {
  return PlcEmulator(50 * kMs, 20 * kMs, 3 * kMs);
}

TEST(PlcEmulator, EnableHandshakeAppliesDuties) {
  PlcEmulator plc = make();
  Daemon d;
  EXPECT_EQ(plc.state(), PlcState::kNeutral);
  plc.on_frame(d.frame(500, false), 0);
  EXPECT_EQ(plc.state(), PlcState::kNeutral);
  EXPECT_EQ(plc.applied_duty()[0], 0.0);
  plc.on_frame(d.frame(500, true), 10 * kMs);
  EXPECT_EQ(plc.state(), PlcState::kEnabled);
  EXPECT_DOUBLE_EQ(plc.applied_duty()[0], 0.5);
  EXPECT_DOUBLE_EQ(plc.applied_duty()[1], -0.5);
  plc.on_frame(d.frame(500, false), 20 * kMs);
  EXPECT_EQ(plc.state(), PlcState::kNeutral);
  EXPECT_EQ(plc.applied_duty()[0], 0.0);
}

TEST(PlcEmulator, WatchdogNeutralises50msAfterTheLastValidFrameAndLatches) {
  PlcEmulator plc = make();
  Daemon d;
  exc::can::CanFrame status;
  plc.on_frame(d.frame(0, false), 0);
  plc.on_frame(d.frame(300, true), 10 * kMs);
  for (std::int64_t t = 11; t <= 59; ++t) (void)plc.update(t * kMs, status);
  EXPECT_EQ(plc.state(), PlcState::kEnabled);  // 49 ms after the last frame
  (void)plc.update(60 * kMs, status);
  EXPECT_EQ(plc.state(), PlcState::kWatchdogTripped);
  EXPECT_EQ(plc.applied_duty()[0], 0.0);
  EXPECT_EQ(plc.counters().watchdog_trips, 1u);
  // Frames with enable still set do not re-enable: a new rising edge is needed.
  plc.on_frame(d.frame(300, true), 70 * kMs);
  EXPECT_EQ(plc.state(), PlcState::kWatchdogTripped);
  plc.on_frame(d.frame(0, false), 80 * kMs);
  plc.on_frame(d.frame(300, true), 90 * kMs);
  EXPECT_EQ(plc.state(), PlcState::kEnabled);
}

TEST(PlcEmulator, BadCrcAndStaleCounterDoNotFeedTheWatchdog) {
  PlcEmulator plc = make();
  Daemon d;
  exc::can::CanFrame status;
  plc.on_frame(d.frame(0, false), 0);
  plc.on_frame(d.frame(200, true), 10 * kMs);
  exc::can::CanFrame bad = d.frame(200, true);
  bad.data[7] ^= 0x01;
  plc.on_frame(bad, 30 * kMs);
  const exc::can::CanFrame good = d.frame(200, true);
  plc.on_frame(good, 40 * kMs);
  plc.on_frame(good, 50 * kMs);  // repeated counter: stale
  EXPECT_EQ(plc.counters().bad_frame, 1u);
  EXPECT_EQ(plc.counters().stale_counter, 1u);
  EXPECT_EQ(plc.last_valid_ns(), 40 * kMs);
  (void)plc.update(89 * kMs, status);
  EXPECT_EQ(plc.state(), PlcState::kEnabled);
  (void)plc.update(90 * kMs, status);
  EXPECT_EQ(plc.state(), PlcState::kWatchdogTripped);
}

TEST(PlcEmulator, EStopLatchesNeutral) {
  PlcEmulator plc = make();
  Daemon d;
  plc.on_frame(d.frame(0, false), 0);
  plc.on_frame(d.frame(400, true), 10 * kMs);
  plc.set_estop(true);
  EXPECT_EQ(plc.state(), PlcState::kEStop);
  plc.on_frame(d.frame(400, true), 20 * kMs);
  EXPECT_EQ(plc.applied_duty()[0], 0.0);
  plc.set_estop(false);
  EXPECT_EQ(plc.state(), PlcState::kNeutral);
}

TEST(PlcEmulator, StatusFramesEvery20msWithFlags) {
  PlcEmulator plc = make();
  plc.set_operator_lever(true);
  int n = 0;
  exc::can::CanFrame f;
  exc::can::PlcStatus s;
  for (std::int64_t t = 1; t <= 100; ++t)
    if (plc.update(t * kMs, f)) {
      ++n;
      ASSERT_EQ(exc::can::decode_plc_status(f, s), exc::can::DecodeStatus::kOk);
    }
  EXPECT_EQ(n, 5);
  EXPECT_TRUE(s.operator_lever);
  EXPECT_TRUE(s.key_on);
  EXPECT_EQ(s.counter, 4);
  EXPECT_EQ(exc::can::parse_id(f.id).source, exc::can::kPlcAddress);
}

}  // namespace
}  // namespace exc::sim
