#include "exc/control/modes.hpp"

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
      return "control loop overrun: consecutive cycles missed";
    case Fault::kBusOff:
      return "CAN bus-off";
    case Fault::kClockError:
      return "control time went backwards";
    case Fault::kConfigInvalid:
      return "supervisor configuration invalid";
    case Fault::kAutomationBlocked:
      return "stopped automation task still requested: send a new task";
    case Fault::kSticksNotCentred:
      return "centre the sticks: after an enable, motion starts from neutral axes";
    case Fault::kCount:
      break;
  }
  return "unknown fault";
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
