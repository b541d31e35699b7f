#include "control_loop.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "loop_mapping.hpp"

namespace exc::daemon {
namespace {

// An axis inside the joint-teleop deadband counts as centred.
constexpr double kCentredAxis = control::JointTeleopSettings{}.axis_deadband;
// The receiver's task queue holds this many; reading at most as many keeps the loop bounded.
constexpr int kMaxTasksPerCycle = 16;
// Bounds on one cycle's CAN drain: a flooding bus must not hold the loop (the rest waits a cycle).
constexpr int kMaxRxBatches = 4;
// This many refused command frames in a row is a bus fault (the PLC watchdog is the backstop).
constexpr int kTxFailuresFault = 2;

control::SupervisorConfig checked_supervisor_config(const core::MachineConfig& m) {
  control::SupervisorConfig c = control::supervisor_config_from(m);
  // The modes this loop has a controller for (control::controller_for); dig, grade and the
  // (the calibration sweep is driven since issue 10; dig and grade since issue 13) are refused by
  // the supervisor rather than granted and driving nothing.
  c.drivable_modes = 0;
  for (const control::Mode mode :
       {control::Mode::kJointTeleop, control::Mode::kCartesianTeleop, control::Mode::kTrajectory,
        control::Mode::kCalibrationSweep, control::Mode::kDig, control::Mode::kGrade}) {
    c.drivable_modes |= 1u << static_cast<unsigned>(mode);
  }
  if (const char* err = control::validate(c)) {
    throw std::invalid_argument(std::string("machine file '") + m.name + "': supervisor settings: " + err);
  }
  return c;
}

core::JointKalmanConfig checked_kalman_config(const core::MachineConfig& m) {
  std::array<core::ValveDynamics, 3> valve{};
  for (std::size_t j = 0; j < 3; ++j) {
    valve[j].dead_time_s = m.velocity_estimate.valve[j].dead_time_s;
    valve[j].lag_s = m.velocity_estimate.valve[j].lag_s;
  }
  core::JointKalmanConfig c = core::joint_kalman_config(m, valve);
  c.gain_min = 0.2;
  if (const char* err = core::validate(c)) {
    throw std::invalid_argument(std::string("machine file '") + m.name + "': velocity_estimate: " + err);
  }
  return c;
}

}  // namespace

ControlLoop::ControlLoop(const core::MachineConfig& machine, can::CanBus& bus, CommandSource& commands,
                         StateSink& sink)
    : machine_(machine),
      bus_(bus),
      commands_(commands),
      sink_(sink),
      estimator_(core::estimator_config(machine)),
      kalman_(checked_kalman_config(machine)),
      frontend_(machine.sensors),
      plc_(machine.plc),
      supervisor_(checked_supervisor_config(machine)),
      modes_(machine.joint_model, machine.arm, mode_manager_settings(machine)),
      planner_(machine.arm, machine.joint_model, planning::plan_settings_from(machine.limits)) {
  grade_bucket_rad_ = std::nan("");
  dig_settings_ = planning::dig_settings_for(machine.arm);
  task_status_.set_message("idle");
}

std::array<std::uint32_t, 9> ControlLoop::rx_ids(const core::MachineConfig& machine) noexcept {
  const SensorFrontend frontend(machine.sensors);
  can::J1939Id plc;
  plc.priority = can::kPriorityControl;
  plc.pgn = can::kPgnPlcStatus;
  plc.source = machine.plc.source_address;
  return {frontend.frame_id(core::kBoomSensor),
          frontend.frame_id(core::kStickSensor),
          frontend.frame_id(core::kBucketSensor),
          frontend.frame_id(core::kCabSensor),
          can::compose_id(plc),
          frontend.rate_frame_id(core::kBoomSensor),
          frontend.rate_frame_id(core::kStickSensor),
          frontend.rate_frame_id(core::kBucketSensor),
          frontend.rate_frame_id(core::kCabSensor)};
}

bool ControlLoop::send_neutral() noexcept {
  duty_ = {0.0, 0.0, 0.0};
  return bus_.send(plc_.command_frame(duty_, false)) == can::IoStatus::kOk;
}

void ControlLoop::handle_task(const lcm::TaskCommand& t, std::int64_t now_ns) noexcept {
  const bool busy = task_running_ || trajectory_running_ || sweep_running_;
  if (busy) status_before_ = task_status_;  // fixed-size copy
  ++counts_.tasks_accepted;
  task_status_.time_ns = now_ns;
  task_status_.control_client = t.control_client;  // who holds control, not who sent this
  control_epoch_ = t.control_epoch;
  task_status_.task_seq = t.seq;
  task_status_.kind = static_cast<std::int8_t>(t.kind);
  task_status_.progress = 0.0;
  switch (t.kind) {
    case lcm::TaskKind::kEnable:
      task_input_.enable = true;
      task_status_.state = exc::task_status_t::STATE_ACCEPTED;
      task_status_.set_message("enable requested");
      break;
    case lcm::TaskKind::kDisable:
      task_input_.disable = true;
      task_status_.state = exc::task_status_t::STATE_SUCCEEDED;
      task_status_.set_message("disabled: valves neutral");
      break;
    case lcm::TaskKind::kCancel:
      if (sweep_running_) {  // a constant-duty run has no path to decelerate on: neutral now
        end_sweep(exc::task_status_t::STATE_CANCELLED, "cancelled: valves neutral");
        break;
      }
      if (task_running_) {
        // A running dig or grade decelerates on its path and reports "cancelled: at rest".
        task_cancel_ = true;
        task_status_.state = exc::task_status_t::STATE_RUNNING;
        task_status_.set_message("cancelling: decelerating");
        break;
      }
      if (trajectory_running_) {
        // A running trajectory decelerates on its path and reports "cancelled: at rest".
        trajectory_cancel_ = true;
        task_status_.state = exc::task_status_t::STATE_RUNNING;
        task_status_.set_message("cancelling: decelerating");
        break;
      }
      task_input_.automation_mode = control::Mode::kNeutral;
      task_status_.state = exc::task_status_t::STATE_CANCELLED;
      task_status_.set_message("cancelled: no task running");
      break;
    case lcm::TaskKind::kTrajectory:
      start_wire_trajectory(t);
      break;
    case lcm::TaskKind::kDig:
    case lcm::TaskKind::kGrade:
      handle_dig_grade(t);
      break;
    case lcm::TaskKind::kCalibrationSweep:
      handle_sweep_task(t);
      break;
    case lcm::TaskKind::kPause:
    case lcm::TaskKind::kResume:
      handle_pause_task(t.kind == lcm::TaskKind::kPause);
      break;
  }
  task_status_dirty_ = true;
  if (busy && task_status_.state == exc::task_status_t::STATE_REJECTED) {
    // The running task's status would overwrite the refusal before it was published: the refusal
    // goes out this cycle on its own, the running task's status (still this task's) resumes next.
    rejection_ = task_status_;
    rejection_pending_ = true;
    task_status_ = status_before_;
    task_status_.control_client = t.control_client;
  }
}

void ControlLoop::drain_bus() noexcept {
  for (int batch = 0; batch < kMaxRxBatches; ++batch) {
    const std::size_t n = bus_.drain(rx_);
    for (std::size_t i = 0; i < n; ++i) {
      const can::CanFrame& f = rx_[i];
      ++counts_.frames_rx;
      if (frontend_.handle(f, estimator_, &kalman_)) continue;
      if (plc_.handle(f)) continue;
      ++counts_.frames_unknown;
    }
    if (n < rx_.size()) break;
  }
}

bool ControlLoop::poll_sensor_group() noexcept {
  drain_bus();
  const auto& frames = frontend_.counts().frames;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i] <= frames_at_cycle_[i]) return false;
  }
  return true;
}

