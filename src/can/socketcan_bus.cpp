// SocketCAN backend. Only open_socketcan() touches PF_CAN; the frame I/O below is exercised over a
// SOCK_SEQPACKET socketpair by test/can/socketcan_bus_test.cpp.
#include "exc/can/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "clock.hpp"

namespace exc::can {
namespace {

static_assert(sizeof(can_frame) == CAN_MTU && CAN_MTU == 16, "classic CAN frames are 16 bytes");

std::uint32_t raw_id_of(const CanFrame& f) noexcept {
  std::uint32_t id = f.extended ? (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG : f.id & CAN_SFF_MASK;
  if (f.remote) id |= CAN_RTR_FLAG;
  if (f.error) id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  return id;
}

}  // namespace

std::vector<CanIdFilter> filters_for_ids(std::span<const std::uint32_t> rx_ids) {
  std::vector<CanIdFilter> out;
  out.reserve(rx_ids.size());
  for (const std::uint32_t id : rx_ids) {
    out.push_back({(id & CAN_EFF_MASK) | CAN_EFF_FLAG, CAN_EFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  }
  return out;
}

bool socketcan_accepts(std::uint32_t raw_can_id, std::span<const CanIdFilter> filters,
                       std::uint32_t err_mask) noexcept {
  // The kernel (net/can/af_can.c) routes error frames by class only, never through the id filters.
  if ((raw_can_id & CAN_ERR_FLAG) != 0) return (raw_can_id & CAN_ERR_MASK & err_mask) != 0;
  if (filters.empty()) return true;
  for (const CanIdFilter& f : filters) {
    if ((raw_can_id & f.mask) == (f.id & f.mask)) return true;
  }
  return false;
}

std::uint32_t socketcan_error_mask() noexcept {
  return CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED | CAN_ERR_TX_TIMEOUT;
}

RxControl parse_rx_control(const msghdr& msg) noexcept {
  RxControl out;
  // CMSG_NXTHDR takes a non-const msghdr but does not modify it.
  auto& m = const_cast<msghdr&>(msg);  // NOLINT(cppcoreguidelines-pro-type-const-cast)
  for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMP && c->cmsg_len >= CMSG_LEN(sizeof(timeval))) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      out.has_timestamp = true;
      out.realtime_ns = static_cast<std::int64_t>(tv.tv_sec) * 1'000'000'000 + tv.tv_usec * 1000;
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::memcpy(&out.drop_count, CMSG_DATA(c), sizeof out.drop_count);
      out.has_drop_count = true;
    }
  }
  return out;
}

SocketCanBus::SocketCanBus(int fd, std::span<const std::uint32_t> rx_ids, std::string name)
    : fd_(fd), name_(std::move(name)), filters_(filters_for_ids(rx_ids)), err_mask_(socketcan_error_mask()) {
  const int flags = ::fcntl(fd_, F_GETFL);
  if (flags < 0 || ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) < 0) {
    const int err = errno;
    ::close(fd_);
    throw std::runtime_error("socketcan:" + name_ +
                             ": cannot make the socket non-blocking: " + std::strerror(err));
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

IoStatus SocketCanBus::send(const CanFrame& frame) noexcept {
  const std::uint32_t max_id = frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  if (frame.len > CAN_MAX_DLEN || (!frame.error && frame.id > max_id)) {
    ++stats_.tx_errors;
    return IoStatus::kError;
  }
  can_frame cf{};
  cf.can_id = raw_id_of(frame);
  cf.len = frame.len;
  std::memcpy(cf.data, frame.data.data(), frame.len);
  const ssize_t n = ::send(fd_, &cf, sizeof cf, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof cf)) {
    ++stats_.tx_frames;
    return IoStatus::kOk;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
    // A full transmit queue: the frame is dropped, never retried in a loop (the next cycle sends
    // a fresh command anyway).
    ++stats_.tx_dropped;
    return IoStatus::kWouldBlock;
  }
  ++stats_.tx_errors;
  if (n < 0 && (errno == EPIPE || errno == ECONNRESET)) return IoStatus::kClosed;
  return IoStatus::kError;
}

SocketCanBus::ReadResult SocketCanBus::read_one(CanFrame& frame) noexcept {
  can_frame cf{};
  iovec iov{&cf, sizeof cf};
  // Room for SCM_TIMESTAMP and SO_RXQ_OVFL; aligned as cmsghdr requires.
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return ReadResult::kEmpty;
    ++stats_.rx_errors;
    return ReadResult::kError;
  }
  if (n == 0) return ReadResult::kClosed;  // SEQPACKET peer gone; CAN_RAW never reads 0 bytes
  const RxControl ctl = parse_rx_control(msg);
  if (ctl.has_drop_count) stats_.rx_dropped += overflow_.update(ctl.drop_count);
  if (n != static_cast<ssize_t>(sizeof cf) || (msg.msg_flags & MSG_TRUNC) != 0 || cf.len > CAN_MAX_DLEN) {
    ++stats_.rx_errors;  // not a classic CAN frame (CAN FD or garbage): never guess
    return ReadResult::kError;
  }
  if (!socketcan_accepts(cf.can_id, filters_, err_mask_)) return ReadResult::kFiltered;

