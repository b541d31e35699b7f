// The daemon's task state machine (docs/TASKS.md): which automation task runs —
// a joint trajectory (Eq. 13), a calibration sweep (Section III-B), a dig or a grade (Section V-D)
// — how it starts, is refused, paused, cancelled and ends, and the status it reports.
//
// It sits between the command wire and the controllers and knows neither: ControlLoop turns
// task_cmd_t messages into these calls (loop_mapping.hpp does the decoding) and TaskStatus into
// task_status_t (loop_mapping.hpp's to_wire); the controllers behind it are the ModeManager's. The
// supervisor sees the task only through input(): the automation mode it asks for, and the
// enable / disable events of this cycle.
//
// The rules it keeps (every one published with its reason in the status message):
//   - one task at a time: a second start while one runs is REJECTED, and that refusal is
//     published on its own (take_rejection) without overwriting the running task's status;
//   - a cancel decelerates a trajectory, dig or grade on its path (the controller reports it at
//     rest, then CANCELLED); a sweep runs at constant duty, so a cancel ends it at once, neutral;
//   - any stop the supervisor imposes (fault, cab lever, deadman, timeout) ends the running task
//     FAILED with the supervisor's reason, in the cycle it happens; so does a tolerance violation
//     or any other refusal by the controller;
//   - a teleop stick deflected with the deadman held preempts a dig or grade (CANCELLED);
//   - pause / resume hold and release a dig or grade on its path; with none running they are
//     REJECTED;
//   - a dig runs its cycles one after the other, each planned from where the last ended (after a
//     stall, a thinner layer: planning::adapt_after_cycle).
//
// The running task is one goal (exc/control/goal.hpp's GoalHandle: its kind and GoalState, whose
// transition table is the whole state machine); every question about it (busy, running, cancel
// requested, planning) is asked of the goal, and every end is its one outcome with its reason.
//
// Planning is not on the loop thread: a dig's or grade's plan, and every re-plan between dig
// cycles, is computed by the planning worker (exc/planning/plan_worker.hpp) and handed over
// through its preallocated mailbox. Until the plan arrives the task is ACCEPTED with the message
// "... planning" and the arm keeps what it had: no automation mode is requested for a new task
// (valves neutral, or the operator's teleop), and between dig cycles the finished controller
// holds the cycle's end pose. With PlanHandoff::kWait (the default: lock-step runs, tests,
// exc-bench) the loop waits for the worker inside the call that posted the job, so simulated
// time stands still and a run is bit-for-bit what planning inline gave; the daemon paced in real
// time uses kAsync and never waits. Each plan's planning time is in the status
// (TaskStatus::planning_time_s) and its maximum in plan_stats().
//
// Real-time contract: every member function neither allocates, locks nor throws (in kAsync mode
// none waits either); the constructor starts the worker thread (start-up only).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "exc/control/goal.hpp"
#include "exc/control/mode_manager.hpp"
#include "exc/control/supervisor.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/planning/plan_worker.hpp"
#include "exc/planning/planner.hpp"
#include "exc/planning/tasks.hpp"

