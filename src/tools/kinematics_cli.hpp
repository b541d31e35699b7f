// exc-kinematics: where is the bucket for these sensor readings, and the reverse.
//
// The command line lives in a function (not in main) so that tests can run it in-process with
// their own streams; exc_kinematics_main.cpp only forwards argv. Not real-time code: it reads a
// machine file, allocates and prints.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace exc::tools {

/// Exit codes of exc-kinematics (the exc_cli conventions: 0 ok, 1 failure, 2 usage).
inline constexpr int kExitOk = 0;
/// A well-formed request without an answer: the target is out of reach, its solution is outside
/// the joint limits, or (ik) the pose lies outside the workspace box the daemon enforces; the
/// message on `err` says which, with the numbers (ik outside the workspace still prints its report).
inline constexpr int kExitNoSolution = 1;
/// Bad arguments, or an unreadable or invalid machine file (the message names the flag, or the
/// file, line and column).
inline constexpr int kExitUsage = 2;

/// Runs `exc-kinematics ARGS...` (args excludes the program name). Results go to `out`, errors
/// and warnings to `err`. Returns the process exit code.
[[nodiscard]] int run_kinematics_cli(const std::vector<std::string>& args, std::ostream& out,
                                     std::ostream& err);

/// The --help text: every option of both subcommands with its default.
[[nodiscard]] std::string kinematics_usage();

}  // namespace exc::tools
