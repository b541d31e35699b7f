// The pacer on a fake clock: the schedule, lateness and late cycles, no burst after a late cycle.
#include "pacer.hpp"
#include "rt_stats.hpp"

#include <gtest/gtest.h>

namespace exc::daemon {
namespace {

// A fake CLOCK_MONOTONIC: sleeping jumps to the deadline plus a wake-up latency; "work" advances it.
std::int64_t g_now = 0;
std::int64_t g_latency = 0;
int g_sleeps = 0;
std::int64_t fake_now() noexcept {
  return g_now;
}
void fake_sleep_until(std::int64_t deadline) noexcept {
  ++g_sleeps;
  if (deadline > g_now) g_now = deadline;
  g_now += g_latency;
}

constexpr std::int64_t kPeriod = 10'000'000;

struct PacerTest : ::testing::Test {
  void SetUp() override {
    g_now = 1'000'000'000;
    g_latency = 50'000;  // 50 us wake-up latency
    g_sleeps = 0;
  }
};

TEST_F(PacerTest, SleepsToAbsoluteDeadlinesAndMeasuresJitter) {
  Pacer p(kPeriod, fake_now, fake_sleep_until);
  p.start(g_now);
  const std::int64_t t0 = g_now;
  for (int i = 0; i < 100; ++i) {
    g_now += 3'000'000;  // 3 ms of work
    EXPECT_EQ(p.wait(), 0);
  }
  EXPECT_EQ(p.stats().late_cycles, 0);
  EXPECT_EQ(p.stats().missed_deadlines, 0);
  EXPECT_EQ(p.stats().cycles, 100);
  EXPECT_EQ(p.stats().last_lateness_ns, 50'000);
  EXPECT_EQ(p.stats().max_lateness_ns, 50'000);
  // Absolute deadlines: latency does not accumulate into drift.
  EXPECT_EQ(g_now, t0 + 100 * kPeriod + 50'000);
}

TEST_F(PacerTest, AStallIsOneLateCycleWithItsLatenessAndTheScheduleSkipsInsteadOfBursting) {
  Pacer p(kPeriod, fake_now, fake_sleep_until);
  p.start(g_now);
  p.wait();
  const std::int64_t deadline = p.deadline_ns();
  g_now += 35'000'000;  // a 35 ms cycle runs past its deadline and the two after it
  EXPECT_EQ(p.wait(), 3);
  EXPECT_EQ(p.stats().missed_deadlines, 3);
  // One late cycle, late by the time since the deadline it was due at (not three overruns).
  EXPECT_EQ(p.stats().late_cycles, 1);
  EXPECT_EQ(p.stats().last_lateness_ns, 3 * kPeriod + 50'000);
  EXPECT_EQ(p.stats().max_lateness_ns, 3 * kPeriod + 50'000);
  // It woke on the first deadline still in the future, not on the missed ones.
  EXPECT_EQ(g_now, deadline + 3 * kPeriod + 50'000);
  // The next, on-time cycle sleeps a full period again and is not late.
  const std::int64_t before = g_now;
  g_now += 1'000'000;
  EXPECT_EQ(p.wait(), 0);
  EXPECT_EQ(g_now - before, kPeriod);
  EXPECT_EQ(p.stats().late_cycles, 1);
  EXPECT_EQ(p.stats().last_lateness_ns, 50'000);
}

TEST_F(PacerTest, ACycleIsLateOnlyBeyondAFifthOfAPeriod) {
  Pacer p(kPeriod, fake_now, fake_sleep_until);
  p.start(g_now);
  g_latency = kPeriod / 5;  // exactly at the threshold: on time
  p.wait();
  EXPECT_EQ(p.stats().late_cycles, 0);
  g_latency = kPeriod / 5 + 1;
  p.wait();
  EXPECT_EQ(p.stats().late_cycles, 1);
  EXPECT_EQ(p.stats().max_lateness_ns, kPeriod / 5 + 1);
}

TEST(LatencyHistogram, PercentilesAreBucketUpperEdgesCappedByTheExactMaximum) {
  LatencyHistogram h;
  EXPECT_EQ(h.percentile_ns(0.99), 0);
  for (int i = 0; i < 99; ++i) h.add(45'000);  // 45 us: the 40-50 us bucket
  h.add(30'000'000);                           // one 30 ms stall: a 0.5 ms coarse bucket
  EXPECT_EQ(h.count(), 100);
  EXPECT_EQ(h.percentile_ns(0.5), 50'000);
  EXPECT_EQ(h.percentile_ns(0.99), 50'000);  // 99 of 100 are at most 50 us
  EXPECT_EQ(h.percentile_ns(1.0), 30'000'000);
  EXPECT_EQ(h.max_ns(), 30'000'000);
  h.add(400'000'000);  // beyond the last bucket: the maximum is still exact
  EXPECT_EQ(h.percentile_ns(1.0), 400'000'000);
  h.add(-5);  // a negative duration counts as 0
  EXPECT_EQ(h.percentile_ns(0.0), 10'000);
}

TEST(RealtimeStats, LatenessClassesAreThoseOfTheWire) {
  RealtimeStats r;
  for (std::int64_t ns :
       {0LL, 499'999LL, 500'000LL, 1'500'000LL, 4'000'000LL, 9'999'999LL, 10'000'000LL, 80'000'000LL})
    r.add_lateness(ns);
  const std::array<std::int64_t, 6> want{2, 1, 1, 1, 1, 2};
  EXPECT_EQ(r.lateness_classes, want);
  EXPECT_EQ(r.lateness.count(), 8);
}

TEST_F(PacerTest, TheRealClockSleepsToo) {
  Pacer p(1'000'000);
  const std::int64_t t0 = monotonic_ns();
  p.start(t0);
  p.wait();
  p.wait();
  EXPECT_GE(monotonic_ns() - t0, 2'000'000);  // at least the two periods, whatever the load
}

}  // namespace
}  // namespace exc::daemon
