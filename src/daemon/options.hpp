// excavatord's settings: command line over an optional daemon config file
// (/etc/excavatord/excavatord.yaml when installed) over built-in defaults. Start-up only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "realtime.hpp"

namespace exc::daemon {

/// What a build starts on when no flag or config file says: a build with the simulator (the dev
/// build, -DEXC_WITH_SIM=ON) the embedded simulated excavator and the source tree's ze205e machine
/// file; the cab PC's build (-DEXC_WITH_SIM=OFF) the machine's own bus, socketcan:can0 (as the
/// shipped /etc/excavatord/excavatord.yaml), and only the installed machine file: on the machine a
/// nominal file of another excavator is never a fallback, so a missing one refuses the start.
struct BuildDefaults {
  std::string bus;              ///< "sim" or "socketcan:can0"
  bool source_machine = false;  ///< fall back to the source tree's machine file
};
[[nodiscard]] BuildDefaults build_defaults(bool with_simulator);
/// This build's (EXC_WITH_SIM as configured).
[[nodiscard]] const BuildDefaults& build_defaults();

struct Options {
  std::string config_file;                 ///< daemon config file ("" = none)
  std::string machine_file;                ///< machine file (config/machines/*.yaml)
  std::string bus = build_defaults().bus;  ///< socketcan:IF | cannelloni:H:P[:L] | sim[:PLANT] | replay:FILE
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  std::string key_file;     ///< MAC key; without one every command is refused
  bool lockstep = false;    ///< sim bus only: advance simulated time instead of sleeping
  double duration_s = 0.0;  ///< stop after this long (0 = run until SIGTERM / SIGINT)
  std::uint64_t seed = 1;   ///< sim bus only: plant noise seed
  RealtimePolicy realtime = RealtimePolicy::kTry;
  int priority = 80;               ///< SCHED_FIFO priority of the loop thread
  double status_interval_s = 1.0;  ///< console status line period (0 = none)
  std::string log_dir;             ///< --log: session log directory ("" = none; session_log.hpp)
  double log_max_file_mb = 64;     ///< --log-max-file: rotate each log file at this size [MiB]
  double log_max_total_mb = 1024;  ///< --log-max-total: delete the oldest session files above [MiB]
  bool help = false;
  bool version = false;
};

/// Parses argv (CLI11, with the exc_cli rules: a flag takes no value, so `--lockstep=no` is an
/// error; an empty value such as `--machine=` is an error; numbers are finite, in range, and
/// integral where they must be) and the --config file it names; flags override the file wherever
/// they stand. --help / --version set `help` / `version` and nothing else is read. Throws
/// std::runtime_error with a message that names the flag, or the file, line and column, and the
/// rule broken.
Options parse_options(int argc, const char* const* argv);

/// The text of --help: every flag with its built-in default.
std::string usage();

/// Machine file to use when none is given: the installed one, else (a build with the simulator
/// only) the source tree's; "" when there is none.
std::string default_machine_file(const BuildDefaults& d = build_defaults());

}  // namespace exc::daemon
