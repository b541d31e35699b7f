#include "loop_mapping.hpp"

#include <stdexcept>
#include <string>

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

std::int8_t task_state_for(control::ControllerStatus s) noexcept {
  switch (s) {
    case control::ControllerStatus::kFinished:
      return exc::task_status_t::STATE_SUCCEEDED;
    case control::ControllerStatus::kToleranceViolated:
    case control::ControllerStatus::kRefused:
      return exc::task_status_t::STATE_FAILED;
    case control::ControllerStatus::kOk:
    case control::ControllerStatus::kIdle:
      break;
  }
  return exc::task_status_t::STATE_RUNNING;
}

control::ModeManagerSettings mode_manager_settings(const core::MachineConfig& m) {
  control::ModeManagerSettings s;
  s.limits = control::limit_settings_from(m);  // the e-fence's reaction time from the valve timing
  // Eq. (11) feeds back the normalised error (omega_d - omega) / |omega_m(theta)|: the machine
  // file's velocity gains are in those units (gains.velocity.*: duty per unit normalised velocity).
  for (std::size_t j = 0; j < 3; ++j) {
    s.velocity.joint[j].pid = m.gains.velocity[j];
    // The FF-PID's spool-lag compensation models the spool the velocity estimate models; not on
    // the boom, whose 1.6 Hz ringing the sharper start and brake excite (exc-bench velocity on four
    // commissioned plants: boom steps 0.036-0.057 rad/s without, 0.050-0.076 with).
    // Machine-file keys since session 6 (gains.velocity_lead / velocity_edge / velocity_pid).
    const core::GainsConfig::VelocityLead& lead = m.gains.velocity_lead[j];
    s.velocity.joint[j].lead.lag_s =
        !lead.enabled ? 0.0 : (lead.lag_s > 0.0 ? lead.lag_s : m.velocity_estimate.valve[j].lag_s);
    s.velocity.joint[j].lead.target_s = lead.target_s;
    s.velocity.joint[j].lead.release = lead.release;
    const core::GainsConfig::VelocityEdge& edge = m.gains.velocity_edge[j];
    s.velocity.joint[j].edge = {edge.gain_per_s, edge.band, edge.max_fraction, edge.settle_s,
                                edge.hysteresis};
    s.velocity.joint[j].pid_only = m.gains.velocity_pid[j];
  }
  s.trajectory.position = m.gains.trajectory;
  s.trajectory.joints = m.limits.joints;
  s.trajectory.max_speed_rad_s = m.limits.max_speed_rad_s;
  s.cartesian.joints = m.limits.joints;
  s.bucket_lock.pid = m.gains.bucket_lock;
  if (const char* err = control::validate(s)) {
    throw std::invalid_argument(std::string("machine file '") + m.name + "': controller settings: " + err);
  }
  return s;
}

}  // namespace exc::daemon
