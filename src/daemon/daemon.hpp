// excavatord as a function: builds the bus, the LCM threads and the loop from Options, runs the
// loop until the duration ends or SIGINT / SIGTERM, and returns the exit code. The main() of
// excavatord is a thin wrapper; tests call run_daemon() directly.
#pragma once

#include <atomic>
#include <iosfwd>

#include "options.hpp"

namespace exc::daemon {

/// Set by the signal handlers (or a test) to stop the loop at the end of its cycle.
extern std::atomic<bool> g_stop_requested;

/// Runs excavatord. Start-up errors (bad machine file, bad bus URL, missing key file, refused
/// real-time with --realtime=enforce) are printed to `err` naming what and where; exit code 2.
/// A clean stop returns 0; the valves are sent neutral before returning in every case.
int run_daemon(const Options& options, std::ostream& out, std::ostream& err);

}  // namespace exc::daemon
