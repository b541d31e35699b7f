// A task as a goal (in the spirit of ros2_control's / ROS 2 actions' goal handles): a trajectory,
// a calibration sweep, a dig or a grade, accepted once, executed by the one controller of its kind
// (goal_controller), ended by exactly one outcome — succeeded, aborted or cancelled — with a
// reason, or rejected before it ran.
//
// The goal's state is one enum; transition_allowed() is its whole table (test/control/goal_test.cpp
// checks every pair):
//
//   (none or ended) --start--> kPlanning | kAccepted | kRejected
//   kPlanning   -> kAccepted  (the plan is loaded)      kExecuting (a dig's next cycle, planned)
//               -> kRejected  (the first plan failed)   kAborted / kCancelled (a stop, a cancel)
//   kAccepted   -> kExecuting (its controller drives)   kCancelling (a cancel: decelerate)
//               -> kSucceeded / kAborted / kCancelled
//   kExecuting  -> kPlanning  (a dig between cycles)    kCancelling
//               -> kSucceeded / kAborted / kCancelled
//   kCancelling -> kCancelled (at rest) / kAborted (a stop or a violation meanwhile)
//   kSucceeded, kAborted, kCancelled, kRejected: terminal; only a new goal's start leaves them.
//
// The daemon's task status (task_status_t) shows a goal as ACCEPTED (kPlanning, kAccepted),
// RUNNING (kExecuting, kCancelling), SUCCEEDED, FAILED (kAborted), CANCELLED or REJECTED.
//
// Real time: a GoalHandle is a few bytes; every member is constexpr or noexcept, allocation- and
// lock-free. The reason is a static string or a buffer the owner keeps alive. Not thread-safe.
#pragma once

#include <cstdint>

#include "exc/control/modes.hpp"

namespace exc::control {

enum class GoalKind : std::uint8_t {
  kNone = 0,
  kTrajectory = 1,
  kCalibrationSweep = 2,
  kDig = 3,
  kGrade = 4,
};

enum class GoalState : std::uint8_t {
  kNone = 0,        ///< no goal yet
  kPlanning = 1,    ///< accepted; its plan is being computed (off the loop thread)
  kAccepted = 2,    ///< accepted and loaded; waits for the supervisor to grant its mode
  kExecuting = 3,   ///< its controller drives the arm
  kCancelling = 4,  ///< cancelled: decelerating to rest on its path
  kSucceeded = 5,   ///< outcome: reached its goal
  kAborted = 6,     ///< outcome: a stop, a tolerance violation or a refusal ended it
  kCancelled = 7,   ///< outcome: a cancel (at rest) or the operator taking over
  kRejected = 8,    ///< never ran: the reason says why
  kCount = 9,       ///< (not a state)
};

[[nodiscard]] const char* to_string(GoalKind k) noexcept;
[[nodiscard]] const char* to_string(GoalState s) noexcept;

/// An outcome or a rejection: only a new goal leaves it.
[[nodiscard]] constexpr bool is_terminal(GoalState s) noexcept {
  return s == GoalState::kSucceeded || s == GoalState::kAborted || s == GoalState::kCancelled ||
         s == GoalState::kRejected;
}

/// The table of the file comment; from == to is never a transition.
[[nodiscard]] bool transition_allowed(GoalState from, GoalState to) noexcept;

/// The supervisor's automation mode that executes a goal of kind k (kNeutral for kNone).
[[nodiscard]] Mode goal_mode(GoalKind k) noexcept;

class GoalHandle {
 public:
  /// A new goal of `kind` in `first` (kPlanning, kAccepted or kRejected). Refused (false, nothing
  /// changes) while the current goal is live or with any other first state.
  bool start(GoalKind kind, GoalState first, const char* reason) noexcept;
  /// One step along the table; false (nothing changes) when the table refuses it.
  bool to(GoalState next, const char* reason) noexcept;
  /// The outcomes: each false once the goal has ended (a goal ends exactly once).
  bool succeed(const char* reason) noexcept { return to(GoalState::kSucceeded, reason); }
  bool abort(const char* reason) noexcept { return to(GoalState::kAborted, reason); }
  bool cancel(const char* reason) noexcept { return to(GoalState::kCancelled, reason); }

  [[nodiscard]] GoalKind kind() const noexcept { return kind_; }
  [[nodiscard]] GoalState state() const noexcept { return state_; }
  [[nodiscard]] const char* reason() const noexcept { return reason_; }
  /// Started and not ended.
  [[nodiscard]] bool live() const noexcept { return state_ != GoalState::kNone && !is_terminal(state_); }
  /// A live goal of kind k.
  [[nodiscard]] bool live(GoalKind k) const noexcept { return live() && kind_ == k; }
  /// Transitions the table refused so far (a bug in the caller; tests expect 0).
  [[nodiscard]] std::uint32_t refused() const noexcept { return refused_; }

 private:
  GoalKind kind_ = GoalKind::kNone;
  GoalState state_ = GoalState::kNone;
  const char* reason_ = "no goal";
  std::uint32_t refused_ = 0;
};

}  // namespace exc::control
