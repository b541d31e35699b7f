// What every collect procedure does with a MachineLink: engage, drive, watch for a reason to
// stop, stop.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>
#include <string_view>

#include "exc/calib/collect.hpp"
#include "exc/calib/machine_link.hpp"

namespace exc::calib {
namespace {

constexpr int kFaultTeleopTimeout = 15;  // exc::control::Fault::kTeleopTimeout
constexpr int kFaultDeadmanRearm = 17;   // exc::control::Fault::kDeadmanRearm
constexpr double kMinAxis = 0.05;        // past the daemon's axis dead band (0.02)
constexpr double kBoostPerS = 0.15;      // growth of the extra demand of a stuck joint [1/s]
constexpr double kStuckRadS = 0.02;      // a joint slower than this is not moving [rad/s]

}  // namespace

std::string format_theta_deg(const std::array<double, 3>& theta) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  std::ostringstream o;
  o << std::fixed << std::setprecision(1) << "boom " << theta[0] / kDeg << " deg, stick " << theta[1] / kDeg
    << " deg, bucket " << theta[2] / kDeg << " deg";
  return o.str();
}

std::string drive_step(MachineLink& link, const std::array<double, 3>& axes, const std::atomic<bool>* stop) {
  const lcm::ArmStateSnapshot* s = link.state() ? &*link.state() : nullptr;
  // After a gap in our samples (the operator typing) the daemon wants the deadman re-pressed.
  const bool rearm =
      s != nullptr && (s->fault_code == kFaultTeleopTimeout || s->fault_code == kFaultDeadmanRearm);
  // After any stop the daemon starts motion only from centred sticks (docs/SAFETY.md): one
  // centred sample with the deadman held, then the demand again.
  constexpr int kFaultSticksNotCentred = 26;  // exc::control::Fault::kSticksNotCentred
  const bool centre = s != nullptr && s->fault_code == kFaultSticksNotCentred;
  (void)link.send_teleop(rearm || centre ? std::array<double, 3>{0, 0, 0} : axes, !rearm);
  if (!link.advance()) return "the daemon went silent (" + link.describe() + ")";
  return stop_reason(link, stop);
}

