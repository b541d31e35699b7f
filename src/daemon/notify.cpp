#include "notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>

namespace exc::daemon {

SystemdNotifier::SystemdNotifier() noexcept {
  active_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_ns_ = static_cast<std::int64_t>(usec) * 1000;
}

void SystemdNotifier::ready() noexcept {
  if (active_) sd_notify(0, "READY=1\nSTATUS=control loop running");
}

void SystemdNotifier::stopping() noexcept {
  if (active_) sd_notify(0, "STOPPING=1");
}

void SystemdNotifier::cycle(std::int64_t now_ns, bool healthy) noexcept {
  if (!active_ || watchdog_ns_ <= 0 || !healthy) return;
  if (now_ns - last_ping_ns_ < watchdog_ns_ / 2) return;
  if (sd_notify(0, "WATCHDOG=1") > 0) ++pings_;
  last_ping_ns_ = now_ns;
}

}  // namespace exc::daemon
