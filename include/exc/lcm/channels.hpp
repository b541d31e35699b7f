// LCM channel names and the default URL of excavatord (docs/OVERVIEW.md "LCM").
#pragma once

namespace exc::lcm {

/// Default LCM URL: multicast on the LCM default group, ttl=0 so nothing leaves the host.
inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

inline constexpr const char* kStateChannel = "EXC_STATE";             ///< exc.arm_state_t, 100 Hz
inline constexpr const char* kTeleopChannel = "EXC_TELEOP";           ///< exc.teleop_cmd_t, 20-50 Hz
inline constexpr const char* kTaskChannel = "EXC_TASK";               ///< exc.task_cmd_t, on demand
inline constexpr const char* kTaskStatusChannel = "EXC_TASK_STATUS";  ///< exc.task_status_t
inline constexpr const char* kReplyChannel = "EXC_REPLY";             ///< exc.command_reply_t, signed answers
inline constexpr const char* kGuidanceChannel = "EXC_GUIDANCE";       ///< exc.guidance_t, with EXC_STATE
inline constexpr const char* kSimTruthChannel = "EXC_SIM_TRUTH";      ///< exc.sim_truth_t, sim only

}  // namespace exc::lcm