  frame = CanFrame{};
  frame.error = (cf.can_id & CAN_ERR_FLAG) != 0;
  frame.extended = !frame.error && (cf.can_id & CAN_EFF_FLAG) != 0;
  frame.remote = !frame.error && (cf.can_id & CAN_RTR_FLAG) != 0;
  frame.id =
      frame.error ? cf.can_id & CAN_ERR_MASK : cf.can_id & (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  frame.len = cf.len;
  std::memcpy(frame.data.data(), cf.data, cf.len);
  frame.timestamp_ns =
      ctl.has_timestamp ? detail::realtime_to_monotonic_ns(ctl.realtime_ns) : detail::monotonic_ns();
  if (frame.error) {
    ++stats_.error_frames;
    state_ = next_bus_state(state_, frame);
  } else {
    ++stats_.rx_frames;
  }
  return ReadResult::kFrame;
}

IoStatus SocketCanBus::receive(CanFrame& frame, std::int64_t timeout_ns) noexcept {
  const std::int64_t deadline = timeout_ns > 0 ? detail::monotonic_ns() + timeout_ns : 0;
  for (;;) {
    switch (read_one(frame)) {
      case ReadResult::kFrame:
        return IoStatus::kOk;
      case ReadResult::kError:
        return IoStatus::kError;
      case ReadResult::kClosed:
        return IoStatus::kClosed;
      case ReadResult::kFiltered:
        continue;  // the kernel would not have delivered it: look for the next one
      case ReadResult::kEmpty:
        break;
    }
    const IoStatus w = detail::wait_for_more(fd_, timeout_ns, deadline);
    if (w == IoStatus::kError) ++stats_.rx_errors;
    if (w != IoStatus::kOk) return w;
  }
}

std::unique_ptr<SocketCanBus> open_socketcan(std::string_view iface, std::span<const std::uint32_t> rx_ids) {
  const std::string name(iface);
  const auto fail = [&](const char* what, int fd) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("socketcan:" + name + ": " + what + ": " + std::strerror(err));
  };
  if (name.empty() || name.size() >= IFNAMSIZ) {
    throw std::runtime_error("socketcan:" + name + ": interface name must be 1.." +
                             std::to_string(IFNAMSIZ - 1) + " characters");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) fail("socket(PF_CAN, SOCK_RAW, CAN_RAW)", -1);
  const unsigned index = ::if_nametoindex(name.c_str());
  if (index == 0) fail("no such interface", fd);
  if (!rx_ids.empty()) {
    if (rx_ids.size() > CAN_RAW_FILTER_MAX) {
      errno = EINVAL;
      fail("too many receive ids for CAN_RAW_FILTER", fd);
    }
    std::vector<can_filter> kf;
    for (const CanIdFilter& f : filters_for_ids(rx_ids)) kf.push_back({f.id, f.mask});
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kf.data(),
                     static_cast<socklen_t>(kf.size() * sizeof kf[0])) < 0)
      fail("setsockopt(CAN_RAW_FILTER)", fd);
  }
  const can_err_mask_t err_mask = socketcan_error_mask();
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
    fail("setsockopt(CAN_RAW_ERR_FILTER)", fd);
  const int one = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) < 0) fail("setsockopt(SO_TIMESTAMP)", fd);
  if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) fail("setsockopt(SO_RXQ_OVFL)", fd);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) fail("bind", fd);
  return std::make_unique<SocketCanBus>(fd, rx_ids, name);
}

}  // namespace exc::can