void ControlLoop::note_sensor_age(std::int64_t send_ns) noexcept {
  age_.valid = true;
  age_.newest_ns = INT64_MAX;
  age_.oldest_ns = 0;
  for (int i = 0; i < core::kSensorCount; ++i) {
    const std::int64_t t = kalman_.newest_sample_ns(static_cast<core::Sensor>(i));
    if (t <= 0) {
      age_.valid = false;
      continue;
    }
    const std::int64_t a = send_ns - t;
    age_.age_ns[static_cast<std::size_t>(i)] = a;
    age_.newest_ns = std::min(age_.newest_ns, a);
    age_.oldest_ns = std::max(age_.oldest_ns, a);
  }
  if (!age_.valid) {
    age_.newest_ns = 0;
    return;
  }
  ++counts_.age_cycles;
  counts_.age_oldest_sum_ns += age_.oldest_ns;
  counts_.age_newest_sum_ns += age_.newest_ns;
  counts_.age_oldest_max_ns = std::max(counts_.age_oldest_max_ns, age_.oldest_ns);
}

void ControlLoop::read_commands(std::int64_t now_ns) noexcept {
  lcm::TeleopCommand t;
  // Only the newest teleop sample matters; stamp it with the loop's clock (see the header).
  if (commands_.read_teleop(t)) {
    teleop_ = t;
    teleop_.receive_time_ns = now_ns;
    have_teleop_ = true;
    control_epoch_ = t.control_epoch;
    ++counts_.teleop_accepted;
  }
  task_input_.enable = false;
  task_input_.disable = false;
  lcm::TaskCommand task;
  // Bounded: the receiver's queue holds at most kTaskQueueCapacity commands.
  for (int i = 0; i < kMaxTasksPerCycle && commands_.read_task(task); ++i) handle_task(task, now_ns);
}

