#include "exc/control/modes.hpp"

#include <cmath>
#include <cstdio>

namespace exc::control {

const char* to_string(Mode m) noexcept {
  switch (m) {
    case Mode::kNeutral:
      return "neutral";
    case Mode::kJointTeleop:
      return "joint teleop";
    case Mode::kCartesianTeleop:
      return "cartesian teleop";
    case Mode::kTrajectory:
      return "trajectory";
    case Mode::kDig:
      return "dig";
    case Mode::kGrade:
      return "grade";
    case Mode::kCalibrationSweep:
      return "calibration sweep";
    case Mode::kCount:
      break;
  }
  return "unknown mode";
}

const char* to_string(Fault f) noexcept {
  switch (f) {
    case Fault::kNone:
      return "no fault";
    case Fault::kSensorMissing:
      return "inclinometer never seen since start-up";
    case Fault::kSensorStale:
      return "inclinometer stale: no valid frame for too many periods";
    case Fault::kSensorFrozen:
      return "inclinometer frozen: identical readings while the arm is commanded";
    case Fault::kSensorJump:
      return "inclinometer jump: implausible step between two frames";
    case Fault::kSensorError:
      return "inclinometer reports error or not available";
    case Fault::kAngleImplausible:
      return "joint angle implausible: far outside the joint limits";
    case Fault::kRateImplausible:
      return "joint rate implausible: faster than the machine can move";
    case Fault::kEstimatorInvalid:
      return "state estimate invalid or not of this cycle";
    case Fault::kPlcStatusStale:
      return "PLC status stale: no valid status frame within the timeout";
    case Fault::kPlcWatchdog:
      return "PLC command watchdog tripped";
    case Fault::kPlcEStop:
      return "e-stop: PLC in e-stop state or e-stop input active";
    case Fault::kPlcNotEnabled:
      return "PLC not enabled although enable is requested";
    case Fault::kPlcKeyOff:
      return "machine key is off";
    case Fault::kOperatorOverride:
      return "operator in the cab moved a lever: automation yields";
    case Fault::kTeleopTimeout:
      return "teleop command older than the timeout";
    case Fault::kDeadmanReleased:
      return "teleop deadman released";
    case Fault::kDeadmanRearm:
      return "teleop link was lost: release and press the deadman again";
    case Fault::kNoCommand:
      return "no teleop command or task requests motion";
    case Fault::kNotEnabled:
      return "not enabled: an explicit enable request is needed";
    case Fault::kInvalidRequest:
      return "command requested a mode it may not select";
    case Fault::kOverrun:
      return "control loop overrun: command later than the PLC deadline";
    case Fault::kBusOff:
      return "CAN bus-off";
    case Fault::kClockError:
      return "control time went backwards";
    case Fault::kConfigInvalid:
      return "supervisor configuration invalid";
    case Fault::kAutomationBlocked:
      return "stopped automation task still requested: send a new task";
    case Fault::kSticksNotCentred:
      return "centre the sticks: after an enable or a stop, motion starts from neutral";
    case Fault::kCount:
      break;
  }
  return "unknown fault";
}

namespace {

// A duration for a fault text: ms below a second, then seconds.
void format_duration(double s, char* buf, std::size_t size) noexcept {
  if (s < 0.9995) {
    std::snprintf(buf, size, "%.0f ms", s * 1e3);
  } else if (s < 999.5) {
    std::snprintf(buf, size, "%.1f s", s);
  } else {
    std::snprintf(buf, size, "%.0f s", s);
  }
}

}  // namespace

const char* describe_fault(Fault f, int joint, double value, double limit, char* buf,
                           std::size_t size) noexcept {
  if (buf == nullptr || size == 0) return to_string(f);
  const char* who = joint_name(joint);
  const bool has_value = std::isfinite(value);
  const bool has_limit = std::isfinite(limit);
  char age[24];
  char lim[24];
  format_duration(value, age, sizeof age);
  format_duration(limit, lim, sizeof lim);
  const bool sensor = joint >= 0 && joint <= 3;
  const bool link = joint >= 0 && joint <= 2;
  switch (f) {
    case Fault::kOverrun:
      if (!has_value || !has_limit) break;
      std::snprintf(buf, size, "loop overrun: no command for %s (PLC deadline %s)", age, lim);
      return buf;
    case Fault::kSensorMissing:
      if (!sensor) break;
      std::snprintf(buf, size, "%s inclinometer missing: never heard since start-up", who);
      return buf;
    case Fault::kSensorStale:
      if (!sensor) break;
      if (has_value && has_limit) {
        std::snprintf(buf, size, "%s inclinometer stale: last sample %s ago (limit %s)", who, age, lim);
      } else if (has_limit) {
        std::snprintf(buf, size, "%s inclinometer stale: no sample within %s", who, lim);
      } else {
        std::snprintf(buf, size, "%s inclinometer stale", who);
      }
      return buf;
    case Fault::kSensorFrozen:
      if (!sensor) break;
      if (has_value && has_limit) {
        std::snprintf(buf, size, "%s inclinometer frozen: %.2f rad unchanged for %.2g s", who, value, limit);
      } else {
        std::snprintf(buf, size, "%s inclinometer frozen while the arm is commanded", who);
      }
      return buf;
    case Fault::kSensorJump:
      if (!sensor) break;
      if (has_value && has_limit) {
        std::snprintf(buf, size, "%s inclinometer jump to %.2f rad (limit %.2g rad per frame)", who, value,
                      limit);
      } else {
        std::snprintf(buf, size, "%s inclinometer jump: implausible step", who);
      }
      return buf;
    case Fault::kSensorError:
      if (!sensor) break;
      if (has_value) {
        std::snprintf(buf, size, "%s inclinometer error: last valid sample %s ago", who, age);
      } else {
        std::snprintf(buf, size, "%s inclinometer error: no valid sample yet", who);
      }
      return buf;
    case Fault::kAngleImplausible:
      if (!link || !has_limit) break;
      std::snprintf(buf, size, "%s angle %.3f rad implausible: beyond %.3f rad", who, value, limit);
      return buf;
    case Fault::kRateImplausible:
      if (!link || !has_limit) break;
      std::snprintf(buf, size, "%s rate %.2f rad/s implausible: above %.2f rad/s", who, value, limit);
      return buf;
    default:
      break;
  }
  std::snprintf(buf, size, "%s", to_string(f));
  return buf;
}

const char* joint_name(int joint) noexcept {
  switch (joint) {
    case 0:
      return "boom";
    case 1:
      return "stick";
    case 2:
      return "bucket";
    case 3:
      return "cab";
    default:
      return "none";
  }
}

}  // namespace exc::control