std::string drive_to(MachineLink& link, const core::MachineConfig& m, const std::array<double, 3>& target,
                     const DriveOptions& o, const std::atomic<bool>* stop) {
  if (!link.state()) return "no EXC_STATE from the daemon";
  const double t0 = time_s(*link.state());
  const Eigen::Vector3d vmax = m.limits.max_speed_rad_s;
  std::array<double, 3> boost{}, last_err{};
  std::array<double, 3> last_moved{t0, t0, t0};  // when each joint last moved [s]
  double t_prev = t0;
  for (;;) {
    const lcm::ArmStateSnapshot& s = *link.state();
    const double dt = std::max(0.0, time_s(s) - t_prev);
    t_prev = time_s(s);
    std::array<double, 3> axes{};
    bool there = true;
    for (std::size_t j = 0; j < 3; ++j) {
      const double err = target[j] - s.theta[j];
      if (err * last_err[j] < 0.0) boost[j] = 0.0;
      last_err[j] = err;
      if (std::abs(s.omega[j]) >= kStuckRadS) last_moved[j] = time_s(s);
      // A pose need not be exact (phi is measured wherever the arm stops): a joint that keeps
      // hunting around its target is accepted within a tolerance that widens, to 3x in 20 s.
      const double widen = std::min(3.0, 1.0 + (time_s(s) - t0) / 10.0);
      if (std::abs(err) <= o.tolerance_rad[j] * widen) {
        boost[j] = 0.0;
        continue;
      }
      there = false;
      if (std::abs(s.omega[j]) < kStuckRadS) boost[j] = std::min(boost[j] + kBoostPerS * dt, o.max_axis);
      const double a = o.gain_per_s * std::abs(err) / vmax[static_cast<Eigen::Index>(j)] + boost[j];
      axes[j] = std::copysign(std::clamp(a, kMinAxis, o.max_axis), err);
    }
    if (there) return {};
    if (time_s(s) - t0 > o.timeout_s) {
      // Measured, not guessed: the joint furthest from its target (in tolerances), how far short it
      // stopped, whether it still moved, and what the daemon said.
      static constexpr const char* kName[3] = {"boom", "stick", "bucket"};
      std::size_t worst = 0;
      for (std::size_t j = 1; j < 3; ++j)
        if (std::abs(target[j] - s.theta[j]) / o.tolerance_rad[j] >
            std::abs(target[worst] - s.theta[worst]) / o.tolerance_rad[worst])
          worst = j;
      const double short_deg = std::abs(target[worst] - s.theta[worst]) * 180.0 / std::numbers::pi;
      const double still_s = time_s(s) - last_moved[worst];
      std::ostringstream msg;
      msg << std::fixed << std::setprecision(1) << "not reached within " << static_cast<int>(o.timeout_s)
          << " s: the " << kName[worst] << " stopped " << short_deg << " deg short of its target";
      if (still_s > 2.0) msg << " (not moving for the last " << still_s << " s while driven: blocked)";
      msg << "; at " << format_theta_deg(s.theta) << ", target " << format_theta_deg(target)
          << "; daemon mode " << static_cast<int>(s.mode) << ", "
          << (s.fault_code != 0 ? s.fault_text_view() : std::string_view("no inhibit"));
      return msg.str();
    }
    if (std::string why = drive_step(link, axes, stop); !why.empty()) return why;
  }
}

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
  const double t_heard = time_s(*link.state());
  auto sensors_ok = [&] {
    for (int h : link.state()->sensor_health)
      if (h != 0) return false;
    return true;
  };
  while (!sensors_ok() || time_s(*link.state()) - t_heard < 0.3) {
    if (!link.advance()) break;
    if (time_s(*link.state()) - t_heard > timeout_s) {
      reason = "the inclinometers did not all report within " + std::to_string(timeout_s) + " s";
      return false;
    }
  }
  const double t0 = time_s(*link.state());
  std::int64_t seq = link.send_task(kTaskEnable);
  if (seq == 0) {
    reason = "could not send the enable task";
    return false;
  }
  // Sent again, once a second, while the daemon stays disengaged without refusing it: an enable
  // that met a fault latching in its own cycle (a loop overrun just after a pause) is not acted
  // on, and nothing else would ever repeat it. Only while disengaged: a repeated enable of an
  // engaged daemon is an interruption (it re-arms the sticks-centred rule).
  double last_enable_s = t0;
  while (time_s(*link.state()) - t0 < timeout_s) {
    if (!link.state()->enabled && time_s(*link.state()) - last_enable_s >= 1.0) {
      const std::int64_t again = link.send_task(kTaskEnable);
      if (again != 0) seq = again;
      last_enable_s = time_s(*link.state());
    }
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
    const lcm::ArmStateSnapshot& s = *link.state();
    if (s.enabled && s.mode == kModeJointTeleop) return true;
  }
  const lcm::ArmStateSnapshot& s = *link.state();
  reason = "the daemon did not engage joint teleop within " + std::to_string(timeout_s) + " s (mode " +
           std::to_string(s.mode) + ", " +
           (s.fault_text_view().empty() ? std::string("no reason given") : std::string(s.fault_text_view())) +
           ")";
  return false;
}

std::string stop_reason(const MachineLink& link, const std::atomic<bool>* stop_requested) {
  if (stop_requested != nullptr && stop_requested->load()) return "stop requested (Ctrl-C)";
  if (!link.state()) return "no EXC_STATE from the daemon";
  const lcm::ArmStateSnapshot& s = *link.state();
  if (s.mode == kModeFault) return "daemon fault: " + std::string(s.fault_text_view());
  if (!s.enabled) return "the daemon disengaged: " + std::string(s.fault_text_view());
  if ((s.plc_flags & 0x01) != 0) return "the operator moved a cab lever";
  return {};
}

bool transient_fault(const MachineLink& link, const std::atomic<bool>* stop, bool engaged) {
  if (stop != nullptr && stop->load()) return false;
  if (!link.state()) return false;
  const lcm::ArmStateSnapshot& s = *link.state();
  if ((s.plc_flags & 0x01) != 0) return false;  // the cab lever: the operator takes over
  const bool sensors_ok =
      std::all_of(s.sensor_health.begin(), s.sensor_health.end(), [](int h) { return h == 0; });
  return !sensors_ok || s.mode == kModeFault || (engaged && !s.enabled);
}

