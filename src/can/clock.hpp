// Private helpers of exc_can: clocks and waiting on a descriptor. No allocation, no exceptions.
#pragma once

#include <poll.h>
#include <time.h>

#include <cerrno>
#include <cstdint>

#include "exc/can/can_bus.hpp"

namespace exc::can::detail {

inline std::int64_t clock_ns(clockid_t clock) noexcept {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// CLOCK_MONOTONIC [ns]: the time base of CanFrame::timestamp_ns.
inline std::int64_t monotonic_ns() noexcept {
  return clock_ns(CLOCK_MONOTONIC);
}

/// Maps a CLOCK_REALTIME stamp (SO_TIMESTAMP) onto CLOCK_MONOTONIC using the current offset of the
/// two clocks. A wall-clock step between the kernel's stamp and this call shifts one frame's
/// time by the step; the estimator's staleness checks bound the damage.
inline std::int64_t realtime_to_monotonic_ns(std::int64_t realtime_ns) noexcept {
  const std::int64_t mono = monotonic_ns();
  const std::int64_t real = clock_ns(CLOCK_REALTIME);
  return realtime_ns - (real - mono);
}

/// Waits until `fd` is readable or `timeout_ns` passed (< 0 = forever). Returns 1 readable,
/// 0 timeout (or EINTR, which the caller treats like a timeout and re-checks), -1 error.
inline int wait_readable(int fd, std::int64_t timeout_ns) noexcept {
  pollfd p{fd, POLLIN, 0};
  timespec ts{};
  timespec* tsp = nullptr;
  if (timeout_ns >= 0) {
    ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
    tsp = &ts;
  }
  const int r = ::ppoll(&p, 1, tsp, nullptr);
  if (r < 0) return errno == EINTR ? 0 : -1;
  return r > 0 ? 1 : 0;
}

/// The waiting half of a receive(frame, timeout_ns) that found nothing queued: kTimeout when the
/// caller asked not to wait or its deadline passed, kError when poll failed, kOk when `fd` became
/// readable (read again). timeout_ns < 0 waits forever.
inline IoStatus wait_for_more(int fd, std::int64_t timeout_ns, std::int64_t deadline_ns) noexcept {
  if (timeout_ns == 0) return IoStatus::kTimeout;
  std::int64_t wait_ns = -1;
  if (timeout_ns > 0) {
    wait_ns = deadline_ns - monotonic_ns();
    if (wait_ns <= 0) return IoStatus::kTimeout;
  }
  return wait_readable(fd, wait_ns) < 0 ? IoStatus::kError : IoStatus::kOk;
}

}  // namespace exc::can::detail
