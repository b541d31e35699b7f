// systemd notification (Type=notify): READY=1 once the loop runs, WATCHDOG=1 from the loop at
// half of WatchdogSec, and only after the loop's own health check passed.
//
// READY=1 / STOPPING=1 and the watchdog interval go through libsystemd (sd_notify,
// sd_watchdog_enabled) at start-up and shutdown. The loop's ping cannot: sd_notify opens a socket
// per call and sends blocking, so a service manager that stops reading would stall the loop. The
// ping is one non-blocking datagram on a socket connected once at start-up (no allocation; a full
// queue drops the ping, which is what the watchdog is for). With no NOTIFY_SOCKET all is a no-op.
#pragma once

#include <cstdint>

namespace exc::daemon {

class SystemdNotifier {
 public:
  /// Reads NOTIFY_SOCKET / WATCHDOG_USEC and connects the ping socket (start-up only).
  SystemdNotifier() noexcept;
  ~SystemdNotifier();
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;

  [[nodiscard]] bool active() const noexcept { return active_; }
  /// Watchdog interval systemd asked for [ns], 0 when none.
  [[nodiscard]] std::int64_t watchdog_interval_ns() const noexcept { return watchdog_ns_; }
  void ready() noexcept;
  void stopping() noexcept;
  /// Called every cycle with the loop's health verdict; sends WATCHDOG=1 at half the interval
  /// when healthy, nothing otherwise (systemd then restarts a stalled or sick daemon).
  void cycle(std::int64_t now_ns, bool healthy) noexcept;
  [[nodiscard]] std::uint64_t pings() const noexcept { return pings_; }
  [[nodiscard]] std::uint64_t pings_dropped() const noexcept { return pings_dropped_; }

 private:
  bool active_ = false;
  int fd_ = -1;  // datagram socket connected to NOTIFY_SOCKET, non-blocking
  std::int64_t watchdog_ns_ = 0;
  std::int64_t last_ping_ns_ = 0;
  std::uint64_t pings_ = 0;
  std::uint64_t pings_dropped_ = 0;
};

}  // namespace exc::daemon
