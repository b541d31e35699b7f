#include "exc/lcm/wire_check.hpp"

#include <cstddef>

namespace exc::lcm {
namespace {

/// A cursor over the encoded bytes; every read is bounds-checked.
class Walker {
 public:
  explicit Walker(std::span<const std::uint8_t> b) noexcept : b_(b) {}

  [[nodiscard]] std::size_t left() const noexcept { return b_.size() - at_; }
  bool skip(std::size_t n) noexcept {
    if (n > left()) return false;
    at_ += n;
    return true;
  }
  /// Big-endian signed integer of n bytes (LCM's byte order), widened without overflow.
  bool read_signed(std::size_t n, std::int64_t& out) noexcept {
    if (n > left()) return false;
    std::uint64_t u = 0;
    for (std::size_t i = 0; i < n; ++i) u = (u << 8) | b_[at_ + i];
    at_ += n;
    const std::uint64_t sign = std::uint64_t{1} << (8 * n - 1);
    out = (u & sign) != 0 ? static_cast<std::int64_t>(u) - static_cast<std::int64_t>(sign << 1)
                          : static_cast<std::int64_t>(u);
    return true;
  }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
};

constexpr std::size_t kFingerprint = 8;
constexpr std::size_t kInt64 = 8;
constexpr std::size_t kDouble = 8;
constexpr std::size_t kMac = 32;

/// The string field: an int32 length counting the NUL (so >= 1) and no more than the bytes left.
/// The generated decode computes length - 1 in int32 and passes it to std::string::assign.
bool string_ok(Walker& w) noexcept {
  std::int64_t len = 0;
  if (!w.read_signed(4, len)) return false;
  if (len < 1 || static_cast<std::uint64_t>(len) > w.left()) return false;
  return w.skip(static_cast<std::size_t>(len));
}

}  // namespace

const char* teleop_wire_error(std::span<const std::uint8_t> bytes) noexcept {
  Walker w(bytes);
  if (!w.skip(kFingerprint + kInt64)) return "teleop_cmd_t: shorter than its fingerprint and seq";
  if (!string_ok(w)) return "teleop_cmd_t.client_id: string length outside 1..bytes left";
  // session_id, daemon_time_ns, mode, axes[3], bucket_lock, deadman, auth, mac[32]
  const std::size_t rest = 2 * kInt64 + 1 + 3 * kDouble + 1 + 1 + 1 + kMac;
  if (w.left() < rest) return "teleop_cmd_t: truncated after client_id";
  if (w.left() > rest) return "teleop_cmd_t: bytes after the last field";
  return nullptr;
}

const char* task_wire_error(std::span<const std::uint8_t> bytes) noexcept {
  Walker w(bytes);
  if (!w.skip(kFingerprint + kInt64)) return "task_cmd_t: shorter than its fingerprint and seq";
  if (!string_ok(w)) return "task_cmd_t.client_id: string length outside 1..bytes left";
  // session_id, daemon_time_ns, kind
  if (!w.skip(2 * kInt64 + 1)) return "task_cmd_t: truncated after client_id";
  std::int64_t n = 0;
  if (!w.read_signed(2, n)) return "task_cmd_t: truncated before num_params";
  // The generated decode resizes params to num_params before it looks at the bytes.
  if (n < 0 || static_cast<std::uint64_t>(n) * kDouble > w.left())
    return "task_cmd_t.num_params: array length outside 0..bytes left / 8";
  w.skip(static_cast<std::size_t>(n) * kDouble);
  const std::size_t rest = 1 + kMac;  // auth, mac[32]
  if (w.left() < rest) return "task_cmd_t: truncated after params";
  if (w.left() > rest) return "task_cmd_t: bytes after the last field";
  return nullptr;
}

}  // namespace exc::lcm