namespace exc::daemon {

/// A task's life, as task_status_t reports it (loop_mapping.hpp maps it to the wire).
enum class TaskState : std::int8_t {
  kIdle,       ///< nothing requested yet
  kAccepted,   ///< started; the supervisor has not granted its mode yet
  kRunning,    ///< its controller drives the arm
  kSucceeded,  ///< done (or an enable / disable carried out)
  kFailed,     ///< ended by a stop, a tolerance violation or the controller's refusal
  kCancelled,  ///< ended by a cancel (at rest) or by the operator taking over
  kRejected,   ///< never started: the reason says why
};

/// What the status is about: the command that set it. Words: a "command" is anything a station
/// sends (this enum; enable, disable, pause among them); a "task" is a dig or grade alone
/// (task_running(), ModeManager::task()); "automation" is any goal a controller executes
/// (trajectory, sweep, dig, grade: automation_running()). The wire keeps its names
/// (task_cmd_t, task_status_t): they are a contract.
enum class CommandKind : std::int8_t {
  kNone,
  kEnable,
  kDisable,
  kCancel,
  kTrajectory,
  kDig,
  kGrade,
  kCalibrationSweep,
  kPause,
  kResume,
};

struct TaskStatus {
  std::int64_t seq = 0;  ///< the command's sequence number (the wire's task_cmd_t.seq)
  CommandKind type = CommandKind::kNone;
  TaskState state = TaskState::kIdle;
  double progress = 0.0;           ///< 0..1 of the running task
  std::array<char, 64> message{};  ///< NUL-terminated, truncated to 63 characters
  /// The last plan's planning time on the worker [s] (0 before a dig or grade was planned).
  double planning_time_s = 0.0;
  void set_message(std::string_view text) noexcept;
};

/// How a plan reaches the loop (see the file comment).
enum class PlanHandoff : std::uint8_t {
  kWait,   ///< lock-step: the posting call waits for the worker (deterministic)
  kAsync,  ///< real time: polled at the start of each cycle, never waited for
};

/// Plans computed so far and their planning time on the worker.
struct PlanStats {
  std::int64_t plans = 0;
  std::int64_t max_ns = 0;   ///< the longest [ns]
  std::int64_t last_ns = 0;  ///< the latest [ns]
  std::int64_t sum_ns = 0;
};

/// The controller's status of a finished or running automation controller as a task state:
/// kFinished -> kSucceeded, kToleranceViolated / kRefused -> kFailed, anything else kRunning.
[[nodiscard]] TaskState task_state_for(control::ControllerStatus s) noexcept;

class TaskRunner {
 public:
  /// Keeps a reference to `modes` (the loop's) and counts every task command into `accepted` and
  /// every refusal into `rejected` (the loop's LoopCounts). Start-up only.
  TaskRunner(const core::MachineConfig& machine, control::ModeManager& modes, std::int64_t& accepted,
             std::int64_t& rejected);

  /// Start-up (or between tasks): how plans reach the loop. Default kWait.
  void set_plan_handoff(PlanHandoff h) noexcept { handoff_ = h; }
  [[nodiscard]] PlanHandoff plan_handoff() const noexcept { return handoff_; }

  // ---- commands: each sets the status (seq and type) it answers with ------------------------
  /// Sequence number meaning "keep the current one" (in-process starts: the bench, tests).
  static constexpr std::int64_t kKeepSeq = -1;

  void request_enable(std::int64_t seq) noexcept;
  void request_disable(std::int64_t seq) noexcept;
  /// A cancel: decelerates a trajectory, dig or grade; ends a sweep at once (neutral).
  void cancel(std::int64_t seq) noexcept;
  /// Loads `t` (checked from `pose` when given: reachable within the speed limits) and asks for
  /// the supervisor's kTrajectory. nullptr when accepted, else the static reason.
  const char* start_trajectory(const control::JointTrajectory& t, const core::JointVector* pose,
                               std::int64_t seq) noexcept;
  /// Validates `s` against the soft limits and the current angle, then asks for kCalibrationSweep.
  const char* start_sweep(const control::CalibrationSweep& s, const core::EstimatedState& est,
                          std::int64_t seq) noexcept;
  /// Has the first cycle planned from `est` (the cycle's pose) and, once planned, asks for kDig.
  const char* start_dig(const planning::DigRequest& r, const core::EstimatedState& est,
                        std::int64_t seq) noexcept;
  /// Has the grade planned from `est` and, once planned, asks for kGrade.
  const char* start_grade(const planning::GradeRequest& r, const core::EstimatedState& est,
                          std::int64_t seq) noexcept;
  /// KIND_PAUSE (true) / KIND_RESUME (false) of a running dig or grade, else REJECTED.
  void pause(bool paused, std::int64_t seq) noexcept;
  /// A command of `type` that the wire decoding already refused (`reason`, static).
  void reject(CommandKind type, std::int64_t seq, const char* reason) noexcept;
  /// Holds (true) / releases (false) a running dig or grade on its path, with no status of its
  /// own (in-process: bench and tests).
  void set_paused(bool paused) noexcept;
  /// In-process cancel of a running trajectory (bench and tests).
  void cancel_trajectory() noexcept;

