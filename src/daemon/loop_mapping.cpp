#include "loop_mapping.hpp"

#include <cmath>

#include <stdexcept>
#include <string>
#include "exc/core/arm_kinematics.hpp"

namespace exc::daemon {

control::PlcState to_control(can::PlcState s) noexcept {
  switch (s) {
    case can::PlcState::kNeutral:
      return control::PlcState::kNeutral;
    case can::PlcState::kEnabled:
      return control::PlcState::kEnabled;
    case can::PlcState::kWatchdogTripped:
      return control::PlcState::kWatchdog;
    case can::PlcState::kEStop:
      return control::PlcState::kEStop;
  }
  return control::PlcState::kNeutral;
}

control::Mode to_control(lcm::TeleopMode m) noexcept {
  // An unknown byte never reaches here (messages.cpp validates the mode); neutral is the safe
  // answer if one did.
  switch (m) {
    case lcm::TeleopMode::kJoint:
      return control::Mode::kJointTeleop;
    case lcm::TeleopMode::kCartesian:
      return control::Mode::kCartesianTeleop;
  }
  return control::Mode::kNeutral;
}

std::int8_t to_wire_mode(const control::SupervisorOutput& sup) noexcept {
  // control::Mode's values are arm_state_t's MODE_* by construction (exc/control/modes.hpp).
  static_assert(static_cast<std::int8_t>(control::Mode::kCalibrationSweep) ==
                exc::arm_state_t::MODE_CALIBRATION);
  static_assert(static_cast<std::int8_t>(control::Mode::kCount) == exc::arm_state_t::MODE_FAULT);
  return sup.fault != control::Fault::kNone ? exc::arm_state_t::MODE_FAULT
                                            : static_cast<std::int8_t>(sup.mode);
}

std::int8_t to_wire(TaskState s) noexcept {
  switch (s) {
    case TaskState::kIdle:
      return exc::task_status_t::STATE_IDLE;
    case TaskState::kAccepted:
      return exc::task_status_t::STATE_ACCEPTED;
    case TaskState::kRunning:
      return exc::task_status_t::STATE_RUNNING;
    case TaskState::kSucceeded:
      return exc::task_status_t::STATE_SUCCEEDED;
    case TaskState::kFailed:
      return exc::task_status_t::STATE_FAILED;
    case TaskState::kCancelled:
      return exc::task_status_t::STATE_CANCELLED;
    case TaskState::kRejected:
      return exc::task_status_t::STATE_REJECTED;
  }
  return exc::task_status_t::STATE_FAILED;
}

std::int8_t to_wire(CommandKind t) noexcept {
  switch (t) {
    case CommandKind::kNone:
      return 0;
    case CommandKind::kEnable:
      return exc::task_cmd_t::KIND_ENABLE;
    case CommandKind::kDisable:
      return exc::task_cmd_t::KIND_DISABLE;
    case CommandKind::kCancel:
      return exc::task_cmd_t::KIND_CANCEL;
    case CommandKind::kTrajectory:
      return exc::task_cmd_t::KIND_TRAJECTORY;
    case CommandKind::kDig:
      return exc::task_cmd_t::KIND_DIG;
    case CommandKind::kGrade:
      return exc::task_cmd_t::KIND_GRADE;
    case CommandKind::kCalibrationSweep:
      return exc::task_cmd_t::KIND_CALIBRATION_SWEEP;
    case CommandKind::kPause:
      return exc::task_cmd_t::KIND_PAUSE;
    case CommandKind::kResume:
      return exc::task_cmd_t::KIND_RESUME;
  }
  return 0;
}

CommandKind to_task_type(lcm::TaskKind k) noexcept {
  switch (k) {
    case lcm::TaskKind::kEnable:
      return CommandKind::kEnable;
    case lcm::TaskKind::kDisable:
      return CommandKind::kDisable;
    case lcm::TaskKind::kCancel:
      return CommandKind::kCancel;
    case lcm::TaskKind::kDig:
      return CommandKind::kDig;
    case lcm::TaskKind::kGrade:
      return CommandKind::kGrade;
    case lcm::TaskKind::kTrajectory:
      return CommandKind::kTrajectory;
    case lcm::TaskKind::kCalibrationSweep:
      return CommandKind::kCalibrationSweep;
    case lcm::TaskKind::kPause:
      return CommandKind::kPause;
    case lcm::TaskKind::kResume:
      return CommandKind::kResume;
  }
  return CommandKind::kNone;
}

const char* to_trajectory(const lcm::TaskCommand& t, const core::MachineConfig& m,
                          control::JointTrajectory& w) noexcept {
  // The gate checked the count (4*N, N <= 24), finiteness and strictly increasing t_s >= 0.
  w.count = 0;
  w.has_accel = false;
  w.derive_velocities = true;  // the wire carries positions; velocities from them, zero at the ends
  for (std::int32_t i = 0; i + 3 < t.num_params; i += 4) {
    const auto k = static_cast<std::size_t>(i);
    control::TrajectoryPoint p;
    p.time_s = t.params[k];
    p.theta = core::JointVector(t.params[k + 1], t.params[k + 2], t.params[k + 3]);
    // Where the tip would be, by the machine file's arm: the workspace box is a hard rule, so a
    // waypoint outside it is refused rather than run into the limits stage's wall.
    const core::ArmPose pose = core::forward_kinematics(m.arm, p.theta);
    const core::WorkspaceLimits& box = m.limits.workspace;
    const Eigen::Vector2d& tip = pose.bucket_tip_m;
    if (tip.x() < box.x_min_m || tip.x() > box.x_max_m || tip.y() < box.z_min_m || tip.y() > box.z_max_m) {
      return "rejected: a waypoint's bucket tip is outside the workspace";
    }
    if (!w.push(p)) return "rejected: too many waypoints";
  }
  return nullptr;
}

const char* to_dig_request(const lcm::TaskCommand& t, planning::DigRequest& r) noexcept {
  const double* p = t.params.data();
  r = planning::DigRequest{};
  r.point = Eigen::Vector2d(p[0], p[1]);
  r.depth_m = p[2];
  if (t.num_params >= 5) {
    r.has_dump = true;
    r.dump = Eigen::Vector2d(p[3], p[4]);
  }
  if (t.num_params >= 6) {
    if (!(p[5] >= 1.0 && p[5] <= planning::DigSettings::kMaxCycles && p[5] == std::floor(p[5]))) {
      return "rejected: dig cycles must be a whole number 1..10";
    }
    r.cycles = static_cast<int>(p[5]);
  }
  return nullptr;
}

planning::GradeRequest to_grade_request(const lcm::TaskCommand& t) noexcept {
  planning::GradeRequest r;
  r.start = Eigen::Vector2d(t.params[0], t.params[1]);
  r.slope_rad = t.params[2];
  r.length_m = t.params[3];
  return r;
}

control::CalibrationSweep to_sweep(const lcm::TaskCommand& t) noexcept {
  // The gate checked the count, the joint and 0 < |duty| <= 1 (lcm::to_task_command).
  control::CalibrationSweep s;
  s.joint = static_cast<int>(t.params[0]);
  s.duty = t.params[1];
  s.theta_stop_rad = t.params[2];
  if (t.num_params >= 6) {  // the timed profile (task_cmd_t.lcm); the controller validates it
    s.step_duty = t.params[3];
    s.step_s = t.params[4];
    s.steps = std::abs(t.params[5]) <= 1e6 ? static_cast<int>(t.params[5]) : -1;
  }
  return s;
}

control::ModeManagerSettings mode_manager_settings(const core::MachineConfig& m) {
  control::ModeManagerSettings s;
  // Each component maps its own section of the machine file (next to its settings struct).
  s.limits = control::limit_settings_from(m);  // the e-fence's reaction time from the valve timing
  s.velocity = control::velocity_settings_from(m);
  s.trajectory = control::trajectory_settings_from(m);
  s.cartesian = control::cartesian_teleop_settings_from(m);
  s.bucket_lock = control::bucket_lock_settings_from(m);
  s.task = control::task_settings_from(m);
  if (const char* err = control::validate(s)) {
    throw std::invalid_argument(std::string("machine file '") + m.name + "': controller settings: " + err);
  }
  return s;
}

}  // namespace exc::daemon