void ControlLoop::cycle(std::int64_t now_ns, const PacerStats& pacer) noexcept {
  const std::int64_t cycle_start = monotonic_ns();

  // 1. Drain the bus and route every frame, a bounded number of batches per cycle.
  drain_bus();
  frames_at_cycle_ = frontend_.counts().frames;

  // 2. Estimate. A joint counts as moving while its duty is beyond the valve's dead zone.
  std::array<bool, 3> moving{};
  for (std::size_t j = 0; j < 3; ++j) {
    const core::JointModel& m = machine_.joint_model[j];
    moving[j] = std::abs(duty_[j]) > (duty_[j] > 0 ? m.positive.deadzone : m.negative.deadzone);
  }
  const core::EstimatedState& est = estimator_.update(now_ns, moving);
  // The velocity control feeds back: the supervisor keeps judging health and plausibility on the
  // slope estimate; the controllers get the Kalman filter's omega when the machine file asks for it.
  const core::JointKalmanState& kf = kalman_.update(now_ns);
  control_est_ = est;
  if (machine_.velocity_estimate.kind == core::VelocityEstimatorKind::kKalman && kf.valid &&
      kf.omega.allFinite()) {
    control_est_.omega = kf.omega;
  }

  // 3. Commands.
  read_commands(now_ns);
  preempt_task_by_teleop();

  // 4. Supervise.
  control::SupervisorInputs in;
  in.now_ns = now_ns;
  if (plc_.have_status()) {
    const can::PlcStatus& s = plc_.status();
    in.plc.valid = true;
    in.plc.state = to_control(s.state);
    in.plc.operator_lever = s.operator_lever;
    in.plc.estop_input = s.estop_input;
    in.plc.key_on = s.key_on;
    in.plc.last_valid_ns = plc_.status_time_ns();
  }
  if (have_teleop_) {
    in.teleop.present = true;
    in.teleop.receive_ns = teleop_.receive_time_ns;
    in.teleop.deadman = teleop_.deadman;
    in.teleop.requested_mode = to_control(teleop_.mode);
    in.teleop.axes_neutral = true;
    for (double a : teleop_.axes) {
      if (!(std::abs(a) <= kCentredAxis)) in.teleop.axes_neutral = false;
    }
  }
  in.task = task_input_;
  // Bus-off, or the bus refusing our command frames cycle after cycle: either way the PLC no longer
  // hears us, so stop (and let its watchdog, which is already counting, do the rest).
  in.bus_off = bus_.state() == can::BusState::kBusOff || tx_failure_streak_ >= kTxFailuresFault;
  in.consecutive_overruns = pacer.consecutive_overruns;
  in.control_epoch = control_epoch_;
  const control::SupervisorOutput& sup = supervisor_.update(est, in);
  if (sup.fault != control::Fault::kNone && sup.fault != last_fault_) ++counts_.faults;
  last_fault_ = sup.fault;
  if (task_input_.enable && !task_input_.disable) {
    task_status_.state =
        sup.enable_refused ? exc::task_status_t::STATE_REJECTED : exc::task_status_t::STATE_SUCCEEDED;
    task_status_.set_message(sup.enable_refused ? control::to_string(sup.enable_blocker) : "enabled");
    task_status_.enabled = sup.engaged;
    task_status_dirty_ = true;
  }
  if (task_status_.enabled != sup.engaged) {
    task_status_.enabled = sup.engaged;
    task_status_dirty_ = true;
  }

  // 5. Control. Neutral unless the supervisor allows motion in a mode this loop can drive.
  control(control_est_, sup, now_ns);

  // 6. Encode and send. A refused frame is counted; the PLC watchdog neutralises if it persists.
  const can::CanFrame cmd = plc_.command_frame(duty_, sup.request_plc_enable);
  kalman_.command(duty_, now_ns);  // the process model's input: the duty as it leaves
  // The loop's clock is the bus's (sample stamps are in it); within the cycle it stands still, so
  // the compute so far is added: the frame leaves that much after now_ns.
  note_sensor_age(now_ns + (monotonic_ns() - cycle_start));
  if (bus_.send(cmd) == can::IoStatus::kOk) {
    tx_failure_streak_ = 0;
  } else {
    ++counts_.tx_failures;
    ++tx_failure_streak_;
  }
  // The watchdog's health check: on time and still on the bus. A latched fault is not
  // unhealthy: the daemon is doing its job holding the valves neutral, and a restart would not
  // help; a daemon that cannot reach the bus is, and systemd restarts it.
  healthy_ = pacer.consecutive_overruns < machine_.safety.consecutive_overruns_fault &&
             bus_.state() != can::BusState::kBusOff && tx_failure_streak_ < kTxFailuresFault;

  ++counts_.cycles;
  if (duty_[0] != 0.0 || duty_[1] != 0.0 || duty_[2] != 0.0) ++counts_.cycles_moving;

  // 7. Hand the state over; the publisher thread does the encoding and the I/O.
  fill_snapshot(now_ns, pacer, cycle_start);
  sink_.publish_state(snapshot_);
  if (rejection_pending_) {
    rejection_.time_ns = now_ns;
    sink_.publish_task_status(rejection_);
    rejection_pending_ = false;  // task_status_dirty_ stays: the running task's status follows
  } else if (task_status_dirty_) {
    task_status_.time_ns = now_ns;
    sink_.publish_task_status(task_status_);
    task_status_dirty_ = false;
  }
  const std::int64_t spent = monotonic_ns() - cycle_start;
  if (spent > counts_.max_cycle_ns) counts_.max_cycle_ns = spent;
}

