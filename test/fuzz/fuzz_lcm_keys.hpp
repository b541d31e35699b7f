// The fixed test keys, session id and start time of the LCM command fuzzer, shared with the
// program that writes its seed records (fuzz_lcm_seeds.cpp). Test keys only: nothing outside
// test/fuzz uses them.
#pragma once

#include <array>
#include <cstdint>

#include "exc/lcm/auth.hpp"

namespace exc::fuzz {

inline constexpr std::int64_t kSession = 0x5e55'1011'2026'0001;
inline constexpr std::int64_t kMaxAgeNs = 200'000'000;       // the teleop timeout
inline constexpr std::int64_t kStartNs = 1'000'000'000'000;  // the daemon has run for 1000 s

/// Key bytes first, first + 1, ...: 0x01 the shared key, 0x41 station "op1", 0x81 station "op2".
inline lcm::Key test_key(std::uint8_t first) {
  std::array<std::uint8_t, lcm::kKeyBytes> b{};
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(first + i);
  return lcm::Key(b);
}

}  // namespace exc::fuzz
