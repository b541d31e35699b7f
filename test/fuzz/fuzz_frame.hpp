// Shared by the frame-decoder fuzzers: turns fuzz bytes into a CanFrame and traps on a violated
// invariant (so libFuzzer reports it as a crash with the input).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "exc/can/can_frame.hpp"

namespace exc::can::fuzz {

/// Bytes 0-3 id, byte 4 flags (bit 0 extended, 1 remote, 2 error), byte 5 len (any value, so
/// decoders see len > 8 too), then up to 8 data bytes.
inline bool frame_from(const std::uint8_t* d, std::size_t n, CanFrame& f) {
  if (n < 6) return false;
  std::uint32_t id = 0;
  std::memcpy(&id, d, 4);
  f.extended = (d[4] & 1) != 0;
  f.remote = (d[4] & 2) != 0;
  f.error = (d[4] & 4) != 0;
  f.id = id & (f.extended ? kExtendedIdMask : kStandardIdMask);
  f.len = d[5];
  const std::size_t k = n - 6 < 8 ? n - 6 : 8;
  std::memcpy(f.data.data(), d + 6, k);
  return true;
}

inline void check(bool ok) {
  if (!ok) __builtin_trap();
}

inline bool finite_in(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

}  // namespace exc::can::fuzz