void ControlLoop::command_joint_velocity(const Eigen::Vector3d& omega_rad_s) noexcept {
  bench_velocity_ = omega_rad_s.allFinite();
  bench_omega_ = bench_velocity_ ? omega_rad_s : Eigen::Vector3d::Zero();
}

void ControlLoop::clear_joint_velocity() noexcept {
  bench_velocity_ = false;
  bench_omega_.setZero();
}

const char* ControlLoop::start_trajectory(const control::JointTrajectory& t) noexcept {
  ++counts_.tasks_accepted;
  task_status_.kind = static_cast<std::int8_t>(lcm::TaskKind::kTrajectory);
  task_status_.progress = 0.0;
  task_status_dirty_ = true;
  return begin_trajectory(t, nullptr);
}

void ControlLoop::start_wire_trajectory(const lcm::TaskCommand& t) noexcept {
  // The gate checked the count (4*N, N <= 24), finiteness and strictly increasing t_s >= 0.
  control::JointTrajectory& w = wire_trajectory_;
  w.count = 0;
  w.has_accel = false;
  w.derive_velocities = true;  // the wire carries positions; velocities from them, zero at the ends
  const char* why = nullptr;
  for (std::int32_t i = 0; i + 3 < t.num_params && why == nullptr; i += 4) {
    const auto k = static_cast<std::size_t>(i);
    control::TrajectoryPoint p;
    p.time_s = t.params[k];
    p.theta = core::JointVector(t.params[k + 1], t.params[k + 2], t.params[k + 3]);
    // Where the tip would be, by the machine file's arm: the workspace box is a hard rule, so a
    // waypoint outside it is refused rather than run into the limits stage's wall.
    const core::ArmPose pose = core::forward_kinematics(machine_.arm, p.theta);
    const core::WorkspaceLimits& box = machine_.limits.workspace;
    const Eigen::Vector2d& tip = pose.bucket_tip_m;
    if (tip.x() < box.x_min_m || tip.x() > box.x_max_m || tip.y() < box.z_min_m || tip.y() > box.z_max_m) {
      why = "rejected: a waypoint's bucket tip is outside the workspace";
    } else if (!w.push(p)) {
      why = "rejected: too many waypoints";
    }
  }
  if (why == nullptr && !control_est_.valid) why = "rejected: no valid estimate of the pose";
  if (why == nullptr) {
    (void)begin_trajectory(w, &control_est_.theta);
    return;
  }
  ++counts_.tasks_rejected;
  task_status_.state = exc::task_status_t::STATE_REJECTED;
  task_status_.set_message(why);
}

const char* ControlLoop::begin_trajectory(const control::JointTrajectory& t,
                                          const core::JointVector* pose) noexcept {
  const char* why =
      trajectory_running_ ? "rejected: a trajectory is already running" : modes_.load_trajectory(t, pose);
  if (why != nullptr) {
    ++counts_.tasks_rejected;
    task_status_.state = exc::task_status_t::STATE_REJECTED;
    task_status_.set_message(why);
    return why;
  }
  trajectory_running_ = true;
  trajectory_cancel_ = false;
  task_input_.automation_mode = control::Mode::kTrajectory;
  task_status_.state = exc::task_status_t::STATE_ACCEPTED;
  task_status_.set_message("trajectory accepted");
  return nullptr;
}

