#include "exc/control/goal.hpp"

namespace exc::control {

const char* to_string(GoalKind k) noexcept {
  switch (k) {
    case GoalKind::kNone:
      return "none";
    case GoalKind::kTrajectory:
      return "trajectory";
    case GoalKind::kCalibrationSweep:
      return "calibration sweep";
    case GoalKind::kDig:
      return "dig";
    case GoalKind::kGrade:
      return "grade";
  }
  return "unknown";
}

const char* to_string(GoalState s) noexcept {
  switch (s) {
    case GoalState::kNone:
      return "none";
    case GoalState::kPlanning:
      return "planning";
    case GoalState::kAccepted:
      return "accepted";
    case GoalState::kExecuting:
      return "executing";
    case GoalState::kCancelling:
      return "cancelling";
    case GoalState::kSucceeded:
      return "succeeded";
    case GoalState::kAborted:
      return "aborted";
    case GoalState::kCancelled:
      return "cancelled";
    case GoalState::kRejected:
      return "rejected";
    case GoalState::kCount:
      break;
  }
  return "unknown";
}

bool transition_allowed(GoalState from, GoalState to) noexcept {
  using S = GoalState;
  const bool outcome = to == S::kSucceeded || to == S::kAborted || to == S::kCancelled;
  switch (from) {
    case S::kNone:
    case S::kSucceeded:
    case S::kAborted:
    case S::kCancelled:
    case S::kRejected:
      // Only a new goal's start.
      return to == S::kPlanning || to == S::kAccepted || to == S::kRejected;
    case S::kPlanning:
      // Nothing moves while a plan is computed: there is no path to decelerate on, and nothing
      // to succeed at.
      return to == S::kAccepted || to == S::kExecuting || to == S::kRejected || to == S::kAborted ||
             to == S::kCancelled;
    case S::kAccepted:
      return to == S::kExecuting || to == S::kCancelling || outcome;
    case S::kExecuting:
      return to == S::kPlanning || to == S::kCancelling || outcome;
    case S::kCancelling:
      return to == S::kCancelled || to == S::kAborted;
    case S::kCount:
      break;
  }
  return false;
}

Mode goal_mode(GoalKind k) noexcept {
  switch (k) {
    case GoalKind::kTrajectory:
      return Mode::kTrajectory;
    case GoalKind::kCalibrationSweep:
      return Mode::kCalibrationSweep;
    case GoalKind::kDig:
      return Mode::kDig;
    case GoalKind::kGrade:
      return Mode::kGrade;
    case GoalKind::kNone:
      break;
  }
  return Mode::kNeutral;
}

bool GoalHandle::start(GoalKind kind, GoalState first, const char* reason) noexcept {
  if (live() || kind == GoalKind::kNone ||
      !(first == GoalState::kPlanning || first == GoalState::kAccepted || first == GoalState::kRejected)) {
    ++refused_;
    return false;
  }
  kind_ = kind;
  state_ = first;
  reason_ = reason;
  return true;
}

bool GoalHandle::to(GoalState next, const char* reason) noexcept {
  // A start is start()'s: from an ended goal `to` only refuses (an outcome happens once).
  if (!live() || !transition_allowed(state_, next)) {
    ++refused_;
    return false;
  }
  state_ = next;
  reason_ = reason;
  return true;
}

}  // namespace exc::control
