// SocketCAN backend (socketcan:IFACE): PF_CAN / CAN_RAW with kernel id filters, error frames,
// SO_TIMESTAMP receive times and SO_RXQ_OVFL drop counts.
//
// Socket creation and bind live in open_socketcan() alone (this development kernel has no PF_CAN);
// everything else works on a file descriptor that carries one 16-byte `struct can_frame` per
// datagram, so the tests drive it through socketpair(AF_UNIX, SOCK_SEQPACKET).
//
// Real-time: send(), receive(), drain(), stats(), state() neither allocate nor throw; one thread
// at a time. Construction allocates (filter table) and may throw.
#pragma once

#include <sys/socket.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "exc/can/can_bus.hpp"

namespace exc::can {

/// A SocketCAN id filter on the raw can_id (flags included), kernel semantics: a frame passes when
/// (can_id & mask) == (id & mask). The kernel's inverted filters (CAN_INV_FILTER) are not used.
struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

/// One filter per extended id, exact on all 29 bits, EFF set and RTR clear (what CAN_RAW_FILTER
/// gets). Empty `rx_ids` gives an empty list, meaning "accept every data frame".
[[nodiscard]] std::vector<CanIdFilter> filters_for_ids(std::span<const std::uint32_t> rx_ids);

/// Kernel CAN_RAW receive decision for a raw can_id: error frames pass when their class is in
/// `err_mask` (CAN_RAW_ERR_FILTER), data frames when any filter matches (or the list is empty).
[[nodiscard]] bool socketcan_accepts(std::uint32_t raw_can_id, std::span<const CanIdFilter> filters,
                                     std::uint32_t err_mask) noexcept;

/// Error classes we ask the kernel for (CAN_RAW_ERR_FILTER): controller, bus-off, restarted,
/// tx timeout. Bus errors (every bit error) would flood the loop and say nothing about state.
[[nodiscard]] std::uint32_t socketcan_error_mask() noexcept;

/// What the control messages of one recvmsg() carried.
struct RxControl {
  bool has_timestamp = false;
  std::int64_t realtime_ns = 0;  ///< SCM_TIMESTAMP, CLOCK_REALTIME [ns]
  bool has_drop_count = false;
  std::uint32_t drop_count = 0;  ///< SO_RXQ_OVFL: frames the kernel dropped on this socket so far
};
[[nodiscard]] RxControl parse_rx_control(const msghdr& msg) noexcept;

/// Turns SO_RXQ_OVFL's cumulative per-socket counter (starts at 0 when the socket opens) into the
/// number of new drops; unsigned arithmetic handles the 2^32 wrap.
struct RxqOverflow {
  bool have = false;
  std::uint32_t last = 0;
  std::uint32_t update(std::uint32_t cumulative) noexcept {
    const std::uint32_t delta = have ? cumulative - last : cumulative;
    last = cumulative;
    have = true;
    return delta;
  }
};

class SocketCanBus final : public CanBus {
 public:
  /// Takes ownership of `fd` (an open CAN_RAW socket, or one end of a SOCK_SEQPACKET socketpair
  /// in tests) and makes it non-blocking. `name` is used in messages only. Throws
  /// std::runtime_error if fcntl fails.
  SocketCanBus(int fd, std::span<const std::uint32_t> rx_ids, std::string name);
  ~SocketCanBus() override;

  /// Writes one 16-byte can_frame with MSG_DONTWAIT. ENOBUFS / EAGAIN -> kWouldBlock (tx_dropped),
  /// EPIPE -> kClosed, other failures or len > 8 / id wider than its format -> kError (tx_errors).
  IoStatus send(const CanFrame& frame) noexcept override;
  /// timeout_ns < 0 waits forever. Frames the filters reject are consumed and not counted.
  IoStatus receive(CanFrame& frame, std::int64_t timeout_ns) noexcept override;
  [[nodiscard]] BusStats stats() const noexcept override { return stats_; }
  [[nodiscard]] BusState state() const noexcept override { return state_; }

  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  enum class ReadResult : std::uint8_t { kFrame, kFiltered, kEmpty, kError, kClosed };
  ReadResult read_one(CanFrame& frame) noexcept;

  int fd_ = -1;
  std::string name_;
  std::vector<CanIdFilter> filters_;
  std::uint32_t err_mask_;
  BusStats stats_{};
  BusState state_ = BusState::kActive;
  RxqOverflow overflow_;
};

/// socket(PF_CAN, SOCK_RAW, CAN_RAW), CAN_RAW_FILTER / CAN_RAW_ERR_FILTER / SO_TIMESTAMP /
/// SO_RXQ_OVFL, bind to `iface` by index. Throws std::runtime_error naming the interface and the
/// errno text. The only code here the tests cannot reach on a kernel without PF_CAN.
std::unique_ptr<SocketCanBus> open_socketcan(std::string_view iface, std::span<const std::uint32_t> rx_ids);

}  // namespace exc::can