void ControlLoop::cancel_trajectory() noexcept {
  if (trajectory_running_) trajectory_cancel_ = true;
}

void ControlLoop::end_trajectory(std::int8_t state, const char* reason) noexcept {
  trajectory_running_ = false;
  trajectory_cancel_ = false;
  task_input_.automation_mode = control::Mode::kNeutral;
  task_status_.state = state;
  task_status_.set_message(reason);
  task_status_dirty_ = true;
}

void ControlLoop::control(const core::EstimatedState& est, const control::SupervisorOutput& sup,
                          std::int64_t now_ns) noexcept {
  control::ModeManagerInput mi;
  mi.motion_allowed = sup.motion_allowed;
  mi.kind = sup.motion_allowed ? control::controller_for(sup.mode) : control::ControllerKind::kNone;
  // The bench's joint velocity demands take the place of the operator's axes, under joint teleop's
  // rules (deadman, 200 ms, sticks centred at enable).
  if (mi.kind == control::ControllerKind::kJointTeleop && bench_velocity_) {
    mi.kind = control::ControllerKind::kJointVelocity;
  }
  mi.bucket_lock = have_teleop_ && teleop_.bucket_lock;
  mi.control.estimate = &est;
  mi.control.time_ns = now_ns;
  mi.control.dt_s = have_prev_now_ && now_ns > prev_now_ns_
                        ? static_cast<double>(now_ns - prev_now_ns_) * 1e-9
                        : machine_.plc.command_period_s;
  prev_now_ns_ = now_ns;
  have_prev_now_ = true;
  mi.control.command.axes = teleop_.axes;
  mi.control.command.omega = bench_omega_;
  mi.control.command.cancel = trajectory_cancel_ || task_cancel_;
  control_out_ = modes_.update(mi);
  duty_ = control_out_.duty;
  if (sweep_running_) update_sweep(sup);
  if (task_running_) step_task(sup);

  if (!trajectory_running_) return;
  // The trajectory's own rules: any stop the supervisor imposes (cab lever, deadman, fault) aborts
  // it — the arm is no longer where the trajectory is — and so does a tolerance violation; both
  // are published with their reason.
  if (sup.abort_task) {
    end_trajectory(exc::task_status_t::STATE_FAILED, control::to_string(sup.inhibit));
    return;
  }
  if (control_out_.active != control::ControllerKind::kTrajectory) return;  // waiting for the PLC
  const std::int8_t state = task_state_for(control_out_.status);
  if (state != exc::task_status_t::STATE_RUNNING) {
    end_trajectory(trajectory_cancel_ && control_out_.status == control::ControllerStatus::kFinished
                       ? exc::task_status_t::STATE_CANCELLED
                       : state,
                   control_out_.reason);
    return;
  }
  if (task_status_.state != exc::task_status_t::STATE_RUNNING) {
    task_status_.state = exc::task_status_t::STATE_RUNNING;
    task_status_dirty_ = true;
  }
  task_status_.set_message(control_out_.reason);
  task_status_.progress = control_out_.progress;
}

// --- the calibration sweep task (issue 10) -----------------------------------------------------

void ControlLoop::handle_sweep_task(const lcm::TaskCommand& t) noexcept {
  // The gate checked the count, the joint and 0 < |duty| <= 1 (lcm::to_task_command).
  control::CalibrationSweep s;
  s.joint = static_cast<int>(t.params[0]);
  s.duty = t.params[1];
  s.theta_stop_rad = t.params[2];
  --counts_.tasks_accepted;  // handle_task counted it; start_sweep counts it again
  (void)start_sweep(s);
}

const char* ControlLoop::start_sweep(const control::CalibrationSweep& s) noexcept {
  ++counts_.tasks_accepted;
  task_status_.kind = static_cast<std::int8_t>(lcm::TaskKind::kCalibrationSweep);
  task_status_.progress = 0.0;
  task_status_dirty_ = true;
  const core::EstimatedState& est = estimator_.state();
  const double theta_now = est.valid && s.joint >= 0 && s.joint < 3
                               ? est.theta[s.joint]
                               : std::numeric_limits<double>::quiet_NaN();
  const char* why = nullptr;
  if (sweep_running_) {
    why = "rejected: a calibration sweep is already running";
  } else if (trajectory_running_) {
    why = "rejected: a trajectory is running";
  } else {
    why = modes_.load_sweep(s, theta_now);
  }
  if (why != nullptr) {
    ++counts_.tasks_rejected;
    task_status_.state = exc::task_status_t::STATE_REJECTED;
    task_status_.set_message(why);
    return why;
  }
  sweep_running_ = true;
  task_input_.automation_mode = control::Mode::kCalibrationSweep;
  task_status_.state = exc::task_status_t::STATE_ACCEPTED;
  task_status_.set_message("calibration sweep accepted");
  return nullptr;
}

