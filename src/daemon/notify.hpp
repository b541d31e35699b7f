// systemd notification (Type=notify): READY=1 once the loop runs, WATCHDOG=1 from the loop at
// half of WatchdogSec, and only after the loop's own health check passed. Uses libsystemd's
// sd_notify; with no NOTIFY_SOCKET every call is a no-op. ping() is a single datagram send
// (no allocation): it is called from the loop at most a few times a second.
#pragma once

#include <cstdint>

namespace exc::daemon {

class SystemdNotifier {
 public:
  /// Reads NOTIFY_SOCKET / WATCHDOG_USEC (start-up only).
  SystemdNotifier() noexcept;
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// Watchdog interval systemd asked for [ns], 0 when none.
  [[nodiscard]] std::int64_t watchdog_interval_ns() const noexcept { return watchdog_ns_; }
  void ready() noexcept;
  void stopping() noexcept;
  /// Called every cycle with the loop's health verdict; sends WATCHDOG=1 at half the interval
  /// when healthy, nothing otherwise (systemd then restarts a stalled or sick daemon).
  void cycle(std::int64_t now_ns, bool healthy) noexcept;
  [[nodiscard]] std::uint64_t pings() const noexcept { return pings_; }

 private:
  bool active_ = false;
  std::int64_t watchdog_ns_ = 0;
  std::int64_t last_ping_ns_ = 0;
  std::uint64_t pings_ = 0;
};

}  // namespace exc::daemon
