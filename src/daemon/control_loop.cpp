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
  // The modes a registered controller drives (control::kControllers); any other is refused by the
  // supervisor rather than granted and driving nothing.
  c.drivable_modes = control::drivable_modes();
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
      tasks_(machine, modes_, counts_.tasks_accepted, counts_.tasks_rejected),
      guidance_(machine) {
  for (const core::SensorMapping& s : machine.sensors.sensor)
    any_accelerometer_ = any_accelerometer_ || s.model == core::SensorModel::kAccelerometer;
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

void ControlLoop::handle_task(const lcm::TaskCommand& t) noexcept {
  // The status is stamped with the cycle's time when it is published.
  control_client_ = t.control_client;  // who holds control, not who sent this
  note_control_epoch(t.control_epoch);
  const std::int64_t seq = t.seq;
  switch (t.kind) {
    case lcm::TaskKind::kEnable:
      tasks_.request_enable(seq);
      break;
    case lcm::TaskKind::kDisable:
      tasks_.request_disable(seq);
      break;
    case lcm::TaskKind::kCancel:
      tasks_.cancel(seq);
      break;
    case lcm::TaskKind::kTrajectory:
      if (const char* why = to_trajectory(t, machine_, wire_trajectory_)) {
        tasks_.reject(CommandKind::kTrajectory, seq, why);
      } else if (!control_est_.valid) {
        tasks_.reject(CommandKind::kTrajectory, seq, "rejected: no valid estimate of the pose");
      } else {
        (void)tasks_.start_trajectory(wire_trajectory_, &control_est_.theta, seq);
      }
      break;
    case lcm::TaskKind::kDig: {
      planning::DigRequest r;
      if (const char* why = to_dig_request(t, r)) {
        tasks_.reject(CommandKind::kDig, seq, why);
      } else {
        (void)tasks_.start_dig(r, control_est_, seq);
      }
      break;
    }
    case lcm::TaskKind::kGrade:
      (void)tasks_.start_grade(to_grade_request(t), control_est_, seq);
      break;
    case lcm::TaskKind::kCalibrationSweep:
      (void)tasks_.start_sweep(to_sweep(t), control_est_, seq);
      break;
    case lcm::TaskKind::kPause:
    case lcm::TaskKind::kResume:
      tasks_.pause(t.kind == lcm::TaskKind::kPause, seq);
      break;
  }
}

lcm::TaskStatusSnapshot ControlLoop::wire_status(const TaskStatus& st) const noexcept {
  lcm::TaskStatusSnapshot w;
  w.control_client = control_client_;
  w.enabled = supervisor_.last().engaged;
  w.task_seq = st.seq;
  w.kind = to_wire(st.type);
  w.state = to_wire(st.state);
  w.progress = st.progress;
  w.message = st.message;
  return w;
}

void ControlLoop::drain_bus() noexcept {
  for (int batch = 0; batch < kMaxRxBatches; ++batch) {
    const std::size_t n = bus_.drain(rx_);
    for (std::size_t i = 0; i < n; ++i) {
      const can::CanFrame& f = rx_[i];
      ++counts_.frames_rx;
      if (frontend_.handle(f, estimator_, &kalman_)) {
        newest_sensor_arrival_ns_ = std::max(newest_sensor_arrival_ns_, f.timestamp_ns);
        continue;
      }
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
  rt_.sensor_to_command.add(age_.newest_ns);
  rt_.sensor_to_command_oldest.add(age_.oldest_ns);
  ++counts_.age_cycles;
  counts_.age_oldest_sum_ns += age_.oldest_ns;
  counts_.age_newest_sum_ns += age_.newest_ns;
  counts_.age_oldest_max_ns = std::max(counts_.age_oldest_max_ns, age_.oldest_ns);
}

namespace {
// Epochs count up by one per change of holder (uint32, wrapping): a is after b.
bool epoch_after(std::uint32_t a, std::uint32_t b) noexcept {
  return static_cast<std::int32_t>(a - b) > 0;
}
}  // namespace

void ControlLoop::note_control_epoch(std::uint32_t epoch) noexcept {
  // The teleop mailbox and the task queue are read one after the other, so a sample accepted
  // before a change of holder can be read after it: the loop's epoch never goes back.
  if (!epoch_after(epoch, control_epoch_)) return;
  control_epoch_ = epoch;
  // Another holder (or none): the previous holder's last sample is dropped, so its axes drive
  // nothing and its centred sticks never arm the new holder (supervisor rule 8).
  if (have_teleop_ && teleop_.control_epoch != epoch) {
    teleop_ = lcm::TeleopCommand{};
    have_teleop_ = false;
  }
}

void ControlLoop::read_commands(std::int64_t now_ns) noexcept {
  lcm::TeleopCommand t;
  // Only the newest teleop sample matters; stamp it with the loop's clock (see the header). One
  // from before the current holder took control is not a command any more.
  if (commands_.read_teleop(t) && !epoch_after(control_epoch_, t.control_epoch)) {
    note_control_epoch(t.control_epoch);
    teleop_ = t;
    teleop_.receive_time_ns = now_ns;
    have_teleop_ = true;
    ++counts_.teleop_accepted;
  }
  tasks_.begin_cycle();
  lcm::TaskCommand task;
  // Bounded: the receiver's queue holds at most kTaskQueueCapacity commands.
  for (int i = 0; i < kMaxTasksPerCycle && commands_.read_task(task); ++i) {
    handle_task(task);
    note_verdict(task);
    guidance_.note_task(task, tasks_.last_answer());
  }
}

void ControlLoop::note_verdict(const lcm::TaskCommand& t) noexcept {
  static_assert(std::tuple_size_v<decltype(verdicts_)> >= kMaxTasksPerCycle, "one verdict per task read");
  if (verdict_count_ >= verdicts_.size()) return;
  lcm::CommandVerdict& v = verdicts_[verdict_count_++];
  v.client = t.client;
  v.seq = t.seq;
  v.kind = t.kind;
  const TaskStatus& a = tasks_.last_answer();
  const bool refused = a.state == TaskState::kRejected || a.state == TaskState::kFailed;
  v.result = refused ? lcm::ReplyResult::kRejected : lcm::ReplyResult::kAccepted;
  v.set_reason(a.message.data());
}

void ControlLoop::send_verdicts() noexcept {
  // After the supervisor and the controllers: a command accepted by the task layer may have been
  // refused in this same cycle (an enable the supervisor refused, a dig it aborted because the
  // machine is not enabled). The task status still about the command says so.
  const TaskStatus& st = tasks_.status();
  for (std::size_t i = 0; i < verdict_count_; ++i) {
    lcm::CommandVerdict& v = verdicts_[i];
    const bool current = st.seq == v.seq && to_wire(st.type) == static_cast<std::int8_t>(v.kind);
    if (v.result == lcm::ReplyResult::kAccepted && current) {
      const bool ok = v.kind == lcm::TaskKind::kEnable
                          ? st.state == TaskState::kSucceeded
                          : st.state != TaskState::kRejected && st.state != TaskState::kFailed;
      v.result = ok ? lcm::ReplyResult::kAccepted : lcm::ReplyResult::kRejected;
      v.set_reason(st.message.data());
    } else if (v.result == lcm::ReplyResult::kAccepted && v.kind == lcm::TaskKind::kEnable) {
      v.result = lcm::ReplyResult::kRejected;
      v.set_reason("enable superseded by a later command in the same cycle");
    }
    commands_.answer(v);
  }
  verdict_count_ = 0;
}

void ControlLoop::cycle(std::int64_t now_ns, const PacerStats& pacer) noexcept {
  const std::int64_t cycle_start = monotonic_ns();

  // 1. Drain the bus and route every frame, a bounded number of batches per cycle.
  drain_bus();
  frames_at_cycle_ = frontend_.counts().frames;

  // 2. Estimate.
  const core::EstimatedState& est = estimate_arm(now_ns);

  // 3. Commands.
  read_commands(now_ns);
  if (have_teleop_) {
    bool centred = true;
    for (double a : teleop_.axes) {
      if (!(std::abs(a) <= kCentredAxis)) centred = false;
    }
    tasks_.preempt_by_teleop(teleop_.deadman, centred);
  }

  // 4. Supervise.
  const control::SupervisorInputs in = supervisor_inputs(now_ns, pacer);
  const control::SupervisorOutput& sup = supervisor_.update(est, in);
  if (sup.fault != control::Fault::kNone && sup.fault != last_fault_) ++counts_.faults;
  last_fault_ = sup.fault;
  tasks_.note_enable(sup);
  // The status carries `enabled`: a change of it is news even when the task's is not.
  if (published_enabled_ != sup.engaged) status_changed_ = true;

  // 5. Control. Neutral unless the supervisor allows motion in a mode this loop can drive.
  control(control_est_, sup, now_ns);
  send_verdicts();  // every task command read this cycle is answered, now its fate is known

  // 6. Encode and send.
  send_command(sup, now_ns, cycle_start, in.command_gap_ns);
  ++counts_.cycles;
  if (duty_[0] != 0.0 || duty_[1] != 0.0 || duty_[2] != 0.0) ++counts_.cycles_moving;

  // 7. Hand the state over; the publisher thread does the encoding and the I/O.
  publish_cycle(now_ns, pacer, cycle_start);
  const std::int64_t spent = monotonic_ns() - cycle_start;
  if (spent > counts_.max_cycle_ns) counts_.max_cycle_ns = spent;
  rt_.compute.add(spent);
}

// Step 2 of a cycle on its own: two estimators and the choice of which one control reads.
const core::EstimatedState& ControlLoop::estimate_arm(std::int64_t now_ns) noexcept {
  // A joint counts as moving while its duty is beyond the valve's dead zone.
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
  // Accelerometer-only sensors read the arm's acceleration as tilt (tens of degrees at a hard start
  // or stop): the angles control uses come from the Kalman filter, which weighs those readings by
  // the artefact the valve model predicts (core::JointKalmanConfig::accelerometer), once every
  // sensor is healthy. The supervisor keeps judging the sensors' own readings.
  if (any_accelerometer_ && est.valid && kf.valid && kf.theta.allFinite()) {
    control_est_.theta = kf.theta;
    control_est_.omega = kf.omega;
    control_est_.pose = core::forward_kinematics(machine_.arm, kf.theta);
  }
  return est;
}

// Step 4's inputs on their own: the translation of PLC frames, teleop and task commands and the
// bus's health into the supervisor's plain structs (exc_control knows no CAN or LCM).
control::SupervisorInputs ControlLoop::supervisor_inputs(std::int64_t now_ns,
                                                         const PacerStats& pacer) noexcept {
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
    in.teleop.control_epoch = teleop_.control_epoch;
    in.teleop.axes_neutral = true;
    for (double a : teleop_.axes) {
      if (!(std::abs(a) <= kCentredAxis)) in.teleop.axes_neutral = false;
    }
  }
  in.task = tasks_.input();
  // Bus-off, or the bus refusing our command frames cycle after cycle: either way the PLC no longer
  // hears us, so stop (and let its watchdog, which is already counting, do the rest).
  in.bus_off = bus_.state() == can::BusState::kBusOff || tx_failure_streak_ >= kTxFailuresFault;
  // The PLC's deadline: how long since the previous command frame left (in the loop's clock: the
  // bus's time, CLOCK_MONOTONIC on the machine). The start-up neutral does not count: the PLC is
  // neutral then whatever it hears.
  in.command_gap_ns = have_sent_ ? now_ns - last_send_ns_ + pacer.stall_ns : 0;
  in.control_epoch = control_epoch_;
  return in;
}

// Step 6 on its own: the frame, its send time and ages, and the health the service watchdog reads.
// A refused frame is counted; the PLC watchdog neutralises if it persists.
void ControlLoop::send_command(const control::SupervisorOutput& sup, std::int64_t now_ns,
                               std::int64_t cycle_start_ns, std::int64_t command_gap_ns) noexcept {
  const can::CanFrame cmd = plc_.command_frame(duty_, sup.request_plc_enable);
  kalman_.command(duty_, now_ns);  // the process model's input: the duty as it leaves
  // The loop's clock is the bus's (sample stamps are in it); within the cycle it stands still, so
  // the compute so far is added: the frame leaves that much after now_ns.
  const std::int64_t send_ns = now_ns + (monotonic_ns() - cycle_start_ns);
  note_sensor_age(send_ns);
  if (newest_sensor_arrival_ns_ > 0) rt_.arrival_to_command.add(send_ns - newest_sensor_arrival_ns_);
  last_send_ns_ = send_ns;
  have_sent_ = true;
  if (bus_.send(cmd) == can::IoStatus::kOk) {
    tx_failure_streak_ = 0;
  } else {
    ++counts_.tx_failures;
    ++tx_failure_streak_;
  }
  // The watchdog's health check: on time and still on the bus. A latched fault is not
  // unhealthy: the daemon is doing its job holding the valves neutral, and a restart would not
  // help; a daemon that cannot reach the bus is, and systemd restarts it.
  healthy_ = static_cast<double>(command_gap_ns) * 1e-9 <= machine_.plc.watchdog_s &&
             bus_.state() != can::BusState::kBusOff && tx_failure_streak_ < kTxFailuresFault;
}

// Step 7 on its own: the state snapshot every cycle, and at most one task status.
void ControlLoop::publish_cycle(std::int64_t now_ns, const PacerStats& pacer,
                                std::int64_t cycle_start_ns) noexcept {
  fill_snapshot(now_ns, pacer, cycle_start_ns);
  sink_.publish_state(snapshot_);
  sink_.publish_guidance(guidance_.fill(now_ns, seq_, control_est_, supervisor_.last(), control_out_,
                                        modes_.task(), tasks_.task_running(), tasks_.grade_bucket_angle()));
  // One task status per cycle (the publisher keeps only the newest): a command refused while
  // another task ran goes out first, the running task's status (still dirty) follows next cycle.
  if (TaskStatus refused; tasks_.take_rejection(refused)) {
    lcm::TaskStatusSnapshot w = wire_status(refused);
    w.time_ns = now_ns;
    sink_.publish_task_status(w);
  } else if (tasks_.dirty() || status_changed_) {
    lcm::TaskStatusSnapshot w = wire_status(tasks_.status());
    w.time_ns = now_ns;
    sink_.publish_task_status(w);
    tasks_.clear_dirty();
    status_changed_ = false;
    published_enabled_ = w.enabled;
  }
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
  return tasks_.start_trajectory(t, nullptr, TaskRunner::kKeepSeq);
}

void ControlLoop::cancel_trajectory() noexcept {
  tasks_.cancel_trajectory();
}

const char* ControlLoop::start_sweep(const control::CalibrationSweep& s) noexcept {
  return tasks_.start_sweep(s, estimator_.state(), TaskRunner::kKeepSeq);
}

const char* ControlLoop::start_dig(const planning::DigRequest& r) noexcept {
  return tasks_.start_dig(r, control_est_, TaskRunner::kKeepSeq);
}

const char* ControlLoop::start_grade(const planning::GradeRequest& r) noexcept {
  return tasks_.start_grade(r, control_est_, TaskRunner::kKeepSeq);
}

void ControlLoop::pause_task(bool paused) noexcept {
  tasks_.set_paused(paused);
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
  mi.control.command.cancel = tasks_.cancel_requested();
  control_out_ = modes_.update(mi);
  duty_ = control_out_.duty;
  // The running task is judged on what the supervisor and its controller did this cycle; an end
  // that must be neutral now (a sweep slowed by a limit) zeroes the duty before it is sent.
  tasks_.after_control(sup, control_out_, est, duty_);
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
    // Never heard: +infinity (arm_state_t.lcm), so that any "age below a limit" test says stale.
    const std::int64_t age_ns = e.sample_age_ns[static_cast<std::size_t>(i)];
    s.sensor_age_s[static_cast<std::size_t>(i)] = age_ns == core::kNeverHeardNs
                                                      ? std::numeric_limits<double>::infinity()
                                                      : static_cast<double>(age_ns) * 1e-9;
  }
  s.stick_end_x = e.pose.stick_end_m.x();
  s.stick_end_z = e.pose.stick_end_m.y();
  s.tip_x = e.pose.bucket_tip_m.x();
  s.tip_z = e.pose.bucket_tip_m.y();
  s.bucket_angle = e.pose.bucket_angle_rad;
  s.duty = duty_;
  s.mode = to_wire_mode(sup);
  s.enabled = sup.engaged;
  s.bucket_lock = control_out_.bucket_locked;  // on only in cycles where Eq. (15) drives the bucket
  // The latched fault; else, while disengaged, what would refuse an enable now (a sensor never
  // heard, a silent PLC: "not enabled" alone hid it); else why this cycle does not move.
  control::Fault shown = sup.inhibit;
  int joint = control::kNoJoint;
  double value = std::numeric_limits<double>::quiet_NaN(), limit = value;
  if (sup.fault != control::Fault::kNone) {
    shown = sup.fault;
    joint = sup.fault_joint;
    value = sup.fault_value;
    limit = sup.fault_limit;
  } else if (!sup.engaged && sup.enable_blocker != control::Fault::kNone) {
    shown = sup.enable_blocker;
    joint = sup.enable_blocker_joint;
    value = sup.enable_blocker_value;
    limit = sup.enable_blocker_limit;
  }
  s.fault_code = static_cast<std::int32_t>(shown);
  std::array<char, 64> text{};  // the wire's fault_text holds 63 characters
  s.set_fault_text(control::describe_fault(shown, joint, value, limit, text.data(), text.size()));
  s.cycle_time_s = static_cast<double>(monotonic_ns() - cycle_start_ns) * 1e-9;
  s.jitter_s = static_cast<double>(pacer.last_lateness_ns) * 1e-9;
  s.overrun_count = pacer.late_cycles;
  rt_.add_lateness(pacer.last_lateness_ns);
  rt_.late_cycles = pacer.late_cycles;
  s.lateness_histogram = rt_.lateness_classes;
  s.lateness_max_s = static_cast<double>(rt_.lateness.max_ns()) * 1e-9;
  s.arrival_to_command_s = newest_sensor_arrival_ns_ > 0
                               ? static_cast<double>(last_send_ns_ - newest_sensor_arrival_ns_) * 1e-9
                               : std::numeric_limits<double>::quiet_NaN();
  s.sensor_to_command_s =
      age_.valid ? static_cast<double>(age_.newest_ns) * 1e-9 : std::numeric_limits<double>::quiet_NaN();
  // Percentiles scan the histograms' buckets (a few microseconds): once every 100 cycles.
  if (seq_ % 100 == 1) {
    s.lateness_p99_s = static_cast<double>(rt_.lateness.percentile_ns(0.99)) * 1e-9;
    s.compute_p99_s = static_cast<double>(rt_.compute.percentile_ns(0.99)) * 1e-9;
    s.arrival_to_command_p99_s = static_cast<double>(rt_.arrival_to_command.percentile_ns(0.99)) * 1e-9;
    s.sensor_to_command_p99_s = static_cast<double>(rt_.sensor_to_command.percentile_ns(0.99)) * 1e-9;
  }
  if (plc_.have_status()) {
    const can::PlcStatus& p = plc_.status();
    s.plc_state = static_cast<std::int8_t>(p.state);
    s.plc_flags =
        static_cast<std::int8_t>((p.operator_lever ? 1 : 0) | (p.estop_input ? 2 : 0) | (p.key_on ? 4 : 0));
  }
  s.commands_dropped = static_cast<std::int64_t>(commands_.dropped());
}

}  // namespace exc::daemon