void ControlLoop::end_sweep(std::int8_t state, const char* reason) noexcept {
  sweep_running_ = false;
  task_input_.automation_mode = control::Mode::kNeutral;
  task_status_.state = state;
  task_status_.set_message(reason);
  task_status_dirty_ = true;
}

// ---- dig and grade ------------------------------------------------------------------------------
// Tasks are planned here, on the loop thread, in the cycle they arrive: the planner is
// allocation-free and bounded (docs/PLANNING.md), so no hand-off to another thread is needed and
// the plan always starts from this cycle's estimate.

const char* ControlLoop::refuse_task(const char* reason) noexcept {
  ++counts_.tasks_rejected;
  task_status_.state = exc::task_status_t::STATE_REJECTED;
  task_status_.set_message(reason);
  task_status_dirty_ = true;
  return reason;
}

void ControlLoop::handle_dig_grade(const lcm::TaskCommand& t) noexcept {
  --counts_.tasks_accepted;  // start_dig / start_grade count it
  const double* p = t.params.data();
  if (t.kind == lcm::TaskKind::kDig) {
    planning::DigRequest r;
    r.point = Eigen::Vector2d(p[0], p[1]);
    r.depth_m = p[2];
    if (t.num_params >= 5) {
      r.has_dump = true;
      r.dump = Eigen::Vector2d(p[3], p[4]);
    }
    if (t.num_params >= 6) {
      if (!(p[5] >= 1.0 && p[5] <= planning::DigSettings::kMaxCycles && p[5] == std::floor(p[5]))) {
        ++counts_.tasks_accepted;
        (void)refuse_task("rejected: dig cycles must be a whole number 1..10");
        return;
      }
      r.cycles = static_cast<int>(p[5]);
    }
    (void)start_dig(r);
  } else {
    planning::GradeRequest r;
    r.start = Eigen::Vector2d(p[0], p[1]);
    r.slope_rad = p[2];
    r.length_m = p[3];
    (void)start_grade(r);
  }
}

const char* ControlLoop::begin_task(control::Mode mode, std::int8_t kind) noexcept {
  ++counts_.tasks_accepted;
  task_status_.kind = kind;
  task_status_.progress = 0.0;
  task_status_dirty_ = true;
  if (task_running_ || trajectory_running_) return refuse_task("rejected: a task is already running");
  if (!control_est_.valid || !control_est_.theta.allFinite())
    return refuse_task("rejected: no valid estimate");
  task_mode_ = mode;
  return nullptr;
}

const char* ControlLoop::start_dig(const planning::DigRequest& r) noexcept {
  if (const char* e = begin_task(control::Mode::kDig, static_cast<std::int8_t>(lcm::TaskKind::kDig)))
    return e;
  if (const char* e = planning::validate(r)) return refuse_task(e);
  const planning::PlanResult res =
      planning::plan_dig_cycle(planner_, r, dig_settings_, 0, control_est_.theta, plan_scratch_);
  if (!res.ok()) return refuse_task(res.reason);
  if (const char* e = modes_.load_task_plan(plan_scratch_)) return refuse_task(e);
  dig_ = r;
  task_cycle_ = 0;
  task_running_ = true;
  task_cancel_ = false;
  task_input_.automation_mode = control::Mode::kDig;
  task_status_.state = exc::task_status_t::STATE_ACCEPTED;
  task_status_.set_message("dig accepted");
  return nullptr;
}

const char* ControlLoop::start_grade(const planning::GradeRequest& r) noexcept {
  if (const char* e = begin_task(control::Mode::kGrade, static_cast<std::int8_t>(lcm::TaskKind::kGrade))) {
    return e;
  }
  if (const char* e = planning::validate(r)) return refuse_task(e);
  double bucket = 0.0;
  const planning::PlanResult res =
      planning::plan_grade(planner_, r, grade_settings_, control_est_.theta, plan_scratch_, bucket);
  if (!res.ok()) return refuse_task(res.reason);
  if (const char* e = modes_.load_task_plan(plan_scratch_)) return refuse_task(e);
  grade_ = r;
  grade_bucket_rad_ = bucket;
  task_cycle_ = 0;
  task_running_ = true;
  task_cancel_ = false;
  task_input_.automation_mode = control::Mode::kGrade;
  task_status_.state = exc::task_status_t::STATE_ACCEPTED;
  task_status_.set_message("grade accepted");
  return nullptr;
}

