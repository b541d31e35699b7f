// One 10 ms control cycle of excavatord (docs/ARCHITECTURE.md "One control cycle"):
//   drain CAN -> decode (SSI2 / PLC status) -> estimate (Eq. 1-2) -> read commands ->
//   supervise -> control (the ModeManager of exc/control/mode_manager.hpp: joint teleop,
//   Cartesian teleop Eq. (14), joint trajectories Eq. (13), the bucket-lock overlay Eq. (15), the
//   limits once, the FF-PID stage Eq. (10)-(12)) -> encode PLC command -> send ->
//   hand the state snapshot to the publisher.
//
// Commands: teleop and tasks from the CommandSource (LCM). A KIND_TRAJECTORY task (signed, its
// 4*N params t_s, theta1..3 waypoints) becomes a JointTrajectory (velocities derived, monotone
// cubic) checked before it is accepted: times, soft joint limits, every waypoint's tip inside the
// workspace box, reachable from the current pose within the joint speed limits; a refusal is
// published as REJECTED with its reason. Joint velocity demands have no wire message: exc-bench and
// the tests hand them (and trajectories, start_trajectory) to the loop in-process, under the same
// supervisor rules (a trajectory is the supervisor's kTrajectory automation mode: it needs the
// deadman too, and any stop, a tolerance violation or a cab lever, ends it with its reason in
// EXC_TASK_STATUS; KIND_CANCEL decelerates it on its path). KIND_PAUSE / KIND_RESUME hold and
// release a running dig or grade on its path (pause_task); with none running they are REJECTED.
//
// Real-time contract: cycle() neither allocates, locks, throws nor waits on I/O. Everything is
// sized at construction. Any fault, any error on the way, and every start-up drives all valves
// to neutral (duty 0) in that same cycle; the PLC's own watchdog is the second line.
//
// The loop knows time only as the now_ns it is given: CLOCK_MONOTONIC on the machine, simulated
// time on the sim bus; commands are stamped with that clock when the loop first reads them, so
// the 200 ms teleop rule is judged by local receive time in one clock domain.
//
// Every task command read gets a verdict (CommandSource::answer, after the cycle's controllers:
// accepted, or refused with the supervisor's / task layer's reason), which the LCM side signs
// and publishes on EXC_REPLY off this thread.
//
// The task state machine (which task runs, its start, refusal, pause, cancel, end and status) is
// task_runner.hpp's; the wire's constants and the decoding of task_cmd_t parameters are
// loop_mapping.hpp's. This file is the cycle.
#pragma once

#include <array>
#include <cstdint>

#include "exc/can/can_bus.hpp"
#include "exc/control/mode_manager.hpp"
#include "exc/control/supervisor.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/planning/planner.hpp"
#include "exc/planning/tasks.hpp"
#include "guidance.hpp"
#include "pacer.hpp"
#include "plc_link.hpp"
#include "rt_stats.hpp"
#include "sensor_frontend.hpp"
#include "task_runner.hpp"

namespace exc::daemon {

/// Where the loop's commands come from (the LCM receiver thread, or a test).
class CommandSource {
 public:
  virtual ~CommandSource() = default;
  virtual bool read_teleop(lcm::TeleopCommand& out) noexcept = 0;
  virtual bool read_task(lcm::TaskCommand& out) noexcept = 0;
  /// Commands refused so far (bad MAC, replay, second client, malformed).
  [[nodiscard]] virtual std::uint64_t dropped() const noexcept = 0;
  /// The loop's verdict on a task command it read, for the station's answer (EXC_REPLY). Must
  /// not block or allocate; a source that answers nobody ignores it.
  virtual void answer(const lcm::CommandVerdict& /*verdict*/) noexcept {}
};

/// Where the loop's state goes (the LCM publisher thread, or a test). Must never block.
class StateSink {
 public:
  virtual ~StateSink() = default;
  virtual void publish_state(const lcm::ArmStateSnapshot& s) noexcept = 0;
  virtual void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept = 0;
  /// EXC_GUIDANCE, with every state (a sink without a display ignores it).
  virtual void publish_guidance(const lcm::GuidanceSnapshot& /*g*/) noexcept {}
};

/// How old the inclinometers' newest samples are when a cycle's command frame leaves: the send
/// time (the cycle's time plus its compute up to the send) minus each sensor's newest measurement
/// time (the sample's stamp: receive time minus the latency the sensor reports) [ns].
struct SensorCommandAge {
  std::array<std::int64_t, core::kSensorCount> age_ns{};  ///< per sensor (boom, stick, bucket, cab)
  std::int64_t newest_ns = 0;                             ///< the youngest of the four
  std::int64_t oldest_ns = 0;  ///< the oldest of the four: the staleness the command rests on
  bool valid = false;          ///< every sensor has reported
};

/// Totals for the end-of-run summary and the tests.
struct LoopCounts {
  std::int64_t cycles = 0;
  std::int64_t cycles_moving = 0;  ///< cycles with a non-zero duty sent
  std::int64_t frames_rx = 0;
  std::int64_t frames_unknown = 0;  ///< neither ours nor the PLC's
  std::int64_t tx_failures = 0;     ///< PLC command frames the bus refused
  std::int64_t faults = 0;          ///< faults latched
  std::int64_t teleop_accepted = 0;
  std::int64_t tasks_accepted = 0;
  std::int64_t tasks_rejected = 0;
  std::int64_t max_cycle_ns = 0;  ///< longest cycle() compute time
  // Sensor-to-command age (SensorCommandAge) over the cycles where it was valid.
  std::int64_t age_cycles = 0;
  std::int64_t age_oldest_sum_ns = 0;
  std::int64_t age_oldest_max_ns = 0;
  std::int64_t age_newest_sum_ns = 0;
};

class ControlLoop {
 public:
  static constexpr std::size_t kRxBatch = 128;

