// Key files, MAC input and crypto_auth wrappers.
#include "exc/lcm/auth.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>

namespace exc::lcm {

namespace {

constexpr char kDomain[] = "exc.lcm.mac.v1";  // sizeof includes the NUL, which is part of the input

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_space(std::uint8_t c) noexcept {
  return c == ' ' || c == '\n' || c == '\r' || c == '\t';
}

}  // namespace

bool sodium_ready() noexcept {
  static const bool ok = sodium_init() >= 0;  // thread-safe static init; sodium_init is idempotent
  return ok;
}

Key Key::generate() {
  if (!sodium_ready()) throw std::runtime_error("libsodium: initialisation failed");
  std::array<std::uint8_t, kKeyBytes> b{};
  crypto_auth_keygen(b.data());
  Key k(b);
  sodium_memzero(b.data(), b.size());
  return k;
}

std::string Key::hex() const {
  std::string out(kKeyBytes * 2 + 1, '\0');
  sodium_bin2hex(out.data(), out.size(), bytes_.data(), bytes_.size());
  out.pop_back();
  return out;
}

std::optional<Key> load_key_file(const std::string& path, std::string& error) {
  const std::string where = "key file '" + path + "': ";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    error = where + std::strerror(errno);
    return std::nullopt;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    error = where + "not a regular file";
    return std::nullopt;
  }
  if ((st.st_mode & S_IRWXO) != 0) {
    ::close(fd);
    error = where + "is accessible to other users (mode " + std::to_string((st.st_mode >> 6) & 7) +
            std::to_string((st.st_mode >> 3) & 7) + std::to_string(st.st_mode & 7) +
            "); refusing to use it: run 'chmod o-rwx " + path + "'";
    return std::nullopt;
  }
  // Longest valid content: 64 hex digits plus a little whitespace; read a bit more to notice junk.
  std::array<std::uint8_t, 256> buf{};
  std::size_t n = 0;
  for (;;) {
    const ssize_t r = ::read(fd, buf.data() + n, buf.size() - n);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      error = where + std::strerror(errno);
      ::close(fd);
      sodium_memzero(buf.data(), buf.size());
      return std::nullopt;
    }
    if (r == 0 || (n += static_cast<std::size_t>(r)) == buf.size()) break;
  }
  ::close(fd);

  std::array<std::uint8_t, kKeyBytes> key{};
  bool ok = false;
  if (n == kKeyBytes) {
    // Exactly 32 bytes: raw key (a hex key is at least 64 bytes long, so there is no ambiguity).
    std::copy(buf.begin(), buf.begin() + kKeyBytes, key.begin());
    ok = true;
  } else {
    std::size_t end = n;
    while (end > 0 && is_space(buf[end - 1])) --end;
    if (end != 2 * kKeyBytes) {
      error =
          where + "expected 32 raw bytes or 64 hexadecimal characters, found " + std::to_string(n) + " bytes";
    } else {
      ok = true;
      for (std::size_t i = 0; i < kKeyBytes && ok; ++i) {
        const int hi = hex_value(static_cast<char>(buf[2 * i]));
        const int lo = hex_value(static_cast<char>(buf[2 * i + 1]));
        if (hi < 0 || lo < 0) {
          error = where + "not a hexadecimal digit at offset " + std::to_string(hi < 0 ? 2 * i : 2 * i + 1);
          ok = false;
        } else {
          key[i] = static_cast<std::uint8_t>(hi * 16 + lo);
        }
      }
    }
  }
  sodium_memzero(buf.data(), buf.size());
  if (!ok) return std::nullopt;
  Key k(key);
  sodium_memzero(key.data(), key.size());
  return k;
}

bool write_key_file(const std::string& path, const Key& key, std::string& error) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    error = "key file '" + path + "': " + std::strerror(errno);
    return false;
  }
  const std::string text = key.hex() + "\n";
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  if (!ok) error = "key file '" + path + "': " + std::strerror(errno);
  return (::close(fd) == 0) && ok;
}

void mac_input(std::string_view channel, std::span<const std::uint8_t> encoded,
               std::vector<std::uint8_t>& out) {
  out.clear();
  out.reserve(sizeof(kDomain) + 4 + channel.size() + encoded.size());
  out.insert(out.end(), kDomain, kDomain + sizeof(kDomain));
  const auto len = static_cast<std::uint32_t>(channel.size());
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(len >> shift));
  out.insert(out.end(), channel.begin(), channel.end());
  out.insert(out.end(), encoded.begin(), encoded.end());
}

std::array<std::uint8_t, kMacBytes> compute_mac(const Key& key, std::span<const std::uint8_t> input) {
  if (!sodium_ready()) throw std::runtime_error("libsodium: initialisation failed");
  std::array<std::uint8_t, kMacBytes> mac{};
  crypto_auth(mac.data(), input.data(), input.size(), key.bytes().data());
  return mac;
}

bool verify_mac(const Key& key, std::span<const std::uint8_t> input, const std::uint8_t* mac) noexcept {
  if (!sodium_ready()) return false;
  return crypto_auth_verify(mac, input.data(), input.size(), key.bytes().data()) == 0;
}

}  // namespace exc::lcm
