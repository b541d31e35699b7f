// The goal state machine (exc/control/goal.hpp): every (from, to) pair of GoalState against the
// table written out here independently of the implementation, and the handle's rules built on
// it — one goal at a time, exactly one outcome, a reason with every step.
#include <gtest/gtest.h>

#include <array>
#include <string>

#include "exc/control/goal.hpp"

namespace exc::control {
namespace {

constexpr int kN = static_cast<int>(GoalState::kCount);
using S = GoalState;

// allowed[from][to], rows and columns in GoalState order:
//                 none plan acc  exec canc succ abrt cncl rej
constexpr std::array<std::array<bool, kN>, kN> kTable{{
    /* none     */ {{0, 1, 1, 0, 0, 0, 0, 0, 1}},
    /* planning */ {{0, 0, 1, 1, 0, 0, 1, 1, 1}},
    /* accepted */ {{0, 0, 0, 1, 1, 1, 1, 1, 0}},
    /* executing*/ {{0, 1, 0, 0, 1, 1, 1, 1, 0}},
    /* cancelling*/ {{0, 0, 0, 0, 0, 0, 1, 1, 0}},
    /* succeeded*/ {{0, 1, 1, 0, 0, 0, 0, 0, 1}},
    /* aborted  */ {{0, 1, 1, 0, 0, 0, 0, 0, 1}},
    /* cancelled*/ {{0, 1, 1, 0, 0, 0, 0, 0, 1}},
    /* rejected */ {{0, 1, 1, 0, 0, 0, 0, 0, 1}},
}};

TEST(GoalState, EveryTransitionIsAllowedOrRefusedAsTheTableSays) {
  int allowed = 0;
  for (int f = 0; f < kN; ++f) {
    for (int t = 0; t < kN; ++t) {
      const auto from = static_cast<S>(f), to = static_cast<S>(t);
      EXPECT_EQ(transition_allowed(from, to), kTable[f][t]) << to_string(from) << " -> " << to_string(to);
      allowed += kTable[f][t] ? 1 : 0;
    }
  }
  EXPECT_EQ(allowed, 32);
  EXPECT_FALSE(transition_allowed(S::kCount, S::kNone));
}

// A handle brought into `from` through allowed steps (kNone: a fresh handle).
GoalHandle in_state(S from) {
  GoalHandle g;
  switch (from) {
    case S::kNone:
      break;
    case S::kPlanning:
    case S::kAccepted:
    case S::kRejected:
      EXPECT_TRUE(g.start(GoalKind::kDig, from, "start"));
      break;
    case S::kExecuting:
    case S::kCancelling:
    case S::kSucceeded:
    case S::kAborted:
    case S::kCancelled:
      EXPECT_TRUE(g.start(GoalKind::kDig, S::kAccepted, "start"));
      EXPECT_TRUE(g.to(S::kExecuting, "executing"));
      if (from != S::kExecuting) {
        EXPECT_TRUE(g.to(from, "end"));
      }
      break;
    case S::kCount:
      break;
  }
  EXPECT_EQ(g.state(), from);
  EXPECT_EQ(g.refused(), 0u);
  return g;
}

TEST(GoalHandle, EveryStepFromEveryStateFollowsTheTable) {
  for (int f = 0; f < kN; ++f) {
    for (int t = 0; t < kN; ++t) {
      const auto from = static_cast<S>(f), to = static_cast<S>(t);
      GoalHandle g = in_state(from);
      const bool is_start = !g.live();
      const std::string reason_before = g.reason();
      // From no goal or an ended one only start() begins a goal; within a goal only to() moves it.
      const bool ok = is_start ? g.start(GoalKind::kGrade, to, "next") : g.to(to, "next");
      EXPECT_EQ(ok, kTable[f][t]) << to_string(from) << " -> " << to_string(to);
      EXPECT_EQ(g.state(), ok ? to : from);
      EXPECT_EQ(std::string(g.reason()), ok ? std::string("next") : reason_before);
      EXPECT_EQ(g.refused(), ok ? 0u : 1u);
      // A live goal never jumps to a new start: to() refuses a move out of an ended goal.
      if (!g.live() && g.state() != S::kNone) {
        EXPECT_FALSE(g.to(S::kExecuting, "x"));
      }
    }
  }
}

TEST(GoalHandle, AGoalEndsExactlyOnceWithItsReason) {
  GoalHandle g;
  ASSERT_TRUE(g.start(GoalKind::kTrajectory, S::kAccepted, "trajectory accepted"));
  EXPECT_TRUE(g.live(GoalKind::kTrajectory));
  EXPECT_FALSE(g.live(GoalKind::kDig));
  EXPECT_FALSE(g.start(GoalKind::kDig, S::kPlanning, "second")) << "one goal at a time";
  ASSERT_TRUE(g.to(S::kCancelling, "cancelling: decelerating"));
  EXPECT_FALSE(g.succeed("finished")) << "a cancelled goal does not succeed";
  ASSERT_TRUE(g.cancel("cancelled: at rest"));
  EXPECT_STREQ(g.reason(), "cancelled: at rest");
  EXPECT_FALSE(g.abort("late fault")) << "the outcome is final";
  EXPECT_FALSE(g.cancel("again"));
  EXPECT_STREQ(g.reason(), "cancelled: at rest");
  EXPECT_EQ(g.refused(), 4u);
  EXPECT_FALSE(g.live());
  ASSERT_TRUE(g.start(GoalKind::kDig, S::kPlanning, "dig: planning")) << "a new goal after the end";
  EXPECT_EQ(g.kind(), GoalKind::kDig);
  EXPECT_FALSE(g.start(GoalKind::kNone, S::kAccepted, "x"));
}

TEST(GoalHandle, EachKindHasTheModeThatExecutesIt) {
  EXPECT_EQ(goal_mode(GoalKind::kTrajectory), Mode::kTrajectory);
  EXPECT_EQ(goal_mode(GoalKind::kCalibrationSweep), Mode::kCalibrationSweep);
  EXPECT_EQ(goal_mode(GoalKind::kDig), Mode::kDig);
  EXPECT_EQ(goal_mode(GoalKind::kGrade), Mode::kGrade);
  EXPECT_EQ(goal_mode(GoalKind::kNone), Mode::kNeutral);
  EXPECT_EQ(std::string(to_string(GoalState::kCancelling)), "cancelling");
}

}  // namespace
}  // namespace exc::control