  /// Throws std::invalid_argument if the machine file's sections do not make valid controller
  /// settings (start-up only).
  ControlLoop(const core::MachineConfig& machine, can::CanBus& bus, CommandSource& commands, StateSink& sink);

  /// One control cycle at now_ns; `pacer` carries the timing of the wait that preceded it.
  void cycle(std::int64_t now_ns, const PacerStats& pacer) noexcept;

  /// Sends one neutral command frame with the enable request cleared (shutdown, and the path
  /// every error takes). Returns whether the bus took it.
  bool send_neutral() noexcept;

  /// The sensor-group trigger (LoopRunner, Trigger::kSensorGroup): drains and routes what the bus
  /// holds now (the cycle's step 1, bounded the same way) and returns whether every inclinometer
  /// has delivered a sample since the last cycle. Real-time safe; never waits.
  bool poll_sensor_group() noexcept;

  /// Identifiers to accept on the bus, for kernel filters: the four inclinometers' angle frames,
  /// the PLC status, then the four sensors' angular-rate frames (accepted whether or not the
  /// machine file expects them, so that an unexpected gyro is counted, not filtered out unseen).
  [[nodiscard]] static std::array<std::uint32_t, 9> rx_ids(const core::MachineConfig& machine) noexcept;

  /// Bench and tests only (not a wire path): while set, a cycle in which the supervisor grants
  /// joint teleop drives these joint velocity demands [rad/s] (boom, stick, bucket) through the
  /// limits and the FF-PID stage instead of the teleop axes. Real-time safe.
  void command_joint_velocity(const Eigen::Vector3d& omega_rad_s) noexcept;
  /// Back to the teleop axes.
  void clear_joint_velocity() noexcept;
  /// Bench and tests only: loads `t` (times from the cycle the supervisor grants it, which anchors
  /// it) and requests the supervisor's kTrajectory mode, as a trajectory task would. nullptr when
  /// accepted, else the static reason (also published as a rejected task). Allocation-free.
  const char* start_trajectory(const control::JointTrajectory& t) noexcept;
  /// A cancel: the running trajectory decelerates to rest and finishes as cancelled.
  void cancel_trajectory() noexcept;
  // ---- dig and grade (docs/TASKS.md) ----------------------------------------------------------
  /// Starts a dig (as KIND_DIG would): has its first cycle planned from the current pose on the
  /// planning worker and, once the plan is loaded, requests the supervisor's kDig. nullptr when
  /// accepted, else the reason (also published as REJECTED; with PlanHandoff::kAsync a plan that
  /// fails ends the task REJECTED when it arrives).
  const char* start_dig(const planning::DigRequest& r) noexcept;
  /// Starts a grade (as KIND_GRADE would).
  const char* start_grade(const planning::GradeRequest& r) noexcept;
  /// Pauses (true) / resumes (false) the running dig or grade on its path.
  void pause_task(bool paused) noexcept;
  /// A dig or grade is requested and has not ended.
  [[nodiscard]] bool task_running() const noexcept { return tasks_.task_running(); }
  /// The running dig's cycle (0-based).
  [[nodiscard]] int task_cycle() const noexcept { return tasks_.task_cycle(); }
  /// The plan being played (the current dig cycle, or the grade).
  [[nodiscard]] const control::TaskPlan& task_plan() const noexcept { return modes_.task().plan(); }
  /// How dig and grade plans reach the loop (TaskRunner: kWait, the default, for lock-step runs;
  /// kAsync for the daemon paced in real time). Start-up.
  void set_plan_handoff(PlanHandoff h) noexcept { tasks_.set_plan_handoff(h); }
  /// The grade's locked bucket angle [rad] (NaN before a grade).
  [[nodiscard]] double grade_bucket_angle() const noexcept { return tasks_.grade_bucket_angle(); }

