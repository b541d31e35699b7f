#include "exc/core/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace exc::core {

bool parse_realtime_policy(const std::string& text, RealtimePolicy& out) noexcept {
  if (text == "enforce")
    out = RealtimePolicy::kEnforce;
  else if (text == "try")
    out = RealtimePolicy::kTry;
  else if (text == "ignore")
    out = RealtimePolicy::kIgnore;
  else
    return false;
  return true;
}

namespace {
// Touch the stack once so the loop never takes a page fault growing it.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) {
  volatile unsigned char* p = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) p[i] = 0;
}
}  // namespace

bool demote_to_normal_scheduling() noexcept {
  int policy = 0;
  sched_param sp{};
  if (pthread_getschedparam(pthread_self(), &policy, &sp) != 0) return false;
  if (policy != SCHED_FIFO && policy != SCHED_RR) return false;
  sp.sched_priority = 0;
  return pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp) == 0;
}

RealtimeResult configure_realtime(RealtimePolicy policy, int priority, std::size_t stack_bytes) {
  RealtimeResult r;
  if (policy == RealtimePolicy::kIgnore) {
    r.message = "real-time scheduling not requested (--realtime=ignore)";
    return r;
  }
  std::string msg;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.memory_locked = true;
    msg += "memory locked; ";
  } else {
    msg += std::string("mlockall failed: ") + std::strerror(errno) + " (raise LimitMEMLOCK); ";
  }
  prefault_stack(stack_bytes);
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc == 0) {
    r.fifo = true;
    msg += "SCHED_FIFO priority " + std::to_string(priority);
  } else {
    msg += std::string("SCHED_FIFO refused: ") + std::strerror(rc) + " (raise LimitRTPRIO)";
  }
  r.ok = policy != RealtimePolicy::kEnforce || (r.memory_locked && r.fifo);
  r.message = msg;
  return r;
}

}  // namespace exc::core
