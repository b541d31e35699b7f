// What a calibration procedure sees of a machine (the collect procedures of exc-calibrate-arm and
// exc-fit-joints): the daemon's newest state as EXC_STATE carries it, its task status
// (EXC_TASK_STATUS), the simulated truth where there is one (EXC_SIM_TRUTH), and two ways to
// command: a joint-teleop sample (EXC_TELEOP) and a task (EXC_TASK). Time passes only in
// advance(), so one procedure runs unchanged
//   - over LCM against the running excavatord (LcmMachineLink, exc/calib/lcm_link.hpp): advance()
//     waits for the next EXC_STATE, commands are signed as exc-teleop signs them;
//   - in-process against the lock-step daemon (RigLink, exc/rig/lockstep_rig.hpp):
//     advance() runs one control cycle of the daemon's ControlLoop on the simulated plant.
//
// Units and frames as src/lcm/types/*.lcm: S0 (x forward, z up), radians, metres, seconds of the
// daemon's clock (CLOCK_MONOTONIC or simulated). Offline code: allocates and throws freely; never
// part of the 100 Hz loop. Not thread-safe: one procedure drives one link.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "exc/lcm/messages.hpp"

namespace exc::calib {

/// One EXC_STATE message: the daemon's decoded arm state, exc::lcm::ArmStateSnapshot (one struct
/// for every reader of EXC_STATE; exc/lcm/messages.hpp). Its daemon time in seconds:
[[nodiscard]] inline double time_s(const lcm::ArmStateSnapshot& s) noexcept {
  return static_cast<double>(s.time_ns) * 1e-9;
}

/// One EXC_TASK_STATUS message.
struct TaskStatus {
  double time_s = 0.0;
  std::int64_t task_seq = 0;  ///< the task command it is about (0 none)
  int kind = 0;               ///< task_cmd_t::KIND_*
  int state = 0;              ///< task_status_t::STATE_*
  double progress = 0.0;      ///< 0..1
  std::string message;        ///< reason for REJECTED / FAILED / CANCELLED
  bool enabled = false;
  std::string control_client;
};

/// One EXC_SIM_TRUTH message (simulated machines only; benchmarks and --sim-truth).
struct SimTruth {
  double time_s = 0.0;
  std::array<double, 3> theta_rad{};
  Eigen::Vector2d stick_end_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d tip_m = Eigen::Vector2d::Zero();
  double tip_depth_m = 0.0;  ///< how deep the tip is in the soil (0 out of it) [m]
};

class MachineLink {
 public:
  virtual ~MachineLink() = default;

  /// Lets time pass until at least one new EXC_STATE arrived (in-process: one control cycle).
  /// False if none came within the link's timeout (the daemon is gone); received() is then empty.
  virtual bool advance() = 0;
  /// Sends one joint-teleop sample (axes: normalised joint speeds boom, stick, bucket in [-1, 1]).
  /// The daemon stops the arm when samples stop coming (its teleop timeout): send one at least
  /// every 50 ms while moving. False if it could not be sent (nothing heard from the daemon yet,
  /// transport refused).
  virtual bool send_teleop(const std::array<double, 3>& axes, bool deadman) = 0;
  /// Sends a task command (task_cmd_t KIND_*, params as task_cmd_t.lcm documents per kind).
  /// Returns its seq (what TaskStatus::task_seq will name), or 0 if it could not be sent.
  virtual std::int64_t send_task(int kind, std::span<const double> params = {}) = 0;
  /// Where the link goes (for messages): "lcm memq://", "in-process daemon (sim:ze205e)".
  [[nodiscard]] virtual std::string describe() const = 0;

  /// The EXC_STATE messages of the last advance(), oldest first.
  [[nodiscard]] const std::vector<lcm::ArmStateSnapshot>& received() const noexcept { return received_; }
  /// The newest EXC_STATE, if any has arrived.
  [[nodiscard]] const std::optional<lcm::ArmStateSnapshot>& state() const noexcept { return state_; }
  /// The newest EXC_TASK_STATUS, if any has arrived.
  [[nodiscard]] const std::optional<TaskStatus>& task_status() const noexcept { return status_; }
  /// The newest EXC_SIM_TRUTH (nullopt on a real machine).
  [[nodiscard]] const std::optional<SimTruth>& truth() const noexcept { return truth_; }

 protected:
  std::vector<lcm::ArmStateSnapshot> received_;
  std::optional<lcm::ArmStateSnapshot> state_;
  std::optional<TaskStatus> status_;
  std::optional<SimTruth> truth_;
};

/// Task kinds of task_cmd_t.lcm (the wire's numbers).
inline constexpr int kTaskEnable = 1;
inline constexpr int kTaskDisable = 2;
inline constexpr int kTaskCancel = 3;
inline constexpr int kTaskCalibrationSweep = 7;  ///< params: joint, duty, theta_stop_rad
/// task_status_t::STATE_*.
inline constexpr int kStateIdle = 0, kStateAccepted = 1, kStateRunning = 2, kStateSucceeded = 3,
                     kStateCancelled = 4, kStateFailed = 5, kStateRejected = 6;
/// arm_state_t::MODE_*.
inline constexpr int kModeNeutral = 0, kModeJointTeleop = 1, kModeCalibration = 6, kModeFault = 7;

/// Sends neutral (deadman released) and a disable: the stop every procedure ends with, on success,
/// fault, operator abort or Ctrl-C. Runs a few cycles so the daemon has taken it. Never throws.
void stop_machine(MachineLink& link) noexcept;

}  // namespace exc::calib