  /// Bench and tests only: FF, PID or FF-PID in the velocity stage (default: FF-PID).
  void set_velocity_mode(control::VelocityControlMode mode) noexcept { modes_.set_velocity_mode(mode); }
  /// Bench and tests only: online adaptation of the feedforward's gain (beyond the paper) on/off.
  void set_velocity_adaptation(bool on) noexcept { modes_.set_velocity_adaptation(on); }
  /// A trajectory is requested and has not ended.
  [[nodiscard]] bool trajectory_running() const noexcept { return tasks_.trajectory_running(); }
  /// The calibration sweep task (task_cmd_t KIND_CALIBRATION_SWEEP; also in-process for the bench):
  /// validates `s` (control::CalibrationSweepController::set_sweep: theta_stop inside the soft
  /// limits less the reversing margin, the current angle on the near side) and requests the
  /// supervisor's kCalibrationSweep mode, which needs the deadman like every automation mode.
  /// nullptr when accepted, else the static reason (published as REJECTED). Allocation-free.
  /// The run ends SUCCEEDED (theta_stop passed), CANCELLED (a cancel: neutral in that cycle) or
  /// FAILED with the reason (any stop the supervisor imposes, a limit slowing the duty, the
  /// controller's own stops); every end is neutral in the cycle it happens.
  const char* start_sweep(const control::CalibrationSweep& s) noexcept;
  [[nodiscard]] bool sweep_running() const noexcept { return tasks_.sweep_running(); }

  [[nodiscard]] const lcm::ArmStateSnapshot& snapshot() const noexcept { return snapshot_; }
  /// This cycle's EXC_GUIDANCE (guidance.hpp).
  [[nodiscard]] const lcm::GuidanceSnapshot& guidance() const noexcept { return guidance_.snapshot(); }
  /// The task status as published on EXC_TASK_STATUS (the running task's, or the last one's).
  [[nodiscard]] lcm::TaskStatusSnapshot task_status() const noexcept { return wire_status(tasks_.status()); }
  /// The task state machine.
  [[nodiscard]] const TaskRunner& tasks() const noexcept { return tasks_; }
  /// What the controllers did this cycle (demands before and after the limits, status, reason).
  [[nodiscard]] const control::ModeManagerOutput& control_output() const noexcept { return control_out_; }
  [[nodiscard]] const control::ModeManager& modes() const noexcept { return modes_; }
  /// The supervisor's estimate (health, theta, pose; omega by the slope).
  [[nodiscard]] const core::EstimatedState& estimate() const noexcept { return estimator_.state(); }
  /// The estimate the controllers are fed this cycle: estimate() with omega from the machine file's
  /// velocity_estimate.kind (the Kalman filter's once it is valid, else the slope). Published.
  [[nodiscard]] const core::EstimatedState& control_estimate() const noexcept { return control_est_; }
  [[nodiscard]] const core::JointKalmanState& kalman() const noexcept { return kalman_.state(); }
  [[nodiscard]] const control::SupervisorOutput& supervision() const noexcept { return supervisor_.last(); }
  [[nodiscard]] const LoopCounts& counts() const noexcept { return counts_; }
  /// The last cycle's sensor-to-command age.
  [[nodiscard]] const SensorCommandAge& sensor_command_age() const noexcept { return age_; }
  /// The loop's own real-time measurements since construction (rt_stats.hpp).
  [[nodiscard]] const RealtimeStats& realtime() const noexcept { return rt_; }
  [[nodiscard]] const PlcLink& plc() const noexcept { return plc_; }
  [[nodiscard]] const SensorFrontend& sensors() const noexcept { return frontend_; }
  /// Healthy for the systemd watchdog: its commands meet the PLC's deadline and reach the bus.
  [[nodiscard]] bool healthy() const noexcept { return healthy_; }

