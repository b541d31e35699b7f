// What the daemon says about its sensors, on the simulated excavator through CAN frames: a sensor
// never heard has no age and gives no pose (EXC_STATE: sensor_age_s +infinity, theta NaN, the
// reason naming the sensor), and every sensor fault's text names the sensor, its age or value and
// the limit, on EXC_STATE and on the task status of the enable it refuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "exc/control/modes.hpp"
#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

using control::Fault;

// A bus on which nothing is ever heard (unplugged harness): sends succeed, nothing arrives.
class SilentBus final : public can::CanBus {
 public:
  can::IoStatus send(const can::CanFrame&) noexcept override { return can::IoStatus::kOk; }
  can::IoStatus receive(can::CanFrame&, std::int64_t) noexcept override { return can::IoStatus::kTimeout; }
  std::size_t drain(std::span<can::CanFrame>) noexcept override { return 0; }
  [[nodiscard]] can::BusStats stats() const noexcept override { return {}; }
  [[nodiscard]] can::BusState state() const noexcept override { return can::BusState::kActive; }
};

void expect_no_pose(const lcm::ArmStateSnapshot& s) {
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(s.sensor_health[i], static_cast<std::int8_t>(core::SensorHealth::kNeverSeen)) << i;
    EXPECT_TRUE(std::isinf(s.sensor_age_s[i]) && s.sensor_age_s[i] > 0) << i << ": " << s.sensor_age_s[i];
  }
  for (std::size_t j = 0; j < 3; ++j) EXPECT_TRUE(std::isnan(s.theta[j])) << j << ": " << s.theta[j];
  EXPECT_TRUE(std::isnan(s.tip_x));
  EXPECT_TRUE(std::isnan(s.tip_z));
  EXPECT_FALSE(s.enabled);
}

TEST(SensorReport, OnABusWithNoFramesThereIsNoPoseAndEverySensorIsNeverHeard) {
  const core::MachineConfig m = load_machine(kDefaultMachineFile, 0);
  SilentBus bus;
  InjectedCommands commands;
  RecordingSink sink;
  ControlLoop loop(m, bus, commands, sink);
  const std::int64_t period = control_period_ns(m);
  for (int i = 1; i <= 100; ++i) loop.cycle(i * period, PacerStats{});
  EXPECT_FALSE(loop.estimate().valid);
  expect_no_pose(sink.last_state);
  // Nothing at all is heard: the first thing an enable would be refused for is the PLC's silence.
  EXPECT_EQ(sink.last_state.fault_code, static_cast<std::int32_t>(Fault::kPlcStatusStale));
  std::printf("silent bus: fault_text \"%s\"\n", sink.last_state.fault_text.data());
  EXPECT_TRUE(
      std::all_of(sink.last_state.duty.begin(), sink.last_state.duty.end(), [](double d) { return d == 0; }));
}

TEST(SensorReport, SensorsThatNeverReportAreNamedAndRefuseTheEnable) {
  Harness h;
  for (int i = 0; i < 4; ++i) h.sim.set_sensor_fault(i, sim::SensorFault::kStopped);
  h.run_s(0.5);  // the PLC reports, no inclinometer does
  expect_no_pose(h.sink.last_state);
  EXPECT_EQ(h.sink.last_state.fault_code, static_cast<std::int32_t>(Fault::kSensorMissing));
  EXPECT_STREQ(h.sink.last_state.fault_text.data(), "boom inclinometer missing: never heard since start-up");
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  h.run(2);
  EXPECT_FALSE(h.sink.last_state.enabled);
  EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(h.sink.last_status.message.data(), "boom inclinometer missing: never heard since start-up");
  h.run_s(0.5);
  EXPECT_TRUE(h.neutral());
}

TEST(SensorReport, AStaleSensorsFaultNamesItItsAgeAndTheLimit) {
  Harness h;
  h.engage();
  h.commands.teleop({0.0, 0.4, 0.0}, true);
  h.run_s(0.3);
  ASSERT_FALSE(h.neutral());
  h.sim.set_sensor_fault(2, sim::SensorFault::kStopped);  // the bucket's cable cut
  for (int i = 0; i < 20 && h.loop.supervision().fault == Fault::kNone; ++i) h.run(1);
  ASSERT_EQ(h.loop.supervision().fault, Fault::kSensorStale);
  const std::string text = h.sink.last_state.fault_text.data();
  std::printf("stale bucket: \"%s\"\n", text.c_str());
  const double limit_ms = 1e3 * h.machine.safety.sensor_stale_periods * h.machine.sensors.sensor[2].period_s;
  char limit[32];
  std::snprintf(limit, sizeof limit, "(limit %.0f ms)", limit_ms);
  EXPECT_EQ(text.rfind("bucket inclinometer stale: last sample ", 0), 0u) << text;
  EXPECT_NE(text.find(limit), std::string::npos) << text;
  // The age it names is the one that latched: above the limit, by less than a cycle and a period.
  int age_ms = -1;
  ASSERT_EQ(std::sscanf(text.c_str(), "bucket inclinometer stale: last sample %d ms ago", &age_ms), 1)
      << text;
  EXPECT_GT(age_ms, limit_ms);
  EXPECT_LE(age_ms, limit_ms + 1e3 * (h.period_s() + h.machine.sensors.sensor[2].period_s));
  // Repaired, an explicit enable engages again.
  h.sim.set_sensor_fault(2, sim::SensorFault::kNone);
  h.run_s(0.2);
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  h.run_s(0.1);
  EXPECT_TRUE(h.sink.last_state.enabled) << h.sink.last_status.message.data();
}

}  // namespace
}  // namespace exc::daemon::testing