void ControlLoop::pause_task(bool paused) noexcept {
  if (!task_running_) return;
  modes_.set_task_paused(paused);
  task_status_dirty_ = true;
}

void ControlLoop::handle_pause_task(bool paused) noexcept {
  // Only a dig or grade has a path to hold on: a trajectory is timed (it is cancelled instead), a
  // sweep is at constant duty. The status answers this command (its seq and kind, as a cancel).
  if (!task_running_) {
    (void)refuse_task(paused ? "rejected: pause: no dig or grade running"
                             : "rejected: resume: no dig or grade running");
    return;
  }
  if (!paused && task_cancel_) {
    (void)refuse_task("rejected: resume: the task is cancelling");
    return;
  }
  pause_task(paused);
  task_status_.state = exc::task_status_t::STATE_RUNNING;
  task_status_.set_message(paused ? "pausing: decelerating on the path" : "resumed");
}

void ControlLoop::end_task(std::int8_t state, const char* reason) noexcept {
  task_running_ = false;
  task_cancel_ = false;
  modes_.set_task_paused(false);
  task_input_.automation_mode = control::Mode::kNeutral;
  task_status_.state = state;
  task_status_.set_message(reason);
  task_status_dirty_ = true;
}

void ControlLoop::update_sweep(const control::SupervisorOutput& sup) noexcept {
  if (task_input_.automation_mode != control::Mode::kCalibrationSweep) {
    // Another task took the automation request (in-process start_trajectory): this run is over.
    duty_ = {0.0, 0.0, 0.0};
    end_sweep(exc::task_status_t::STATE_CANCELLED, "cancelled: another task started");
    return;
  }
  // Any stop the supervisor imposes (fault, cab lever, deadman, teleop timeout, disable) ends the
  // run: the data so far stays in EXC_STATE, the collect procedure decides whether to repeat it.
  if (sup.abort_task) {
    end_sweep(exc::task_status_t::STATE_FAILED,
              control::to_string(sup.fault != control::Fault::kNone ? sup.fault : sup.inhibit));
    return;
  }
  if (control_out_.active != control::ControllerKind::kCalibrationSweep) return;  // waiting for the PLC
  const control::CalibrationSweep& run = modes_.sweep().sweep();
  const auto j = static_cast<std::size_t>(run.joint);
  if (control_out_.status == control::ControllerStatus::kOk && control_out_.duty[j] != run.duty) {
    // The limits changed the duty (workspace box, speed): the run is no longer at constant duty,
    // and it is heading for a limit. Neutral in this cycle, not one later.
    duty_ = {0.0, 0.0, 0.0};
    end_sweep(exc::task_status_t::STATE_FAILED, "stopped: a limit slowed the sweep (workspace or speed)");
    return;
  }
  const std::int8_t state = task_state_for(control_out_.status);
  if (state != exc::task_status_t::STATE_RUNNING) {
    task_status_.progress = state == exc::task_status_t::STATE_SUCCEEDED ? 1.0 : control_out_.progress;
    end_sweep(state, control_out_.reason);
    return;
  }
  if (task_status_.state != exc::task_status_t::STATE_RUNNING) {
    task_status_.state = exc::task_status_t::STATE_RUNNING;
    task_status_.set_message(control_out_.reason);
    task_status_dirty_ = true;
  }
  task_status_.progress = control_out_.progress;
}

void ControlLoop::preempt_task_by_teleop() noexcept {
  // The operator deflecting a teleop stick takes over at once: the task ends before the supervisor
  // runs, so the same cycle is already the operator's (a cab lever is the supervisor's rule 5).
  if (!task_running_ || !have_teleop_ || !teleop_.deadman) return;
  for (double a : teleop_.axes) {
    if (!(std::abs(a) <= kCentredAxis)) {
      end_task(exc::task_status_t::STATE_CANCELLED, "operator teleop input took over");
      return;
    }
  }
}

