// The sensor-to-command age (how old the newest sensor sample is when its command frame
// leaves) and the sensor-group trigger (LoopRunner's Trigger::kSensorGroup), in
// lock-step on the simulated plant: the ages are what the sensors' period and reported latency make
// them, the trigger starts the cycles on the group (younger samples) and falls back to the timer
// when a sensor stops, so the loop goes on and the supervisor judges the staleness.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

struct Ages {
  double oldest_mean_ms = 0, oldest_max_ms = 0, newest_min_ms = 1e9;
  int cycles = 0;
};

Ages run_and_measure(Harness& h, int n) {
  Ages a;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    h.run(1);
    const SensorCommandAge& g = h.loop.sensor_command_age();
    if (!g.valid) continue;
    ++a.cycles;
    const double oldest = static_cast<double>(g.oldest_ns) * 1e-6;
    sum += oldest;
    a.oldest_max_ms = std::max(a.oldest_max_ms, oldest);
    a.newest_min_ms = std::min(a.newest_min_ms, static_cast<double>(g.newest_ns) * 1e-6);
  }
  a.oldest_mean_ms = a.cycles > 0 ? sum / a.cycles : 0.0;
  return a;
}

// The inclinometers' own latency byte (their output filter's group delay) on the plant: the
// estimator dates each sample that much before its arrival.
constexpr double kReportedLatencyMs = 8.0;

TEST(SensorCommandAge, IsBoundedByTheSensorPeriodAndItsLatency) {
  Harness h;
  h.run(30);
  const Ages a = run_and_measure(h, 300);
  const double sensor_period_ms = h.machine.sensors.sensor[0].period_s * 1e3;
  std::printf("timer: oldest sample at the send %.2f ms mean, %.2f max; newest at least %.2f ms\n",
              a.oldest_mean_ms, a.oldest_max_ms, a.newest_min_ms);
  ASSERT_EQ(a.cycles, 300) << "every sensor reports every cycle";
  // No sample can be younger than the latency its sensor reports, nor (on time) older than one of
  // its periods plus that latency plus the CAN delay and the loop's own period of waiting (the
  // free-running timer is not locked to the sensors' phase).
  EXPECT_GE(a.newest_min_ms, kReportedLatencyMs);
  EXPECT_LE(a.oldest_max_ms, sensor_period_ms + kReportedLatencyMs + h.period_s() * 1e3);
}

TEST(SensorGroupTrigger, StartsTheCycleOnTheGroupWithYoungerSamples) {
  Harness timer;
  timer.run(30);
  const Ages t = run_and_measure(timer, 300);
  Harness group;
  group.runner.set_trigger(Trigger::kSensorGroup);
  group.run(30);
  const Ages g = run_and_measure(group, 300);
  std::printf("oldest sample at the send: timer %.2f ms mean (max %.2f), sensor group %.2f ms (max %.2f)\n",
              t.oldest_mean_ms, t.oldest_max_ms, g.oldest_mean_ms, g.oldest_max_ms);
  ASSERT_EQ(g.cycles, 300);
  EXPECT_LT(g.oldest_mean_ms, t.oldest_mean_ms);
  // While the cycles lock to the group's phase a cycle may wait up to the timer's deadline plus the
  // trigger's grace (a fifth of a period).
  EXPECT_LE(g.oldest_max_ms,
            (group.machine.sensors.sensor[0].period_s + 1.2 * group.period_s()) * 1e3 + kReportedLatencyMs);
  EXPECT_EQ(group.loop.supervision().fault, control::Fault::kNone);
}

TEST(SensorGroupTrigger, ALostSensorFallsBackToTheTimerAndTheSupervisorStops) {
  Harness h;
  h.runner.set_trigger(Trigger::kSensorGroup);
  h.engage();
  ASSERT_EQ(h.loop.supervision().fault, control::Fault::kNone);
  const std::int64_t cycles0 = h.loop.counts().cycles;
  const std::int64_t t0 = h.sim.truth().time_ns;
  h.sim.set_sensor_fault(1, sim::SensorFault::kStopped);  // the stick's inclinometer goes silent
  h.run(100);
  const double elapsed_s = static_cast<double>(h.sim.truth().time_ns - t0) * 1e-9;
  // 100 cycles still ran, each at most a period and the trigger's grace (a fifth) after the last.
  EXPECT_EQ(h.loop.counts().cycles - cycles0, 100);
  EXPECT_LE(elapsed_s, 100 * 1.2 * h.period_s() + 1e-9);
  EXPECT_EQ(h.loop.supervision().fault, control::Fault::kSensorStale);
  EXPECT_TRUE(h.neutral());
}

}  // namespace
}  // namespace exc::daemon::testing
