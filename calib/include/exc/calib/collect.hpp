// The collect procedures of both calibrations, through a MachineLink (exc/calib/machine_link.hpp):
// the same code against the running excavatord over LCM (exc-calibrate-arm collect,
// exc-fit-joints collect) and against the bench's in-process lock-step daemon (exc-bench
// commission). calib/README.md "collect" describes them step by step.
//
// Safety: the procedures only ever ask the daemon (joint teleop inside its soft and speed limits,
// calibration-sweep tasks it runs under every safety rule). They stop at once on any fault the
// daemon reports (a latched fault, a lost enable, the operator's cab lever, a failed or cancelled
// task), on an operator abort, on a stop request (Ctrl-C) and on a silent daemon: neutral, a
// cancel and a disable are sent (stop_machine), the data taken so far is kept in the result, and
// the reason says what happened. Offline code: allocates, throws only for programming errors.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/joint_data.hpp"
#include "exc/calib/machine_link.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::calib {

/// The operator at the cab PC: messages out, typed lines in. Tests script it.
class Operator {
 public:
  virtual ~Operator() = default;
  virtual void say(const std::string& text) = 0;
  /// Shows prompt and returns the next line typed (without the newline), nullopt at end of input.
  virtual std::optional<std::string> ask(const std::string& prompt) = 0;
};

/// An operator on a terminal (or a pipe): prompts to `out`, lines from `in`.
class StreamOperator final : public Operator {
 public:
  StreamOperator(std::istream& in, std::ostream& out) : in_(in), out_(out) {}
  void say(const std::string& text) override;
  std::optional<std::string> ask(const std::string& prompt) override;

 private:
  std::istream& in_;
  std::ostream& out_;
};

/// Parses a typed displacement "DX DZ" (or "DX,DZ") in metres: two finite numbers, each within
/// +/- 50 m, nothing else. On failure returns nullopt and sets error to
/// "<where>:COL: <rule>, got '<text>'" (COL 1-based, where the problem starts).
[[nodiscard]] std::optional<Eigen::Vector2d> parse_displacement(const std::string& text,
                                                                const std::string& where, std::string& error);

/// Sends enable, then centred sticks with the deadman held, until the daemon reports joint teleop
/// engaged. False (reason set: the daemon's refusal, a fault, no answer within timeout_s) if not.
bool engage_joint_teleop(MachineLink& link, std::string& reason, double timeout_s = 5.0);

/// Why the procedure must stop now, or "" to go on: a latched fault, a lost enable, the cab
/// lever, a stop request. Call once engaged.
[[nodiscard]] std::string stop_reason(const MachineLink& link, const std::atomic<bool>* stop_requested);

// ---- exc-calibrate-arm collect ------------------------------------------------------------

struct ArmCollectOptions {
  /// The tool brings the arm to each pose itself (joint teleop, a position loop on EXC_STATE
  /// theta): the simulated machine. Otherwise the operator does and confirms with Enter.
  bool drive = false;
  /// The displacement is the stick end / tip of EXC_SIM_TRUTH (averaged over the same window as
  /// phi) plus N(0, noise_m) per component; otherwise the operator types it.
  bool sim_truth = false;
  double noise_m = 0.002;         ///< measurement noise of --sim-truth [m]
  std::uint64_t seed = 1;         ///< of that noise
  double tolerance_rad = 0.02;    ///< drive: the pose is reached when every joint is this close [rad]
  double drive_gain_per_s = 1.5;  ///< drive: joint speed demand = gain * error, capped at max_axis
  double max_axis = 0.6;          ///< drive: largest normalised speed demand
  double move_timeout_s = 60.0;   ///< drive: give up on a pose after this long
  double still_rad_s = 0.01;      ///< still: every |omega| below this ...
  double still_s = 0.5;           ///< ... for this long
  double still_timeout_s = 20.0;  ///< not still after this long: stop
  double average_s = 1.0;         ///< phi (and the truth) averaged over this window
  int attempts = 3;               ///< typed displacement: refused entries before the procedure stops
};

struct ArmCollectResult {
  ArmData data;           ///< every pose and pair taken (a CSV solve reads, when complete)
  bool complete = false;  ///< all poses of the plan taken
  std::string reason;     ///< why it stopped early ("" when complete)
  int poses_planned = 0;
  double seconds = 0.0;                                  ///< daemon time the procedure took [s]
  std::vector<std::array<double, 3>> reached_theta_rad;  ///< theta at each averaged pose
};

/// Works through the plan's poses (calib/README.md "collect"): engage, for each pose bring the arm
/// there (drive, or the operator), wait for stillness, average phi over average_s, take the
/// displacement of the plan's point against the first pose of that point (sim truth + noise, or
/// typed), and call on_pose with the data so far (the CLI rewrites its partial file there).
/// Ends with stop_machine in every case. Never throws for machine trouble or operator input: the
/// result says why it stopped.
[[nodiscard]] ArmCollectResult collect_arm(MachineLink& link, const core::MachineConfig& machine,
                                           const Plan& plan, const ArmCollectOptions& options, Operator& op,
                                           const std::atomic<bool>* stop_requested = nullptr,
                                           const std::function<void(const ArmData&)>& on_pose = {});

/// Reads a plan CSV (`format,exc-arm-plan,1`, what `plan` writes). Throws DataError.
[[nodiscard]] Plan load_plan(const std::filesystem::path& file);

}  // namespace exc::calib
