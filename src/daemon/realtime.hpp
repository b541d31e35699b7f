// The daemon's real-time set-up is the shared one of exc/core/realtime.hpp (exc-sim uses it too);
// these names keep the daemon's code as it was.
#pragma once

#include "exc/core/realtime.hpp"

namespace exc::daemon {

using core::configure_realtime;
using core::demote_to_normal_scheduling;
using core::parse_realtime_policy;
using core::RealtimePolicy;
using core::RealtimeResult;

}  // namespace exc::daemon
