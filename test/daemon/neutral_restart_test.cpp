// Motion resumes only from a neutral command after any interruption (docs/SAFETY.md "Restart
// from neutral", supervisor rule 9): the daemon's loop on the simulated excavator, driven through
// CAN frames, judged by the plant's truth. Each scenario interrupts a boom motion, then holds the
// stick deflected with the deadman pressed: the boom must stay where it stopped until the
// operator has sent a centred sample, and move again after it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "exc/control/modes.hpp"
#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

using control::Fault;

constexpr std::array<double, 3> kBoomUp{0.6, 0.0, 0.0};
constexpr std::array<double, 3> kCentred{0.0, 0.0, 0.0};

double boom(const Harness& h) {
  return h.sim.truth().theta_rad[0];
}

// The boom moves under a deflected stick (the scenario starts from a moving arm).
void move_boom(Harness& h) {
  h.commands.teleop(kBoomUp, true);
  const double b0 = boom(h);
  h.run_s(0.5);
  ASSERT_GT(std::abs(boom(h) - b0), 0.02) << "the boom did not move before the interruption";
}

// After the interruption (and the valves' run-down), the stick held deflected with the deadman
// pressed for 1 s: the true boom stays put and the reason is kSticksNotCentred; then a centred
// sample arms and the deflection drives again.
void expect_waits_for_neutral(Harness& h, const char* what) {
  h.commands.teleop(kBoomUp, true);
  h.run_s(0.3);  // let the valves and the boom settle from the stop
  const double b0 = boom(h);
  bool frames = false;
  for (int i = 0; i < 100; ++i) {
    h.run(1);
    if (!h.neutral()) frames = true;
  }
  const double drift = std::abs(boom(h) - b0);
  std::printf("%s: stick deflected, deadman held for 1 s: true boom moved %.4f rad\n", what, drift);
  EXPECT_FALSE(frames) << what << ": a duty before a centred sample";
  // The valves stay shut; what the truth still shows is the loaded boom settling on its oil after
  // the stop (up to 0.005 rad in that second, measured), against 0.23-0.28 rad driven by the
  // deflected stick before this rule.
  EXPECT_LT(drift, 0.02) << what;
  EXPECT_EQ(h.loop.supervision().inhibit, Fault::kSticksNotCentred)
      << what << ": " << control::to_string(h.loop.supervision().inhibit);
  h.commands.teleop(kCentred, true);
  h.run(2);
  h.commands.teleop(kBoomUp, true);
  const double b1 = boom(h);
  h.run_s(0.5);
  EXPECT_GT(std::abs(boom(h) - b1), 0.02) << what << ": a centred sample did not re-arm";
}

TEST(RestartFromNeutral, DeadmanReleasedAndPressedAgainWithTheStickDeflected) {
  Harness h;
  h.engage();
  move_boom(h);
  h.commands.teleop(kBoomUp, false);  // the deadman let go, the stick stays over
  h.run_s(0.2);
  EXPECT_TRUE(h.neutral());
  expect_waits_for_neutral(h, "deadman re-pressed");
}

TEST(RestartFromNeutral, AfterATeleopTimeoutTheReArmedDeadmanWithTheStickDeflected) {
  Harness h;
  h.engage();
  move_boom(h);
  h.commands.silence();  // the radio link drops
  h.run_s(0.4);
  EXPECT_EQ(h.loop.supervision().inhibit, Fault::kTeleopTimeout);
  h.commands.teleop(kBoomUp, false);  // the link is back; the operator re-arms the deadman
  h.run(3);
  expect_waits_for_neutral(h, "teleop timeout");
}

TEST(RestartFromNeutral, ARepeatedEnableWhileEngagedAsksForCentredSticks) {
  Harness h;
  h.engage();
  move_boom(h);
  h.commands.task(lcm::TaskKind::kEnable);  // enable again, stick still over
  h.run(1);
  EXPECT_TRUE(h.neutral()) << "a repeated enable is an interruption: neutral in its cycle";
  EXPECT_TRUE(h.loop.supervision().engaged);
  expect_waits_for_neutral(h, "repeated enable");
}

TEST(RestartFromNeutral, DisableThenEnableDoesNotCountTheSampleHeldFromBefore) {
  Harness h;
  h.engage();
  // The last sample before the stop is centred with the deadman held (a single sample: the loop
  // keeps it, still younger than the teleop timeout when the enable comes).
  h.commands.teleop(kCentred, true, /*streaming=*/false);
  h.run(2);
  h.commands.task(lcm::TaskKind::kDisable);
  h.run(3);
  h.commands.task(lcm::TaskKind::kEnable);
  h.run(1);
  ASSERT_TRUE(h.loop.supervision().engaged);
  expect_waits_for_neutral(h, "disable, enable");
}

TEST(RestartFromNeutral, AFaultThenEnableWaitsForACentredSampleAfterTheEnable) {
  Harness h;
  h.engage();
  h.commands.teleop(kCentred, true);
  h.run(5);
  h.sim.set_operator_lever(true);  // the cab operator moves a lever: latched fault
  h.run(5);
  ASSERT_EQ(h.loop.supervision().fault, Fault::kOperatorOverride);
  h.sim.set_operator_lever(false);
  h.run(5);
  h.commands.teleop(kCentred, true, /*streaming=*/false);  // the sample held at the enable
  h.run(1);
  h.commands.task(lcm::TaskKind::kEnable);
  h.run(1);
  ASSERT_TRUE(h.loop.supervision().engaged) << control::to_string(h.loop.supervision().enable_blocker);
  expect_waits_for_neutral(h, "fault, enable");
}

}  // namespace
}  // namespace exc::daemon::testing
