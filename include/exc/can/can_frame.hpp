// A classic CAN 2.0 frame as the daemon, the simulator and the logs see it.
// Plain value type, 24 bytes, no allocation: safe to copy in the 100 Hz loop.
#pragma once

#include <array>
#include <cstdint>

namespace exc::can {

struct CanFrame {
  std::uint32_t id = 0;   ///< 11-bit or 29-bit identifier, without SocketCAN flag bits
  bool extended = false;  ///< 29-bit identifier (J1939 frames always are)
  bool remote = false;    ///< remote transmission request
  bool error = false;     ///< an error frame (SocketCAN CAN_ERR_FLAG); id holds the class
  std::uint8_t len = 0;   ///< data length 0..8
  std::array<std::uint8_t, 8> data{};
  std::int64_t timestamp_ns = 0;  ///< receive time: CLOCK_MONOTONIC (or simulated) nanoseconds
};

inline constexpr std::uint32_t kStandardIdMask = 0x7FFu;
inline constexpr std::uint32_t kExtendedIdMask = 0x1FFFFFFFu;

}  // namespace exc::can
