#include "control_loop.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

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
  // (the calibration sweep is driven since issue 10) are refused by the supervisor rather than granted and
  // driving nothing.
  c.drivable_modes = 0;
  for (const control::Mode mode : {control::Mode::kJointTeleop, control::Mode::kCartesianTeleop,
                                   control::Mode::kTrajectory, control::Mode::kCalibrationSweep}) {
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
      modes_(machine.joint_model, machine.arm, mode_manager_settings(machine)) {
  task_status_.set_message("idle");
}

std::array<std::uint32_t, 5> ControlLoop::rx_ids(const core::MachineConfig& machine) noexcept {
  const SensorFrontend frontend(machine.sensors);
  can::J1939Id plc;
  plc.priority = can::kPriorityControl;
  plc.pgn = can::kPgnPlcStatus;
  plc.source = machine.plc.source_address;
  return {frontend.frame_id(core::kBoomSensor), frontend.frame_id(core::kStickSensor),
          frontend.frame_id(core::kBucketSensor), frontend.frame_id(core::kCabSensor), can::compose_id(plc)};
}

bool ControlLoop::send_neutral() noexcept {
  duty_ = {0.0, 0.0, 0.0};
  return bus_.send(plc_.command_frame(duty_, false)) == can::IoStatus::kOk;
}

void ControlLoop::handle_task(const lcm::TaskCommand& t, std::int64_t now_ns) noexcept {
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
    case lcm::TaskKind::kDig:
    case lcm::TaskKind::kGrade:
    case lcm::TaskKind::kTrajectory:
      // Dig and grade need task controllers this daemon does not have; the trajectory message
      // (points, signed) is not on the wire yet (exc-bench and tests use start_trajectory). Refused
      // explicitly rather than accepted and ignored.
      ++counts_.tasks_rejected;
      task_status_.state = exc::task_status_t::STATE_REJECTED;
      task_status_.set_message("rejected: this daemon has no automation controllers for this task kind");
      break;
    case lcm::TaskKind::kCalibrationSweep:
      handle_sweep_task(t);
      break;
  }
  task_status_dirty_ = true;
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
  if (task_status_dirty_) {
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
  const char* why =
      trajectory_running_ ? "rejected: a trajectory is already running" : modes_.load_trajectory(t);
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
  mi.control.command.cancel = trajectory_cancel_;
  control_out_ = modes_.update(mi);
  duty_ = control_out_.duty;
  if (sweep_running_) update_sweep(sup);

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
