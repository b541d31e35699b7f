#include "notify.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace exc::daemon {

SystemdNotifier::SystemdNotifier() noexcept {
  const char* path = std::getenv("NOTIFY_SOCKET");
  active_ = path != nullptr && path[0] != '\0';
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_ns_ = static_cast<std::int64_t>(usec) * 1000;
  if (!active_ || watchdog_ns_ <= 0) return;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::size_t n = std::strlen(path);
  if (n >= sizeof(addr.sun_path)) return;
  std::memcpy(addr.sun_path, path, n);
  if (addr.sun_path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace socket
  fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) return;
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n);
  if (connect(fd_, reinterpret_cast<const sockaddr*>(&addr), len) != 0) {
    close(fd_);
    fd_ = -1;
  }
}

SystemdNotifier::~SystemdNotifier() {
  if (fd_ >= 0) close(fd_);
}

void SystemdNotifier::ready() noexcept {
  if (active_) sd_notify(0, "READY=1\nSTATUS=control loop running");
}

void SystemdNotifier::stopping() noexcept {
  if (!active_) return;
  // Shutdown must not hang on a service manager that no longer reads: non-blocking when we can.
  static constexpr char kStopping[] = "STOPPING=1";
  if (fd_ >= 0) {
    (void)send(fd_, kStopping, sizeof kStopping - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
  } else {
    sd_notify(0, kStopping);
  }
}

void SystemdNotifier::cycle(std::int64_t now_ns, bool healthy) noexcept {
  if (fd_ < 0 || !healthy) return;
  if (now_ns - last_ping_ns_ < watchdog_ns_ / 2) return;
  static constexpr char kPing[] = "WATCHDOG=1";
  if (send(fd_, kPing, sizeof kPing - 1, MSG_DONTWAIT | MSG_NOSIGNAL) ==
      static_cast<ssize_t>(sizeof kPing - 1)) {
    ++pings_;
  } else {
    ++pings_dropped_;
  }
  last_ping_ns_ = now_ns;
}

}  // namespace exc::daemon
