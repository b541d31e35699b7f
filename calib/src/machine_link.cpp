// What every collect procedure does with a MachineLink: engage, watch for a reason to stop, stop.
#include <chrono>

#include "exc/calib/collect.hpp"
#include "exc/calib/machine_link.hpp"

namespace exc::calib {

void stop_machine(MachineLink& link) noexcept {
  try {
    // Neutral with the deadman released, a cancel of any running task and a disable: each alone
    // stops the arm; all three so that whichever arrives first does.
    (void)link.send_teleop({0, 0, 0}, false);
    (void)link.send_task(kTaskCancel);
    (void)link.send_task(kTaskDisable);
    for (int i = 0; i < 5; ++i) {
      if (!link.advance()) break;
      (void)link.send_teleop({0, 0, 0}, false);
    }
  } catch (...) {  // a stop must not throw: it runs on every way out
  }
}

bool engage_joint_teleop(MachineLink& link, std::string& reason, double timeout_s) {
  // The daemon must have been heard before anything is signed for its session.
  for (int i = 0; i < 300 && !link.state(); ++i) {
    if (!link.advance() && !link.state()) break;
  }
  if (!link.state()) {
    reason = "no EXC_STATE from the daemon (" + link.describe() + ")";
    return false;
  }
  // Sensors first: an enable is refused while an inclinometer has not reported.
  const double t_heard = link.state()->time_s;
  auto sensors_ok = [&] {
    for (int h : link.state()->sensor_health)
      if (h != 0) return false;
    return true;
  };
  while (!sensors_ok() || link.state()->time_s - t_heard < 0.3) {
    if (!link.advance()) break;
    if (link.state()->time_s - t_heard > timeout_s) {
      reason = "the inclinometers did not all report within " + std::to_string(timeout_s) + " s";
      return false;
    }
  }
  const double t0 = link.state()->time_s;
  const std::int64_t seq = link.send_task(kTaskEnable);
  if (seq == 0) {
    reason = "could not send the enable task";
    return false;
  }
  while (link.state()->time_s - t0 < timeout_s) {
    // An enable starts from centred sticks with the deadman held (the daemon's rule).
    (void)link.send_teleop({0, 0, 0}, true);
    if (!link.advance()) {
      reason = "the daemon went silent while enabling (" + link.describe() + ")";
      return false;
    }
    const auto& ts = link.task_status();
    if (ts && ts->task_seq == seq && ts->state == kStateRejected) {
      reason = "enable refused by the daemon: " + ts->message;
      return false;
    }
    const MachineState& s = *link.state();
    if (s.enabled && s.mode == kModeJointTeleop) return true;
  }
  const MachineState& s = *link.state();
  reason = "the daemon did not engage joint teleop within " + std::to_string(timeout_s) + " s (mode " +
           std::to_string(s.mode) + ", " + (s.fault_text.empty() ? "no reason given" : s.fault_text) + ")";
  return false;
}

std::string stop_reason(const MachineLink& link, const std::atomic<bool>* stop_requested) {
  if (stop_requested != nullptr && stop_requested->load()) return "stop requested (Ctrl-C)";
  if (!link.state()) return "no EXC_STATE from the daemon";
  const MachineState& s = *link.state();
  if (s.mode == kModeFault) return "daemon fault: " + s.fault_text;
  if (!s.enabled) return "the daemon disengaged: " + s.fault_text;
  if ((s.plc_flags & 0x01) != 0) return "the operator moved a cab lever";
  return {};
}

}  // namespace exc::calib
