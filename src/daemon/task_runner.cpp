#include "task_runner.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string_view>

namespace exc::daemon {

void TaskStatus::set_message(std::string_view text) noexcept {
  const std::size_t n = text.size() < message.size() - 1 ? text.size() : message.size() - 1;
  for (std::size_t i = 0; i < n; ++i) message[i] = text[i];
  message[n] = '\0';
}

TaskState task_state_for(control::ControllerStatus s) noexcept {
  switch (s) {
    case control::ControllerStatus::kFinished:
      return TaskState::kSucceeded;
    case control::ControllerStatus::kToleranceViolated:
    case control::ControllerStatus::kRefused:
      return TaskState::kFailed;
    case control::ControllerStatus::kOk:
    case control::ControllerStatus::kIdle:
      break;
  }
  return TaskState::kRunning;
}

TaskRunner::TaskRunner(const core::MachineConfig& machine, control::ModeManager& modes,
                       std::int64_t& accepted, std::int64_t& rejected)
    : modes_(modes),
      accepted_(accepted),
      rejected_(rejected),
      arm_(machine.arm),
      dig_settings_(planning::dig_settings_for(machine.arm)),
      worker_(
          planning::Planner(machine.arm, machine.joint_model, planning::plan_settings_from(machine.limits)),
          dig_settings_, grade_settings_),
      grade_bucket_rad_(std::nan("")) {
  status_.set_message("idle");
}

// ---- the frame of every command ---------------------------------------------------------------

void TaskRunner::begin_status(CommandKind type, std::int64_t seq) noexcept {
  was_automating_ = automation_running();
  if (was_automating_) status_before_ = status_;  // fixed-size copy
  ++accepted_;
  if (seq != kKeepSeq) status_.seq = seq;
  status_.type = type;
  status_.progress = 0.0;
}

void TaskRunner::publish_status() noexcept {
  dirty_ = true;
  answer_ = status_;
  if (was_automating_ && status_.state == TaskState::kRejected) {
    // The running task's status would overwrite the refusal before it was published: the refusal
    // goes out this cycle on its own, the running task's status (still that task's) resumes next.
    rejection_ = status_;
    rejection_pending_ = true;
    status_ = status_before_;
  }
  was_automating_ = false;
}

bool TaskRunner::take_rejection(TaskStatus& out) noexcept {
  if (!rejection_pending_) return false;
  out = rejection_;
  rejection_pending_ = false;
  return true;
}

const char* TaskRunner::refuse(const char* reason) noexcept {
  ++rejected_;
  status_.state = TaskState::kRejected;
  status_.set_message(reason);
  return reason;
}

void TaskRunner::accept(control::Mode mode, const char* message) noexcept {
  input_.automation_mode = mode;
  status_.state = TaskState::kAccepted;
  status_.set_message(message);
}

void TaskRunner::run_dig_grade(const char* message) noexcept {
  task_cycle_ = 0;
  (void)goal_.to(control::GoalState::kAccepted, message);
  accept(control::goal_mode(goal_.kind()), message);
}

void TaskRunner::note_executing(const char* reason) noexcept {
  if (goal_.state() == control::GoalState::kAccepted) (void)goal_.to(control::GoalState::kExecuting, reason);
}

void TaskRunner::end(TaskState state, const char* reason) noexcept {
  if (task_running()) modes_.set_task_paused(false);
  if (goal_.live()) {
    control::GoalState outcome = control::GoalState::kAborted;
    if (state == TaskState::kSucceeded) outcome = control::GoalState::kSucceeded;
    if (state == TaskState::kCancelled) outcome = control::GoalState::kCancelled;
    if (state == TaskState::kRejected) outcome = control::GoalState::kRejected;
    // Every end ends the goal: an outcome the table does not allow from here is an abort.
    if (!goal_.to(outcome, reason)) (void)goal_.abort(reason);
  }
  // A plan still being computed is of no use now: its outcome, when it comes, is dropped.
  job_pending_ = false;
  input_.automation_mode = control::Mode::kNeutral;
  status_.state = state;
  status_.set_message(reason);
  dirty_ = true;
}

// ---- commands ---------------------------------------------------------------------------------

void TaskRunner::request_enable(std::int64_t seq) noexcept {
  begin_status(CommandKind::kEnable, seq);
  input_.enable = true;
  status_.state = TaskState::kAccepted;
  status_.set_message("enable requested");
  publish_status();
}

void TaskRunner::request_disable(std::int64_t seq) noexcept {
  begin_status(CommandKind::kDisable, seq);
  input_.disable = true;
  status_.state = TaskState::kSucceeded;
  status_.set_message("disabled: valves neutral");
  publish_status();
}

void TaskRunner::cancel(std::int64_t seq) noexcept {
  begin_status(CommandKind::kCancel, seq);
  if (planning()) {
    // Waiting for a plan, the arm is at rest (nothing requested yet, or a finished dig cycle
    // holding its end pose): there is nothing to decelerate.
    end(TaskState::kCancelled, "cancelled: at rest, while planning");
  } else if (sweep_running()) {
    // A constant-duty run has no path to decelerate on: neutral now (the mode manager's sweep
    // controller stops driving once the automation mode is gone).
    end(TaskState::kCancelled, "cancelled: valves neutral");
  } else if (automation_running()) {
    // A running dig, grade or trajectory decelerates on its path and reports "cancelled: at rest".
    if (!cancel_requested()) (void)goal_.to(control::GoalState::kCancelling, "cancelling: decelerating");
    status_.state = TaskState::kRunning;
    status_.set_message("cancelling: decelerating");
  } else {
    input_.automation_mode = control::Mode::kNeutral;
    status_.state = TaskState::kCancelled;
    status_.set_message("cancelled: no task running");
  }
  publish_status();
}

void TaskRunner::cancel_trajectory() noexcept {
  if (trajectory_running() && !cancel_requested())
    (void)goal_.to(control::GoalState::kCancelling, "cancelling: decelerating");
}

void TaskRunner::reject(CommandKind type, std::int64_t seq, const char* reason) noexcept {
  begin_status(type, seq);
  (void)refuse(reason);
  publish_status();
}

const char* TaskRunner::start_trajectory(const control::JointTrajectory& t, const core::JointVector* pose,
                                         std::int64_t seq) noexcept {
  begin_status(CommandKind::kTrajectory, seq);
  const char* why = nullptr;
  if (trajectory_running()) {
    why = refuse("rejected: a trajectory is already running");
  } else if (automation_running()) {
    why = refuse("rejected: a task is already running");
  } else if (const char* e = modes_.load_trajectory(t, pose)) {
    why = refuse(e);
  } else {
    (void)goal_.start(control::GoalKind::kTrajectory, control::GoalState::kAccepted, "trajectory accepted");
    accept(control::Mode::kTrajectory, "trajectory accepted");
  }
  publish_status();
  return why;
}

const char* TaskRunner::start_sweep(const control::CalibrationSweep& s, const core::EstimatedState& est,
                                    std::int64_t seq) noexcept {
  begin_status(CommandKind::kCalibrationSweep, seq);
  const double theta_now = est.valid && s.joint >= 0 && s.joint < 3
                               ? est.theta[s.joint]
                               : std::numeric_limits<double>::quiet_NaN();
  const char* why = nullptr;
  if (sweep_running()) {
    why = refuse("rejected: a calibration sweep is already running");
  } else if (trajectory_running()) {
    why = refuse("rejected: a trajectory is running");
  } else if (task_running()) {
    why = refuse("rejected: a task is already running");
  } else if (const char* e = modes_.load_sweep(s, theta_now)) {
    why = refuse(e);
  } else {
    (void)goal_.start(control::GoalKind::kCalibrationSweep, control::GoalState::kAccepted,
                      "calibration sweep accepted");
    accept(control::Mode::kCalibrationSweep, "calibration sweep accepted");
  }
  publish_status();
  return why;
}

const char* TaskRunner::begin_dig_grade(const core::EstimatedState& est) noexcept {
  if (automation_running()) return refuse("rejected: a task is already running");
  if (!est.valid || !est.theta.allFinite()) return refuse("rejected: no valid estimate");
  // Refused now, not once its plan is in: a plan takes cycles on the worker, and a client told
  // "planning" would take a dig on a machine nobody enabled (or one just disabled) as accepted.
  // An enable in this same cycle is judged by the supervisor after this; if it is refused, the
  // task ends with the supervisor's stop like any other.
  if (have_supervision_ && !last_supervision_.engaged && !input_.enable)
    return refuse(stop_reason(last_supervision_));
  return nullptr;
}

const char* TaskRunner::start_dig(const planning::DigRequest& r, const core::EstimatedState& est,
                                  std::int64_t seq) noexcept {
  begin_status(CommandKind::kDig, seq);
  const char* why = begin_dig_grade(est);
  if (why == nullptr) {
    if (const char* e = planning::validate(r)) {
      why = refuse(e);
    } else if (const char* far = planning::check_reach(arm_, r, reason_text_)) {
      why = refuse(far);
    } else {
      job_ = planning::PlanJob{};
      job_.kind = planning::PlanJob::Kind::kDigCycle;
      job_.theta_now = est.theta;
      job_.dig = r;
      job_.cycle = 0;
      dig_ = r;
      begin_planning(control::GoalKind::kDig, "dig: planning");
      why = plan_refusal_;
    }
  }
  publish_status();
  return why;
}

const char* TaskRunner::start_grade(const planning::GradeRequest& r, const core::EstimatedState& est,
                                    std::int64_t seq) noexcept {
  begin_status(CommandKind::kGrade, seq);
  const char* why = begin_dig_grade(est);
  if (why == nullptr) {
    if (const char* e = planning::validate(r)) {
      why = refuse(e);
    } else if (const char* far = planning::check_reach(arm_, r, reason_text_)) {
      why = refuse(far);
    } else {
      job_ = planning::PlanJob{};
      job_.kind = planning::PlanJob::Kind::kGrade;
      job_.theta_now = est.theta;
      job_.grade = r;
      begin_planning(control::GoalKind::kGrade, "grade: planning");
      why = plan_refusal_;
    }
  }
  publish_status();
  return why;
}

void TaskRunner::begin_planning(control::GoalKind kind, const char* message) noexcept {
  // The task is this one from now on (a second start is refused, a cancel or a stop ends it), but
  // no automation mode is asked for until its plan is loaded: the arm keeps what it had.
  (void)goal_.start(kind, control::GoalState::kPlanning, message);
  task_cycle_ = 0;
  plan_refusal_ = nullptr;
  status_.state = TaskState::kAccepted;
  status_.set_message(message);
  request_plan();
}

void TaskRunner::request_plan() noexcept {
  job_.ticket = ++ticket_;
  if (handoff_ == PlanHandoff::kWait) {
    // Lock-step: the worker plans while this thread (and simulated time) waits. A job of a task
    // that ended while it was planned may still be in flight: it finishes and is dropped first.
    for (;;) {
      worker_.wait();
      if (worker_.ready() != nullptr) worker_.release();
      if (worker_.post(job_)) break;
    }
    job_pending_ = false;
    worker_.wait();
    if (const planning::PlanOutcome* o = worker_.ready()) {
      take_plan(*o);
      worker_.release();
    }
    return;
  }
  if (const planning::PlanOutcome* o = worker_.ready(); o != nullptr && o->ticket != ticket_)
    worker_.release();
  job_pending_ = !worker_.post(job_);  // else posted by service_worker once the stale job is done
}

void TaskRunner::service_worker() noexcept {
  if (const planning::PlanOutcome* o = worker_.ready()) {
    if (planning() && !job_pending_ && o->ticket == ticket_) take_plan(*o);
    worker_.release();
  }
  if (job_pending_ && worker_.post(job_)) job_pending_ = false;
}

void TaskRunner::take_plan(const planning::PlanOutcome& o) noexcept {
  ++plan_stats_.plans;
  plan_stats_.last_ns = o.planning_ns;
  plan_stats_.sum_ns += o.planning_ns;
  if (o.planning_ns > plan_stats_.max_ns) plan_stats_.max_ns = o.planning_ns;
  last_plan_thread_ = o.planned_on;
  status_.planning_time_s = static_cast<double>(o.planning_ns) * 1e-9;
  dirty_ = true;
  const bool first = job_.kind == planning::PlanJob::Kind::kGrade || job_.cycle == 0;
  const char* e = o.result.ok() ? modes_.load_task_plan(o.plan) : o.result.reason;
  if (first) {
    if (e != nullptr) {
      // Never started: the start is refused with the planner's (or the controller's) reason.
      ++rejected_;
      plan_refusal_ = e;
      end(TaskState::kRejected, e);
      return;
    }
    const bool dig = goal_.kind() == control::GoalKind::kDig;
    if (!dig) grade_bucket_rad_ = o.bucket_rad;
    std::snprintf(plan_text_.data(), plan_text_.size(), "%s accepted: planned in %.1f ms",
                  dig ? "dig" : "grade", static_cast<double>(o.planning_ns) * 1e-6);
    run_dig_grade(plan_text_.data());
    return;
  }
  // The next dig cycle (or the end of the dig, when the layer below cannot be planned).
  dig_ = o.dig;
  if (e != nullptr) {
    end(TaskState::kFailed, e);
    return;
  }
  (void)goal_.to(control::GoalState::kExecuting, "next dig cycle planned");
  ++task_cycle_;
}

void TaskRunner::set_paused(bool paused) noexcept {
  if (!task_running()) return;
  modes_.set_task_paused(paused);
  dirty_ = true;
}

void TaskRunner::pause(bool paused, std::int64_t seq) noexcept {
  // Only a dig or grade has a path to hold on: a trajectory is timed (it is cancelled instead), a
  // sweep is at constant duty. The status answers this command (its seq and kind, as a cancel).
  begin_status(paused ? CommandKind::kPause : CommandKind::kResume, seq);
  if (!task_running()) {
    (void)refuse(paused ? "rejected: pause: no dig or grade running"
                        : "rejected: resume: no dig or grade running");
  } else if (!paused && cancel_requested()) {
    (void)refuse("rejected: resume: the task is cancelling");
  } else {
    set_paused(paused);
    status_.state = TaskState::kRunning;
    status_.set_message(paused ? "pausing: decelerating on the path" : "resumed");
  }
  publish_status();
}

// ---- the cycle --------------------------------------------------------------------------------

void TaskRunner::begin_cycle() noexcept {
  input_.enable = false;
  input_.disable = false;
  // A plan finished since the last cycle runs from this one (kAsync; with kWait none is left over).
  service_worker();
}

void TaskRunner::preempt_by_teleop(bool deadman, bool axes_centred) noexcept {
  if (task_running() && deadman && !axes_centred)
    end(TaskState::kCancelled, "operator teleop input took over");
}

const char* TaskRunner::stop_reason(const control::SupervisorOutput& sup) noexcept {
  // A latched fault with its sensor or joint and numbers; a stop that latches nothing (deadman,
  // timeout, cab lever's inhibit) is the supervisor's inhibit.
  if (sup.fault == control::Fault::kNone) return control::to_string(sup.inhibit);
  return control::describe_fault(sup.fault, sup.fault_joint, sup.fault_value, sup.fault_limit,
                                 reason_text_.data(), reason_text_.size());
}

void TaskRunner::note_enable(const control::SupervisorOutput& sup) noexcept {
  if (!input_.enable || input_.disable) return;
  status_.state = sup.enable_refused ? TaskState::kRejected : TaskState::kSucceeded;
  if (sup.enable_refused) {
    // The blocker with its sensor and numbers ("boom inclinometer stale: last sample ...").
    (void)control::describe_fault(sup.enable_blocker, sup.enable_blocker_joint, sup.enable_blocker_value,
                                  sup.enable_blocker_limit, status_.message.data(), status_.message.size());
  } else {
    status_.set_message("enabled");
  }
  dirty_ = true;
}

void TaskRunner::after_control(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                               const core::EstimatedState& est, std::array<double, 3>& duty) noexcept {
  last_supervision_ = sup;
  have_supervision_ = true;
  // The one live goal, judged by the rules of its kind.
  switch (goal_.live() ? goal_.kind() : control::GoalKind::kNone) {
    case control::GoalKind::kCalibrationSweep:
      update_sweep(sup, out, duty);
      break;
    case control::GoalKind::kDig:
    case control::GoalKind::kGrade:
      update_dig_grade(sup, out, est);
      break;
    case control::GoalKind::kTrajectory:
      update_trajectory(sup, out);
      break;
    case control::GoalKind::kNone:
      break;
  }
}

void TaskRunner::update_trajectory(const control::SupervisorOutput& sup,
                                   const control::ModeManagerOutput& out) noexcept {
  // The trajectory's own rules: any stop the supervisor imposes (cab lever, deadman, fault) aborts
  // it — the arm is no longer where the trajectory is — and so does a tolerance violation; both
  // are published with their reason.
  if (sup.abort_task) {
    end(TaskState::kFailed, stop_reason(sup));
    return;
  }
  if (out.active != control::ControllerKind::kTrajectory) return;  // waiting for the PLC
  const TaskState state = task_state_for(out.status);
  if (state != TaskState::kRunning) {
    end(cancel_requested() && out.status == control::ControllerStatus::kFinished ? TaskState::kCancelled
                                                                                 : state,
        out.reason);
    return;
  }
  note_executing(out.reason);
  if (status_.state != TaskState::kRunning) {
    status_.state = TaskState::kRunning;
    dirty_ = true;
  }
  status_.set_message(out.reason);
  status_.progress = out.progress;
}

void TaskRunner::update_sweep(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                              std::array<double, 3>& duty) noexcept {
  if (input_.automation_mode != control::Mode::kCalibrationSweep) {
    // Defensive: nothing else may take the automation request while a sweep runs (every start is
    // refused while automation_running()); if something did, this run is over, neutral now.
    duty = {0.0, 0.0, 0.0};
    end(TaskState::kCancelled, "cancelled: another task started");
    return;
  }
  // Any stop the supervisor imposes (fault, cab lever, deadman, teleop timeout, disable) ends the
  // run: the data so far stays in EXC_STATE, the collect procedure decides whether to repeat it.
  if (sup.abort_task) {
    end(TaskState::kFailed, stop_reason(sup));
    return;
  }
  if (out.active != control::ControllerKind::kCalibrationSweep) return;  // waiting for the PLC
  const control::CalibrationSweep& run = modes_.sweep().sweep();
  const auto j = static_cast<std::size_t>(run.joint);
  if (out.status == control::ControllerStatus::kOk && out.duty[j] != modes_.sweep().duty_now()) {
    // The limits changed the duty (workspace box, speed): the run is no longer at constant duty,
    // and it is heading for a limit. Neutral in this cycle, not one later.
    duty = {0.0, 0.0, 0.0};
    end(TaskState::kFailed, "stopped: a limit slowed the sweep (workspace or speed)");
    return;
  }
  const TaskState state = task_state_for(out.status);
  if (state != TaskState::kRunning) {
    const double progress = state == TaskState::kSucceeded ? 1.0 : out.progress;
    end(state, out.reason);
    status_.progress = progress;
    return;
  }
  note_executing(out.reason);
  if (status_.state != TaskState::kRunning) {
    status_.state = TaskState::kRunning;
    status_.set_message(out.reason);
    dirty_ = true;
  }
  status_.progress = out.progress;
}

void TaskRunner::update_dig_grade(const control::SupervisorOutput& sup, const control::ModeManagerOutput& out,
                                  const core::EstimatedState& est) noexcept {
  if (sup.abort_task) {
    end(TaskState::kFailed, stop_reason(sup));
    return;
  }
  if (planning()) return;  // the plan (the first, or the next cycle's) is not here yet
  const bool mine =
      out.active == control::ControllerKind::kDig || out.active == control::ControllerKind::kGrade;
  if (!mine) return;  // waiting for the PLC
  const bool dig = goal_.kind() == control::GoalKind::kDig;
  const int cycles = dig ? dig_.cycles : 1;
  const TaskState state = task_state_for(out.status);
  if (state != TaskState::kRunning) {
    const bool done = out.status == control::ControllerStatus::kFinished;
    if (done && cancel_requested()) {
      end(TaskState::kCancelled, out.reason);
      return;
    }
    if (done && dig && task_cycle_ + 1 < cycles) {
      // The next cycle, planned from where this one ended (the layer below; thinner after a stall).
      // After a stall in the drag the layer below may lie beyond the limits: then the stalled
      // layer again, thinner (what is left of it beyond where the drag stood). The finished
      // controller holds the end pose while the worker plans.
      const bool stalled = modes_.task().stalls() > 0;
      const bool at_depth = modes_.task().stall_phase() == control::TaskPhase::kDrag;
      job_ = planning::PlanJob{};
      job_.kind = planning::PlanJob::Kind::kDigCycle;
      job_.theta_now = est.theta;
      job_.cycle = task_cycle_ + 1;
      job_.dig = dig_;
      planning::adapt_after_cycle(job_.dig, dig_settings_, task_cycle_, stalled, at_depth);
      job_.has_fallback = stalled && at_depth;
      if (job_.has_fallback) {
        job_.fallback = dig_;
        planning::adapt_after_cycle(job_.fallback, dig_settings_, task_cycle_, true, false);
      }
      if (handoff_ == PlanHandoff::kAsync) {
        // (With kWait the plan is here before this cycle's status goes out: nothing to say.)
        std::snprintf(task_text_.data(), task_text_.size(), "dig cycle %d/%d: planning", task_cycle_ + 2,
                      cycles);
        status_.set_message(task_text_.data());
        dirty_ = true;
      }
      note_executing(out.reason);  // (a cycle that finished in its first cycle of control)
      (void)goal_.to(control::GoalState::kPlanning, "planning the next dig cycle");
      request_plan();
      return;
    }
    end(state, out.reason);
    return;
  }
  note_executing(out.reason);
  if (status_.state != TaskState::kRunning) status_.state = TaskState::kRunning;
  const double progress = (task_cycle_ + out.progress) / cycles;
  if (dig) {
    std::snprintf(task_text_.data(), task_text_.size(), "dig cycle %d/%d: %s", task_cycle_ + 1, cycles,
                  out.reason);
  } else {
    std::snprintf(task_text_.data(), task_text_.size(), "grade: %s", out.reason);
  }
  // Publish on a change of phase or state (and the 5 Hz status carries the progress).
  if (std::string_view(task_text_.data()) != std::string_view(status_.message.data())) dirty_ = true;
  status_.set_message(task_text_.data());
  status_.progress = progress;
}

}  // namespace exc::daemon
