// Message authentication for commands (docs/OVERVIEW.md "LCM"): 32-byte keys, libsodium crypto_auth
// (HMAC-SHA512-256) over a canonical byte string, constant-time verification.
//
// What is authenticated (the "MAC input"), in this order:
//   "exc.lcm.mac.v1\0" | channel length (uint32 big-endian) | channel name |
//   the message's bytes with the mac field zeroed
// The receiver takes the message's bytes as they arrived (verify_received): `byte mac[32]` is the
// last field of every command type, so it is the last 32 bytes, and nothing the decoder might
// normalise (a string's NUL terminator, padding) escapes the MAC. The signer encodes the message
// (LCM's encoding is canonical: big-endian, fields in declaration order, prefixed with the type
// fingerprint), so both sides see the same bytes. This covers the type, seq, client_id, the
// daemon's session id and the echoed daemon time, auth and every payload field. Binding the
// channel name stops a valid EXC_TELEOP message from being re-published on another channel.
// Freshness: the CommandGate checks session, echoed daemon time and strictly increasing seq.
//
// Keys (KeyRing): either one shared key for every client id (a lab set-up; any holder can sign as
// any client), or a key directory with one key file per operator station, named
// `<client_id>.key`: a command is then checked with its client's key only, so a station can
// neither sign as another one nor be used once its file is removed (revocation: the
// CommandReceiver re-reads the key path periodically, command_receiver.hpp).
//
// Key file format (one, documented, no guessing): exactly 64 hexadecimal characters, optionally
// followed by one "\n" (what `exc-teleop keygen` writes); nothing else is accepted, in particular
// not 32 raw bytes. The file is opened with O_NOFOLLOW | O_NONBLOCK (a symlink is refused, a FIFO
// cannot hang start-up), then fstat-ed: it must be a regular file, owned by root or by the user the
// process runs as, and readable or writable by nobody else (mode & 077 == 0), as ssh treats a
// private key. A key directory must be a real directory (not a symlink) of the same owners, not
// writable by group or others.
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

/// Reads a key file (format and checks at the top of this file). On failure returns nullopt and
/// sets error to a message naming the file and the problem (missing, a symlink, not a regular
/// file, wrong owner, accessible to others, wrong size, bad hex digit at offset).
std::optional<Key> load_key_file(const std::string& path, std::string& error);

/// The keys commands are checked with: one shared key, or one key per client id.
class KeyRing {
 public:
  KeyRing() = default;
  /// Every client id signs with key.
  static KeyRing shared(const Key& key);
  /// Adds (or replaces) client_id's own key; the ring becomes per-client.
  void add(std::string_view client_id, const Key& key);

  /// The key for client_id: its own (per-client ring), the shared one, or nullptr (unknown client).
  [[nodiscard]] const Key* find(std::string_view client_id) const noexcept;
  [[nodiscard]] bool per_client() const noexcept { return !shared_; }
  [[nodiscard]] std::size_t size() const noexcept { return shared_ ? 1 : clients_.size(); }

 private:
  std::optional<Key> shared_;
  std::vector<std::pair<std::string, Key>> clients_;
};

/// path a key file -> a shared ring; path a directory -> one key per `<client_id>.key` in it
/// (other names are ignored; a bad key file or a directory without any is an error). nullopt and
/// error naming the file on failure.
std::optional<KeyRing> load_keys(const std::string& path, std::string& error);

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

/// True if bytes, a command exactly as received on channel, end in `int8_t auth` =
/// AUTH_HMAC_SHA512_256 (value 1 in every command type) and a mac that is right for channel and
/// the bytes before it.
bool verify_received(const Key& key, std::string_view channel, std::span<const std::uint8_t> bytes);

/// True if msg is signed (auth = AUTH_HMAC_SHA512_256) and its mac is right for channel.
template <class Msg>
bool verify(const Key& key, std::string_view channel, const Msg& msg) {
  if (msg.auth != Msg::AUTH_HMAC_SHA512_256) return false;
  std::vector<std::uint8_t> input;
  if (!detail::encode_zero_mac(channel, msg, input)) return false;
  return verify_mac(key, input, msg.mac);
}

}  // namespace exc::lcm