 private:
  void drain_bus() noexcept;
  // The steps of cycle() (control_loop.cpp says why each stands alone).
  const core::EstimatedState& estimate_arm(std::int64_t now_ns) noexcept;
  control::SupervisorInputs supervisor_inputs(std::int64_t now_ns, const PacerStats& pacer) noexcept;
  void send_command(const control::SupervisorOutput& sup, std::int64_t now_ns, std::int64_t cycle_start_ns,
                    std::int64_t command_gap_ns) noexcept;
  void publish_cycle(std::int64_t now_ns, const PacerStats& pacer, std::int64_t cycle_start_ns) noexcept;
  void note_sensor_age(std::int64_t send_ns) noexcept;
  void read_commands(std::int64_t now_ns) noexcept;
  /// The gate's control epoch of a command just read; a newer one drops the held teleop sample.
  void note_control_epoch(std::uint32_t epoch) noexcept;
  /// A task_cmd_t: decoded (loop_mapping.hpp) and handed to the task state machine.
  void handle_task(const lcm::TaskCommand& t) noexcept;
  /// The station's answer to t, from what handle_task left (an enable's waits for the supervisor).
  void note_verdict(const lcm::TaskCommand& t) noexcept;
  /// After the controllers: each verdict of the cycle, corrected by what the supervisor and the
  /// task layer made of its command in this cycle, to the source.
  void send_verdicts() noexcept;
  /// The state machine's status with the loop's fields (who holds control, enabled).
  [[nodiscard]] lcm::TaskStatusSnapshot wire_status(const TaskStatus& s) const noexcept;
  /// Step 5: the mode manager's controllers, then the task state machine on their outcome.
  void control(const core::EstimatedState& est, const control::SupervisorOutput& sup,
               std::int64_t now_ns) noexcept;
  void fill_snapshot(std::int64_t now_ns, const PacerStats& pacer, std::int64_t cycle_start_ns) noexcept;

  core::MachineConfig machine_;
  can::CanBus& bus_;
  CommandSource& commands_;
  StateSink& sink_;
  core::Estimator estimator_;
  core::JointKalman kalman_;
  bool any_accelerometer_ = false;  ///< a sensor is accelerometer-only: control takes the Kalman angles
  core::EstimatedState control_est_{};
  SensorFrontend frontend_;
  PlcLink plc_;
  control::Supervisor supervisor_;
  control::ModeManager modes_;
  control::ModeManagerOutput control_out_{};
  std::array<can::CanFrame, kRxBatch> rx_{};

  lcm::TeleopCommand teleop_{};
  bool have_teleop_ = false;
  std::uint32_t control_epoch_ = 0;                 // the gate's, from the newest command (supervisor rule 8)
  std::array<lcm::CommandVerdict, 16> verdicts_{};  // this cycle's, one per task read (at most 16)
  std::size_t verdict_count_ = 0;
  std::array<double, 3> duty_{};
  bool bench_velocity_ = false;
  Eigen::Vector3d bench_omega_ = Eigen::Vector3d::Zero();
  control::JointTrajectory wire_trajectory_{};  // the wire's waypoints, converted (fixed storage)
  bool have_prev_now_ = false;
  std::int64_t prev_now_ns_ = 0;
  control::Fault last_fault_ = control::Fault::kNone;
  lcm::ArmStateSnapshot snapshot_{};
  lcm::ClientId control_client_{};  // who holds control (the gate's, from the newest task command)
  bool published_enabled_ = false;  // `enabled` as last published on EXC_TASK_STATUS
  bool status_changed_ = false;     // the loop's part of the status changed (enabled)
  LoopCounts counts_;
  TaskRunner tasks_;         // after counts_ and modes_: it counts into the one and drives the other
  GuidanceFiller guidance_;  // EXC_GUIDANCE: the design of the last accepted dig / grade
  SensorCommandAge age_{};
  RealtimeStats rt_{};
  std::int64_t newest_sensor_arrival_ns_ = 0;  // receive stamp of the newest sensor frame routed
  std::int64_t last_send_ns_ = 0;              // when the last cycle's command frame left
  bool have_sent_ = false;                     // a cycle has sent a command frame
  std::array<std::uint64_t, core::kSensorCount> frames_at_cycle_{};  // sensor frames at the last cycle
  std::int64_t seq_ = 0;
  int tx_failure_streak_ = 0;  // command frames refused in a row
  bool healthy_ = true;
};

}  // namespace exc::daemon
