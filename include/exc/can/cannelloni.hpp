// cannelloni: CAN frames over UDP, wire-compatible with https://github.com/mguentner/cannelloni
// (UDP mode, frame version 2), so a real cannelloni bridge, exc-sim and the daemon interoperate.
//
// Datagram, network byte order:
//   header  version (1) = 2 | op code (1) = 0 DATA | sequence (1) | frame count (2)
//   frame   can_id (4, SocketCAN flags EFF/RTR/ERR included) | len (1; bit 0x80 = CAN FD)
//           | [flags (1), CAN FD only] | data (len bytes; none for remote frames)
//
// The parser and encoder are pure functions (no allocation, no exceptions; fuzzed). CannelloniBus
// sends one datagram per frame (the loop sends one command per cycle, batching would add delay),
// counts sequence gaps as rx_dropped (one per missing datagram: the frames they held are
// unknown), skips CAN FD frames (CanFrame is classic CAN) and counts malformed datagrams as
// rx_errors. send/receive/drain are real-time safe.
#pragma once

#include <netinet/in.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "exc/can/can_bus.hpp"

namespace exc::can {

inline constexpr std::uint8_t kCannelloniVersion = 2;
inline constexpr std::uint8_t kCannelloniOpData = 0;
inline constexpr std::size_t kCannelloniHeaderSize = 5;
inline constexpr std::size_t kCannelloniMaxDatagram = 1472;  ///< Ethernet MTU minus IP/UDP headers
/// Most frames one datagram can hold (5 bytes for an empty frame).
inline constexpr std::size_t kCannelloniMaxFrames = (kCannelloniMaxDatagram - kCannelloniHeaderSize) / 5;

enum class CannelloniError : std::uint8_t {
  kOk = 0,
  kTooShort,       ///< fewer bytes than the header
  kBadVersion,     ///< version is not 2
  kBadOpcode,      ///< not a DATA packet
  kTruncated,      ///< a frame runs past the end of the datagram, or count promises more frames
  kBadLength,      ///< classic frame with len > 8, or CAN FD len > 64
  kTrailingBytes,  ///< bytes left after `count` frames
  kTooManyFrames,  ///< more frames than the output span holds
};

[[nodiscard]] const char* to_string(CannelloniError e) noexcept;

struct CannelloniPacket {
  CannelloniError error = CannelloniError::kOk;
  std::uint8_t sequence = 0;
  std::uint16_t count = 0;       ///< frame count from the header
  std::size_t frames = 0;        ///< classic frames written to the output span
  std::size_t skipped_fd = 0;    ///< CAN FD frames skipped
  std::size_t error_offset = 0;  ///< byte offset where parsing failed
};

/// Parses one datagram into `out` (timestamps left 0). On an error, `frames` tells how many
/// frames before the bad one were written; the caller should drop the whole datagram.
[[nodiscard]] CannelloniPacket parse_cannelloni(std::span<const std::uint8_t> datagram,
                                                std::span<CanFrame> out) noexcept;

/// Encodes `frames` into `out` with sequence `seq`; returns bytes written, 0 if `out` is too small
/// or a frame is invalid (len > 8, id wider than its format).
[[nodiscard]] std::size_t encode_cannelloni(std::span<const CanFrame> frames, std::uint8_t seq,
                                            std::span<std::uint8_t> out) noexcept;

/// Parsed "HOST:PORT[:LOCAL_PORT]". HOST is a dotted-quad IPv4 address (each part 0..255) or a
/// host name whose last label starts with a letter: the legacy numeric forms getaddrinfo() would
/// take ("999999" = 0.15.66.63, "10.1", "0x7f000001") are refused. Ports are decimal 1..65535
/// (LOCAL_PORT may be 0: any free port).
struct CannelloniEndpoint {
  std::string host;
  std::uint16_t remote_port = 0;
  std::uint16_t local_port = 0;  ///< defaults to remote_port; 0 = any free port
};
/// Throws std::invalid_argument describing what is wrong with `spec`.
[[nodiscard]] CannelloniEndpoint parse_cannelloni_endpoint(std::string_view spec);

class CannelloniBus final : public CanBus {
 public:
  /// Opens a UDP socket bound to `local` (port `ep.local_port`; loopback when the remote is a
  /// loopback address, else any) that talks to HOST:PORT. Accepts datagrams only from that
  /// remote address and port. Throws std::runtime_error naming the endpoint and errno text.
  CannelloniBus(const CannelloniEndpoint& ep, std::span<const std::uint32_t> rx_ids);
  ~CannelloniBus() override;

  IoStatus send(const CanFrame& frame) noexcept override;
  /// timeout_ns < 0 waits forever.
  IoStatus receive(CanFrame& frame, std::int64_t timeout_ns) noexcept override;
  [[nodiscard]] BusStats stats() const noexcept override { return stats_; }
  [[nodiscard]] BusState state() const noexcept override { return state_; }

  /// The bound local port (useful with LOCAL_PORT 0).
  [[nodiscard]] std::uint16_t local_port() const noexcept { return local_port_; }

 private:
  enum class ReadResult : std::uint8_t { kGot, kEmpty, kError };
  ReadResult read_datagram() noexcept;
  bool accepted(const CanFrame& f) const noexcept;

  int fd_ = -1;
  std::string name_;
  sockaddr_in remote_{};
  std::uint16_t local_port_ = 0;
  std::vector<std::uint32_t> rx_ids_;  // sorted extended ids; empty = all
  std::array<CanFrame, kCannelloniMaxFrames> pending_{};
  std::size_t pending_head_ = 0;
  std::size_t pending_count_ = 0;
  std::uint8_t tx_seq_ = 0;
  bool have_rx_seq_ = false;
  std::uint8_t last_rx_seq_ = 0;
  BusStats stats_{};
  BusState state_ = BusState::kActive;
};

/// open_bus() back end for "cannelloni:" + spec. Throws std::runtime_error naming the URL.
std::unique_ptr<CanBus> open_cannelloni(std::string_view spec, std::span<const std::uint32_t> rx_ids);

}  // namespace exc::can
