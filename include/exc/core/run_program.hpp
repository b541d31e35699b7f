// Running a helper program (the Python plotting scripts, git) without a shell: posix_spawn with
// an argument vector, so a file name such as "x'$(touch INJECTED)'.png" reaches the program as
// one argument and is never interpreted. Nothing in the tree calls std::system or popen.
//
// Start-up and tools only: allocates, forks, waits; never on a real-time path.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace exc::core {

struct ProgramResult {
  bool started = false;  ///< false: the program could not be run (error says why)
  int exit_code = -1;    ///< its exit status; -1 if it was ended by a signal
  std::string error;     ///< why it did not start, or "killed by signal N"
  [[nodiscard]] bool ok() const noexcept { return started && exit_code == 0; }
};

/// Runs argv[0] (a path, or a name searched on PATH) with arguments argv[1..], standard input
/// from /dev/null, standard output and error inherited; waits for it to end.
[[nodiscard]] ProgramResult run_program(const std::vector<std::string>& argv);

/// As run_program, but the program's standard output is returned in `out` (at most max_bytes;
/// more is read and dropped) and its standard error goes to /dev/null.
[[nodiscard]] ProgramResult run_program_capture(const std::vector<std::string>& argv, std::string& out,
                                                std::size_t max_bytes = 64 * 1024);

/// "prog 'arg 1' arg2": argv for a message (quoted where needed; never run by a shell).
[[nodiscard]] std::string describe_command(const std::vector<std::string>& argv);

}  // namespace exc::core
