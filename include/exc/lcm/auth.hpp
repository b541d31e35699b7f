// Message authentication for commands (DESIGN.md "LCM"): a 32-byte shared key, libsodium
// crypto_auth (HMAC-SHA512-256) over a canonical byte string, constant-time verification.
//
// What is authenticated (the "MAC input"), in this order:
//   "exc.lcm.mac.v1\0" | channel length (uint32 big-endian) | channel name |
//   the message's LCM encoding with the mac field zeroed
// The LCM encoding is canonical (big-endian, fields in declaration order, prefixed with the type
// fingerprint), so this covers the type, seq, client_id, auth and every payload field. Binding
// the channel name stops a valid EXC_TELEOP message from being re-published on another channel.
// Freshness is not in the MAC: the receiver's CommandGate enforces strictly increasing seq.
//
// Key files hold the 32 key bytes raw, or as 64 hexadecimal characters (optionally followed by
// whitespace). They must not be accessible to "other" users (mode & 0007 == 0); a key file that is
// is refused, as ssh refuses a world-readable private key.
//
// Nothing here is for the 100 Hz loop (it allocates); the receiver thread uses it.
#pragma once

#include <sodium.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace exc::lcm {

inline constexpr std::size_t kKeyBytes = crypto_auth_KEYBYTES;  // 32
inline constexpr std::size_t kMacBytes = crypto_auth_BYTES;     // 32
static_assert(kKeyBytes == 32 && kMacBytes == 32, "message types carry byte mac[32]");

/// Initialises libsodium once (thread-safe, idempotent). Returns false if it cannot.
bool sodium_ready() noexcept;

/// A shared secret key; wiped from memory on destruction.
class Key {
 public:
  Key() = default;
  explicit Key(const std::array<std::uint8_t, kKeyBytes>& bytes) : bytes_(bytes) {}
  Key(const Key&) = default;
  Key& operator=(const Key&) = default;
  ~Key() { sodium_memzero(bytes_.data(), bytes_.size()); }

  /// A fresh random key (libsodium's CSPRNG).
  static Key generate();

  [[nodiscard]] const std::array<std::uint8_t, kKeyBytes>& bytes() const noexcept { return bytes_; }
  /// The key as 64 lower-case hex characters (the key file format written by write_key_file).
  [[nodiscard]] std::string hex() const;

 private:
  std::array<std::uint8_t, kKeyBytes> bytes_{};
};

/// Reads a key file. On failure returns nullopt and sets error to a message naming the file and
/// the problem (missing, unreadable, accessible to others, wrong length, bad hex digit at offset).
std::optional<Key> load_key_file(const std::string& path, std::string& error);

/// Writes key as hex to a new file with mode 0600 (refuses to overwrite). False + error on failure.
bool write_key_file(const std::string& path, const Key& key, std::string& error);

/// Builds the MAC input (see top of file) from the channel and the encoded message.
void mac_input(std::string_view channel, std::span<const std::uint8_t> encoded_with_zero_mac,
               std::vector<std::uint8_t>& out);

/// crypto_auth over input.
std::array<std::uint8_t, kMacBytes> compute_mac(const Key& key, std::span<const std::uint8_t> input);

/// Constant-time check (crypto_auth_verify) of mac against input.
bool verify_mac(const Key& key, std::span<const std::uint8_t> input, const std::uint8_t* mac) noexcept;

namespace detail {
template <class Msg>
bool encode_zero_mac(std::string_view channel, const Msg& msg, std::vector<std::uint8_t>& input) {
  Msg copy = msg;
  std::memset(copy.mac, 0, sizeof(copy.mac));
  const int size = copy.getEncodedSize();
  std::vector<std::uint8_t> encoded(static_cast<std::size_t>(size));
  if (copy.encode(encoded.data(), 0, size) != size) return false;
  mac_input(channel, encoded, input);
  return true;
}
}  // namespace detail

/// Signs a teleop_cmd_t / task_cmd_t (any lcm type with `int8_t auth` and `byte mac[32]`) for
/// channel: sets auth = AUTH_HMAC_SHA512_256 and fills mac. Returns false if it cannot encode.
template <class Msg>
bool sign(const Key& key, std::string_view channel, Msg& msg) {
  msg.auth = Msg::AUTH_HMAC_SHA512_256;
  std::vector<std::uint8_t> input;
  if (!detail::encode_zero_mac(channel, msg, input)) return false;
  const auto mac = compute_mac(key, input);
  std::memcpy(msg.mac, mac.data(), kMacBytes);
  return true;
}

/// True if msg is signed (auth = AUTH_HMAC_SHA512_256) and its mac is right for channel.
template <class Msg>
bool verify(const Key& key, std::string_view channel, const Msg& msg) {
  if (msg.auth != Msg::AUTH_HMAC_SHA512_256) return false;
  std::vector<std::uint8_t> input;
  if (!detail::encode_zero_mac(channel, msg, input)) return false;
  return verify_mac(key, input, msg.mac);
}

}  // namespace exc::lcm