  // ---- the cycle ---------------------------------------------------------------------------
  /// Before the cycle's commands: this cycle's enable / disable events are cleared, and a plan the
  /// worker finished is taken over (kAsync).
  void begin_cycle() noexcept;
  /// The operator deflecting a stick with the deadman held ends a dig or grade before the
  /// supervisor runs, so the same cycle is already the operator's. `axes_centred`: every axis
  /// inside the teleop deadband.
  void preempt_by_teleop(bool deadman, bool axes_centred) noexcept;
  /// The supervisor's view of the task this cycle.
  [[nodiscard]] const control::TaskInput& input() const noexcept { return input_; }
  /// After the supervisor: the outcome of this cycle's enable request, if any.
  void note_enable(const control::SupervisorOutput& sup) noexcept;
  /// The controllers are asked to decelerate to rest (a cancel is under way).
  [[nodiscard]] bool cancel_requested() const noexcept {
    return goal_.state() == control::GoalState::kCancelling;
  }
  /// After the mode manager ran: judges the running task on the supervisor's and the controller's
  /// outputs, ends it (neutral `duty` where the end must be neutral in this cycle) or plans the
  /// next dig cycle from `est`.
  void after_control(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                     const core::EstimatedState& est, std::array<double, 3>& duty) noexcept;

  // ---- status ------------------------------------------------------------------------------
  [[nodiscard]] const TaskStatus& status() const noexcept { return status_; }
  /// The status changed since the last clear_dirty() (publish it).
  [[nodiscard]] bool dirty() const noexcept { return dirty_; }
  void clear_dirty() noexcept { dirty_ = false; }
  /// A command refused while another task ran: its status, once (true), to be published this
  /// cycle instead of the running task's, which stays dirty and follows next cycle.
  bool take_rejection(TaskStatus& out) noexcept;
  /// The status the last command left behind for itself (its own, also when it was refused while
  /// another task ran): what the station is answered (EXC_REPLY). An enable's outcome is the
  /// supervisor's: status() after note_enable.
  [[nodiscard]] const TaskStatus& last_answer() const noexcept { return answer_; }

  /// The task as a goal (exc/control/goal.hpp): its kind, state and the reason of its last step.
  [[nodiscard]] const control::GoalHandle& goal() const noexcept { return goal_; }
  [[nodiscard]] bool trajectory_running() const noexcept {
    return goal_.live(control::GoalKind::kTrajectory);
  }
  [[nodiscard]] bool sweep_running() const noexcept {
    return goal_.live(control::GoalKind::kCalibrationSweep);
  }
  /// A dig or grade is requested and has not ended.
  [[nodiscard]] bool task_running() const noexcept {
    return goal_.live(control::GoalKind::kDig) || goal_.live(control::GoalKind::kGrade);
  }
  /// Any automation (trajectory, sweep, dig or grade) is requested and has not ended.
  [[nodiscard]] bool automation_running() const noexcept { return goal_.live(); }
  /// The running dig's cycle (0-based).
  [[nodiscard]] int task_cycle() const noexcept { return task_cycle_; }
  /// A dig or grade waits for its plan (the first, or the next dig cycle's).
  [[nodiscard]] bool planning() const noexcept { return goal_.state() == control::GoalState::kPlanning; }
  [[nodiscard]] const PlanStats& plan_stats() const noexcept { return plan_stats_; }
  /// The worker's thread (tests: planning is never on the loop's).
  [[nodiscard]] std::thread::id planner_thread() const noexcept { return worker_.thread_id(); }
  /// The thread that computed the last plan taken over.
  [[nodiscard]] std::thread::id last_plan_thread() const noexcept { return last_plan_thread_; }
  /// The grade's locked bucket angle [rad] (NaN before a grade).
  [[nodiscard]] double grade_bucket_angle() const noexcept { return grade_bucket_rad_; }