void ControlLoop::step_task(const control::SupervisorOutput& sup) noexcept {
  if (sup.abort_task) {
    end_task(exc::task_status_t::STATE_FAILED, control::to_string(sup.inhibit));
    return;
  }
  const bool mine = control_out_.active == control::ControllerKind::kDig ||
                    control_out_.active == control::ControllerKind::kGrade;
  if (!mine) return;  // waiting for the PLC
  const bool dig = task_mode_ == control::Mode::kDig;
  const int cycles = dig ? dig_.cycles : 1;
  const std::int8_t state = task_state_for(control_out_.status);
  if (state != exc::task_status_t::STATE_RUNNING) {
    const bool done = control_out_.status == control::ControllerStatus::kFinished;
    if (done && task_cancel_) {
      end_task(exc::task_status_t::STATE_CANCELLED, control_out_.reason);
      return;
    }
    if (done && dig && task_cycle_ + 1 < cycles) {
      // The next cycle, planned from where this one ended (the layer below; thinner after a stall).
      planning::adapt_after_cycle(dig_, dig_settings_, task_cycle_, modes_.task().stalls() > 0);
      const planning::PlanResult res = planning::plan_dig_cycle(
          planner_, dig_, dig_settings_, task_cycle_ + 1, control_est_.theta, plan_scratch_);
      const char* e = res.ok() ? modes_.load_task_plan(plan_scratch_) : res.reason;
      if (e != nullptr) {
        end_task(exc::task_status_t::STATE_FAILED, e);
        return;
      }
      ++task_cycle_;
      return;
    }
    end_task(state, control_out_.reason);
    return;
  }
  if (task_status_.state != exc::task_status_t::STATE_RUNNING)
    task_status_.state = exc::task_status_t::STATE_RUNNING;
  const double progress = (task_cycle_ + control_out_.progress) / cycles;
  if (dig) {
    std::snprintf(task_text_.data(), task_text_.size(), "dig cycle %d/%d: %s", task_cycle_ + 1, cycles,
                  control_out_.reason);
  } else {
    std::snprintf(task_text_.data(), task_text_.size(), "grade: %s", control_out_.reason);
  }
  // Publish on a change of phase or state (and the 5 Hz status carries the progress).
  if (std::string_view(task_text_.data()) != std::string_view(task_status_.message.data())) {
    task_status_dirty_ = true;
  }
  task_status_.set_message(task_text_.data());
  task_status_.progress = progress;
}

void ControlLoop::fill_snapshot(std::int64_t now_ns, const PacerStats& pacer,
                                std::int64_t cycle_start_ns) noexcept {
  const core::EstimatedState& e = control_est_;
  const control::SupervisorOutput& sup = supervisor_.last();
  lcm::ArmStateSnapshot& s = snapshot_;
  s.time_ns = now_ns;
  s.seq = ++seq_;
  for (int j = 0; j < 3; ++j) {
    s.theta[static_cast<std::size_t>(j)] = e.theta[j];
    s.omega[static_cast<std::size_t>(j)] = e.omega[j];
  }
  for (int i = 0; i < 4; ++i) {
    s.phi[static_cast<std::size_t>(i)] = e.phi[i];
    s.sensor_health[static_cast<std::size_t>(i)] =
        static_cast<std::int8_t>(e.health[static_cast<std::size_t>(i)]);
    s.sensor_age_s[static_cast<std::size_t>(i)] =
        static_cast<double>(e.sample_age_ns[static_cast<std::size_t>(i)]) * 1e-9;
  }
  s.stick_end_x = e.pose.stick_end_m.x();
  s.stick_end_z = e.pose.stick_end_m.y();
  s.tip_x = e.pose.bucket_tip_m.x();
  s.tip_z = e.pose.bucket_tip_m.y();
  s.bucket_angle = e.pose.bucket_angle_rad;
  s.duty = duty_;
  s.mode =
      sup.fault != control::Fault::kNone ? exc::arm_state_t::MODE_FAULT : static_cast<std::int8_t>(sup.mode);
  s.enabled = sup.engaged;
  s.bucket_lock = control_out_.bucket_locked;  // on only in cycles where Eq. (15) drives the bucket
  const control::Fault shown = sup.fault != control::Fault::kNone ? sup.fault : sup.inhibit;
  s.fault_code = static_cast<std::int32_t>(shown);
  s.set_fault_text(control::to_string(shown));
  s.cycle_time_s = static_cast<double>(monotonic_ns() - cycle_start_ns) * 1e-9;
  s.jitter_s = static_cast<double>(pacer.last_jitter_ns) * 1e-9;
  s.overrun_count = pacer.overruns;
  if (plc_.have_status()) {
    const can::PlcStatus& p = plc_.status();
    s.plc_state = static_cast<std::int8_t>(p.state);
    s.plc_flags =
        static_cast<std::int8_t>((p.operator_lever ? 1 : 0) | (p.estop_input ? 2 : 0) | (p.key_on ? 4 : 0));
  }
  s.commands_dropped = static_cast<std::int64_t>(commands_.dropped());
}

}  // namespace exc::daemon
