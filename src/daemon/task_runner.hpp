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
// Real-time contract: every member function neither allocates, locks nor throws (tasks are
// planned on the loop thread by the allocation-free, bounded planner; docs/PLANNING.md); the
// constructor runs at start-up only.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "exc/control/mode_manager.hpp"
#include "exc/control/supervisor.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"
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

/// What the status is about: the command that set it.
enum class TaskType : std::int8_t {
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
  TaskType type = TaskType::kNone;
  TaskState state = TaskState::kIdle;
  double progress = 0.0;           ///< 0..1 of the running task
  std::array<char, 64> message{};  ///< NUL-terminated, truncated to 63 characters
  void set_message(std::string_view text) noexcept;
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
  /// Plans the first cycle from `est` (the cycle's pose) and asks for kDig.
  const char* start_dig(const planning::DigRequest& r, const core::EstimatedState& est,
                        std::int64_t seq) noexcept;
  /// Plans the grade from `est` and asks for kGrade.
  const char* start_grade(const planning::GradeRequest& r, const core::EstimatedState& est,
                          std::int64_t seq) noexcept;
  /// KIND_PAUSE (true) / KIND_RESUME (false) of a running dig or grade, else REJECTED.
  void pause(bool paused, std::int64_t seq) noexcept;
  /// A command of `type` that the wire decoding already refused (`reason`, static).
  void reject(TaskType type, std::int64_t seq, const char* reason) noexcept;
  /// Holds (true) / releases (false) a running dig or grade on its path, with no status of its
  /// own (in-process: bench and tests).
  void set_paused(bool paused) noexcept;
  /// In-process cancel of a running trajectory (bench and tests).
  void cancel_trajectory() noexcept;

  // ---- the cycle ---------------------------------------------------------------------------
  /// Before the cycle's commands: this cycle's enable / disable events are cleared.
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
  [[nodiscard]] bool cancel_requested() const noexcept { return trajectory_cancel_ || task_cancel_; }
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

  [[nodiscard]] bool trajectory_running() const noexcept { return trajectory_running_; }
  [[nodiscard]] bool sweep_running() const noexcept { return sweep_running_; }
  /// A dig or grade is requested and has not ended.
  [[nodiscard]] bool task_running() const noexcept { return task_running_; }
  [[nodiscard]] bool busy() const noexcept { return task_running_ || trajectory_running_ || sweep_running_; }
  /// The running dig's cycle (0-based).
  [[nodiscard]] int task_cycle() const noexcept { return task_cycle_; }
  [[nodiscard]] const planning::Planner& planner() const noexcept { return planner_; }
  /// The grade's locked bucket angle [rad] (NaN before a grade).
  [[nodiscard]] double grade_bucket_angle() const noexcept { return grade_bucket_rad_; }

 private:
  void open(TaskType type, std::int64_t seq) noexcept;
  void close() noexcept;
  const char* refuse(const char* reason) noexcept;
  const char* begin_dig_grade(const core::EstimatedState& est) noexcept;
  void accept(control::Mode mode, const char* message) noexcept;
  /// A planned dig or grade, loaded: it runs from its first cycle.
  void run_dig_grade(control::Mode mode, const char* message) noexcept;
  void end(TaskState state, const char* reason) noexcept;
  /// Why the supervisor stopped the running task, with the fault's numbers (reason_text_).
  const char* stop_reason(const control::SupervisorOutput& sup) noexcept;
  void update_trajectory(const control::SupervisorOutput& sup,
                         const control::ModeManagerOutput& out) noexcept;
  void update_sweep(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                    std::array<double, 3>& duty) noexcept;
  void update_dig_grade(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                        const core::EstimatedState& est) noexcept;

  control::ModeManager& modes_;
  std::int64_t& accepted_;
  std::int64_t& rejected_;
  planning::Planner planner_;
  planning::DigSettings dig_settings_;
  planning::GradeSettings grade_settings_;
  planning::DigRequest dig_{};
  control::TaskPlan plan_scratch_{};  // the planner's output, loaded into the mode manager

  control::TaskInput input_{};
  bool trajectory_running_ = false;
  bool trajectory_cancel_ = false;
  bool sweep_running_ = false;
  bool task_running_ = false;  // dig or grade
  bool task_cancel_ = false;
  control::Mode task_mode_ = control::Mode::kNeutral;
  int task_cycle_ = 0;
  double grade_bucket_rad_;
  std::array<char, 64> task_text_{};
  std::array<char, 64> reason_text_{};  // a formatted reason (out of reach, a fault's numbers)

  TaskStatus status_{};
  bool dirty_ = true;
  // open() .. close(): a command that arrived while a task ran keeps the running task's status.
  bool was_busy_ = false;
  TaskStatus status_before_{};
  TaskStatus rejection_{};
  bool rejection_pending_ = false;
  TaskStatus answer_{};
};

}  // namespace exc::daemon