 private:
  /// Frame every command's status update: begin_status() notes which command the status is now
  /// about (and keeps a running automation's status aside), publish_status() marks it for
  /// publication and records the answer. Not a resource: nothing is held between the two.
  void begin_status(CommandKind type, std::int64_t seq) noexcept;
  void publish_status() noexcept;
  const char* refuse(const char* reason) noexcept;
  const char* begin_dig_grade(const core::EstimatedState& est) noexcept;
  void accept(control::Mode mode, const char* message) noexcept;
  /// A planned dig or grade, loaded: it runs from its first cycle.
  void run_dig_grade(const char* message) noexcept;
  /// The goal's one outcome (kSucceeded, kFailed = aborted, kCancelled, kRejected), published.
  void end(TaskState state, const char* reason) noexcept;
  /// The goal moves on to executing once its controller drives (its first cycle).
  void note_executing(const char* reason) noexcept;
  /// Why the supervisor stopped the running task, with the fault's numbers (reason_text_).
  const char* stop_reason(const control::SupervisorOutput& sup) noexcept;
  void update_trajectory(const control::SupervisorOutput& sup,
                         const control::ModeManagerOutput& out) noexcept;
  void update_sweep(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                    std::array<double, 3>& duty) noexcept;
  void update_dig_grade(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                        const core::EstimatedState& est) noexcept;
  /// A dig or grade whose job_ is set up: ACCEPTED, "planning", and the plan requested.
  void begin_planning(control::GoalKind kind, const char* message) noexcept;
  /// Hands job_ (its ticket set here) to the worker; kWait: waits and takes the outcome over.
  void request_plan() noexcept;
  /// Posts a pending job and takes a finished outcome over (stale ones are dropped).
  void service_worker() noexcept;
  /// A plan of the current ticket arrived: loaded and run, or the task ends with its reason.
  void take_plan(const planning::PlanOutcome& o) noexcept;

  control::ModeManager& modes_;
  std::int64_t& accepted_;
  std::int64_t& rejected_;
  core::ArmParameters arm_;
  planning::DigSettings dig_settings_;
  planning::GradeSettings grade_settings_;
  planning::PlanWorker worker_;  // owns the planner; plans off the loop thread
  PlanHandoff handoff_ = PlanHandoff::kWait;
  planning::PlanJob job_{};   // the job being planned (or waiting for the worker)
  bool job_pending_ = false;  // job_ not yet posted: the worker still had a stale one
  std::uint64_t ticket_ = 0;  // job_'s; a finished outcome of another is stale
  PlanStats plan_stats_{};
  std::thread::id last_plan_thread_{};
  const char* plan_refusal_ = nullptr;  // why the first plan was refused (kWait: the start's answer)
  planning::DigRequest dig_{};

  control::TaskInput input_{};
  control::GoalHandle goal_;  // the one task: its kind and state (no flags beside it)
  int task_cycle_ = 0;
  double grade_bucket_rad_;
  std::array<char, 64> task_text_{};
  std::array<char, 64> reason_text_{};  // a formatted reason (out of reach, a fault's numbers)
  std::array<char, 64> plan_text_{};    // the message of a plan taken over (its planning time)

  TaskStatus status_{};
  bool dirty_ = true;
  // begin_status() .. publish_status(): a command that arrived while a task ran keeps the running task's
  // status.
  bool was_automating_ = false;
  TaskStatus status_before_{};
  TaskStatus rejection_{};
  bool rejection_pending_ = false;
  // The supervisor's verdict of the last cycle: a dig or grade is refused at once on a machine that
  // is not engaged (begin_dig_grade), not after its plan has come back from the worker.
  control::SupervisorOutput last_supervision_{};
  bool have_supervision_ = false;
  TaskStatus answer_{};
};

}  // namespace exc::daemon
