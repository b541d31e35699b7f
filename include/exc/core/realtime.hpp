// Real-time set-up of a process's time-critical thread: mlockall and SCHED_FIFO, after
// libfranka's RealtimeConfig and ros2_control's realtime_tools. excavatord's loop thread and
// exc-sim's plant loop use it (--realtime=enforce|try|ignore on both). Start-up only (may
// allocate, never throws). Linux only.
#pragma once

#include <cstddef>
#include <string>

namespace exc::core {

enum class RealtimePolicy {
  kEnforce,  ///< refuse to run without SCHED_FIFO and locked memory (the cab PC)
  kTry,      ///< ask for them, report what was granted, run anyway (default)
  kIgnore,   ///< do not ask (tests, simulation on a laptop)
};

/// Parses "enforce" | "try" | "ignore"; false on anything else.
bool parse_realtime_policy(const std::string& text, RealtimePolicy& out) noexcept;

struct RealtimeResult {
  bool ok = true;  ///< false only when the policy is kEnforce and something failed
  bool memory_locked = false;
  bool fifo = false;
  std::string message;  ///< what was granted or refused, for the log
};

/// Moves the calling thread to SCHED_OTHER if it runs under a real-time policy (the unit's
/// CPUSchedulingPolicy=fifo gives the whole process FIFO). Called before the LCM and console
/// threads are created, so they inherit the normal policy; the loop thread then asks for FIFO
/// again in configure_realtime(). Returns true when the thread was real-time.
bool demote_to_normal_scheduling() noexcept;

/// Locks memory (mlockall current and future), pre-faults `stack_bytes` of stack, and sets
/// SCHED_FIFO at `priority` for the calling thread, as the policy asks.
RealtimeResult configure_realtime(RealtimePolicy policy, int priority, std::size_t stack_bytes = 512 * 1024);

}  // namespace exc::core
