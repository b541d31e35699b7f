// Pre-decode validation of the command types the daemon receives from the network
// (teleop_cmd_t, task_cmd_t): every length field is checked against the bytes before lcm-gen's
// generated decode() sees them.
//
// Why: the generated decode trusts its length fields. A string length of INT32_MIN makes
// `__client_id_len__ - 1` a signed overflow (undefined behaviour, found by fuzz_lcm_commands), a
// length of 0 asks std::string::assign for SIZE_MAX characters, and a negative num_params asks
// std::vector::resize for ~2^64 doubles. Untrusted bytes must never reach code with UB, so
// decode_message() (transport.hpp) refuses them here first, with the reason.
//
// The layout walked is LCM's wire format for the two .lcm files (src/lcm/types/): an 8-byte type
// fingerprint, then the fields big-endian in declaration order; a string is an int32 length that
// counts its terminating NUL, then the bytes. Real-time safety: no allocation, no throw, O(size).
#pragma once

#include <cstdint>
#include <span>

namespace exc {
class teleop_cmd_t;
class task_cmd_t;
}  // namespace exc

namespace exc::lcm {

/// nullptr if the length fields of bytes, read as an encoded teleop_cmd_t, are consistent with
/// its size (every field present, nothing after the last); otherwise a static description of the
/// first problem, "teleop_cmd_t.FIELD: RULE". Does not check the fingerprint or field values.
[[nodiscard]] const char* teleop_wire_error(std::span<const std::uint8_t> bytes) noexcept;
/// The same for task_cmd_t (its client_id string and its num_params array length).
[[nodiscard]] const char* task_wire_error(std::span<const std::uint8_t> bytes) noexcept;

/// Overloads decode_message() picks by message type; other types have no pre-check.
inline const char* wire_error(std::span<const std::uint8_t> bytes, const exc::teleop_cmd_t*) noexcept {
  return teleop_wire_error(bytes);
}
inline const char* wire_error(std::span<const std::uint8_t> bytes, const exc::task_cmd_t*) noexcept {
  return task_wire_error(bytes);
}
inline const char* wire_error(std::span<const std::uint8_t>, const void*) noexcept {
  return nullptr;
}

}  // namespace exc::lcm
