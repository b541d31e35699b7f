// exc-teleop's text inputs, kept free of terminals and devices so they can be tested: the script
// player, the parser of the one-shot `task ...` command line and the trajectory CSV file. The
// terminal and joystick live in input_devices.hpp, their maps in teleop_map.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "exc/lcm/messages.hpp"
#include "exc/task_cmd_t.hpp"

namespace exc::teleop {

/// What one teleop message says, before seq / client id / MAC are added.
struct TeleopSample {
  exc::lcm::TeleopMode mode = exc::lcm::TeleopMode::kJoint;
  std::array<double, 3> axes{};  ///< each in [-1, 1]
  bool bucket_lock = false;
  bool deadman = false;
};

// ---- script -----------------------------------------------------------------------------------

/// One script line: from t_s on (seconds after start), send sample.
struct ScriptStep {
  double t_s = 0;
  TeleopSample sample;
};

/// Parses lines `t_s mode a1 a2 a3 lock deadman` (mode: joint|cartesian|j|c; lock, deadman: 0|1;
/// axes in [-1, 1]; t_s >= 0 and non-decreasing; '#' starts a comment; blank lines ignored).
/// On error returns false with error = "FILE:LINE: what is wrong".
bool parse_script(std::istream& in, const std::string& filename, std::vector<ScriptStep>& steps,
                  std::string& error);

/// The sample in force t_s seconds after start: the last step with step.t_s <= t_s; before the
/// first step a neutral sample (deadman released). nullopt once t_s is past the last step.
std::optional<TeleopSample> sample_at(const std::vector<ScriptStep>& steps, double t_s);

// ---- one-shot task commands --------------------------------------------------------------------

/// Parses `enable | disable | cancel | pause | resume | dig X Z DEPTH | grade X Z SLOPE_RAD LENGTH |
/// trajectory T TH1 TH2 TH3 [T TH1 TH2 TH3 ...]` into msg.kind / num_params / params.
/// Values are checked with the daemon's own rules (exc::lcm::to_task_command).
bool parse_task(const std::vector<std::string>& args, exc::task_cmd_t& msg, std::string& error);

// ---- trajectory file ----------------------------------------------------------------------------

/// Parses a trajectory CSV into a KIND_TRAJECTORY task command (docs/TELEOP.md):
///   # comment lines and blank lines are ignored
///   t_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad      (optional header, exactly this)
///   0.0,0.52,1.83,0.44                                        one waypoint per line
/// t_s from the start of the task, strictly increasing, >= 0; angles in radians (Eq. (1)'s
/// joint angles); 1..24 waypoints. Fields separated by ',' (spaces around them allowed).
/// On error false with error = "FILE:LINE: what is wrong" (FILE: for whole-file rules).
bool parse_trajectory_csv(std::istream& in, const std::string& filename, exc::task_cmd_t& msg,
                          std::string& error);

// ---- files ------------------------------------------------------------------------------------

/// Bounds of the files below: a script holds one line per change of the sticks (a day of them
/// fits), a trajectory at most kMaxWaypoints lines besides comments; no line needs 4 KiB.
inline constexpr std::uint64_t kMaxScriptBytes = std::uint64_t{16} << 20;
inline constexpr std::uint64_t kMaxTrajectoryBytes = std::uint64_t{1} << 20;
inline constexpr std::size_t kMaxInputLineBytes = 4096;

/// Reads `path` as every outside input is read (exc/core/file_input.hpp: a FIFO, device,
/// socket or directory refused at once without blocking, at most kMaxScriptBytes and
/// kMaxInputLineBytes a line, one leading UTF-8 byte-order mark skipped), then parse_script.
bool load_script_file(const std::string& path, std::vector<ScriptStep>& steps, std::string& error);
/// The same for a trajectory CSV (kMaxTrajectoryBytes), then parse_trajectory_csv.
bool load_trajectory_file(const std::string& path, exc::task_cmd_t& msg, std::string& error);

}  // namespace exc::teleop