std::string pause_for_fault(MachineLink& link, const std::string& why, double wait_s, double clear_s,
                            bool reengage, const std::atomic<bool>* stop,
                            const std::function<void(const std::string&)>& say) {
  auto tell = [&](const std::string& l) {
    if (say) say(l);
  };
  tell("paused: " + why + "; machine sent neutral; waiting up to " +
       std::to_string(static_cast<int>(wait_s)) + " s for the fault to clear");
  stop_machine(link);
  if (!link.state()) return why;
  const double t0 = time_s(*link.state());
  double healthy_since = std::numeric_limits<double>::quiet_NaN();
  for (;;) {
    if (!link.advance()) return why + "; then the daemon went silent (" + link.describe() + ")";
    if (stop != nullptr && stop->load()) return "stop requested (Ctrl-C)";
    const lcm::ArmStateSnapshot& s = *link.state();
    const bool ok =
        std::all_of(s.sensor_health.begin(), s.sensor_health.end(), [](int h) { return h == 0; }) &&
        (s.plc_flags & 0x01) == 0;
    if (ok) {
      if (!std::isfinite(healthy_since)) healthy_since = time_s(s);
      if (time_s(s) - healthy_since >= clear_s) break;
    } else {
      healthy_since = std::numeric_limits<double>::quiet_NaN();
    }
    if (time_s(s) - t0 > wait_s)
      return why + "; the fault did not clear within " + std::to_string(static_cast<int>(wait_s)) + " s (" +
             (s.fault_text_view().empty() ? std::string("no reason given")
                                          : std::string(s.fault_text_view())) +
             ")";
  }
  tell("the fault cleared after " + std::to_string(static_cast<int>(time_s(*link.state()) - t0 + 0.5)) +
       " s" + (reengage ? "; enabling again" : ""));
  if (reengage) {
    std::string engage_why;
    if (!engage_joint_teleop(link, engage_why)) return why + "; re-enabling after it failed: " + engage_why;
  }
  return {};
}

}  // namespace exc::calib

namespace exc::calib {

std::string retry_through_faults(MachineLink& link, const core::MachineConfig& machine, const FaultRetry& f,
                                 const std::atomic<bool>* stop,
                                 const std::function<void(const std::string&)>& say, int& pauses,
                                 const std::function<std::string()>& step) {
  for (int faults = 0;; ++faults) {
    const std::array<double, 3> from = link.state()->theta;
    std::string w = step();
    if (w.empty()) return w;
    if (!transient_fault(link, stop, true)) return w;
    if (faults >= f.retries) return w + " (fault " + std::to_string(faults + 1) + " on this run: giving up)";
    if (std::string c = pause_for_fault(link, w, f.wait_s, f.clear_s, true, stop, say); !c.empty()) return c;
    ++pauses;
    if (std::string d = drive_to(link, machine, from, f.drive, stop); !d.empty())
      return "after a pause: " + d;
  }
}

std::string watch_task_run(MachineLink& link, const TaskRunWatch& w, const std::atomic<bool>* stop,
                           const std::function<void()>& record,
                           const std::function<void(const std::string&)>& say,
                           const std::function<void(const TaskStatus&)>& on_end) {
  auto tell = [&](const std::string& line) {
    if (say) say(line);
  };
  double t_run = std::numeric_limits<double>::quiet_NaN();  // when the daemon first said running
  const double t_sent = time_s(*link.state());
  std::int64_t cancel_seq = -1;  // the daemon reports a cancelled run under the cancel's seq
  for (;;) {
    if (std::string stop_why = drive_step(link, {0, 0, 0}, stop); !stop_why.empty()) {
      record();
      return stop_why + " (during " + w.name + ")";
    }
    record();
    const double now = time_s(*link.state());
    if (now - t_sent > w.timeout_s)
      return w.name + " did not end within " + std::to_string(static_cast<int>(now - t_sent)) + " s";
    const auto& ts = link.task_status();
    if (!ts || (ts->task_seq != w.seq && ts->task_seq != cancel_seq)) {
      if (!std::isfinite(t_run) && now - t_sent > 2.0) return "the daemon did not answer " + w.name;
      continue;
    }
    if (ts->state == kStateRunning && !std::isfinite(t_run)) {
      t_run = now;
      tell(w.label + ": running");
    }
    if (ts->state == kStateRunning && cancel_seq < 0 && now - t_run >= w.cancel_after_s) {
      cancel_seq = link.send_task(kTaskCancel);
      if (cancel_seq == 0) return "could not send the cancel of " + w.name;
    }
    if (ts->state == kStateSucceeded || ts->state == kStateCancelled || ts->state == kStateFailed ||
        ts->state == kStateRejected) {
      tell(w.label + ": " + ts->message);
      if (on_end) on_end(*ts);
      break;
    }
  }
  const double t_end = time_s(*link.state());
  while (time_s(*link.state()) - t_end < w.after_s) {
    if (std::string stop_why = drive_step(link, {0, 0, 0}, stop); !stop_why.empty()) return stop_why;
    record();
  }
  return {};
}

}  // namespace exc::calib
