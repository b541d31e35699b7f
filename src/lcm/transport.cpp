// Transport implementations: liblcm and an in-memory bus for tests.
#include "exc/lcm/transport.hpp"

#include "exc/core/file_input.hpp"

#include <lcm/lcm.h>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace exc::lcm {

void Transport::dispatch(const RawHandler& handler, std::string_view channel,
                         std::span<const std::uint8_t> bytes) noexcept {
  try {
    handler(channel, bytes);
  } catch (...) {
    // A handler's bug must not take down the thread that pumps the transport (Drake's rule:
    // handlers never throw); it is counted so tests and the daemon can see it.
    handler_exceptions_.fetch_add(1, std::memory_order_relaxed);
  }
}

// ---- LcmTransport ------------------------------------------------------------------------------

struct LcmTransport::Subscription {
  LcmTransport* owner = nullptr;
  RawHandler handler;
  lcm_subscription_t* sub = nullptr;
};

namespace {

lcm_t* as_lcm(void* p) {
  return static_cast<lcm_t*>(p);
}

// lcm_subscribe() takes a POSIX regular expression; our interface promises exact names.
std::string escape_regex(std::string_view channel) {
  std::string out;
  out.reserve(channel.size() * 2);
  for (const char c : channel) {
    const bool plain = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    if (!plain) out.push_back('\\');
    out.push_back(c);
  }
  return out;
}

}  // namespace

std::string with_receive_buffer(const std::string& url) {
  if (url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size=") != std::string::npos) return url;
  return url + (url.find('?') == std::string::npos ? "?" : "&") +
         "recv_buf_size=" + std::to_string(kUdpmReceiveBuffer);
}

std::int64_t udp_receive_drops(int port) {
  // Our sockets: /proc/self/fd/N -> "socket:[INODE]".
  std::set<unsigned long> inodes;
  if (DIR* d = ::opendir("/proc/self/fd")) {
    while (const dirent* e = ::readdir(d)) {
      char target[64] = {};
      const std::string link = std::string("/proc/self/fd/") + e->d_name;
      const ssize_t n = ::readlink(link.c_str(), target, sizeof(target) - 1);
      if (n > 9 && std::string_view(target, 8) == "socket:[")
        inodes.insert(std::strtoul(target + 8, nullptr, 10));
    }
    ::closedir(d);
  }
  std::int64_t total = -1;
  for (const char* table : {"/proc/self/net/udp", "/proc/self/net/udp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      // sl local_address rem_address st tx:rx tr:tm retrnsmt uid timeout inode ref pointer drops
      std::istringstream f(line);
      std::string sl, local, rem, st, txrx, trtm, retr, uid, timeout, inode, ref, pointer, drops;
      if (!(f >> sl >> local >> rem >> st >> txrx >> trtm >> retr >> uid >> timeout >> inode >> ref >>
            pointer >> drops))
        continue;
      const auto colon = local.rfind(':');
      if (colon == std::string::npos) continue;
      if (std::strtol(local.c_str() + colon + 1, nullptr, 16) != port) continue;
      if (!inodes.count(std::strtoul(inode.c_str(), nullptr, 10))) continue;
      total = (total < 0 ? 0 : total) + std::strtoll(drops.c_str(), nullptr, 10);
    }
  }
  return total;
}

void LcmTransport::refresh_receive_drops() {
  if (url_.rfind("udpm://", 0) != 0) return;
  // udpm://ADDR:PORT?options; liblcm's default port is 7667.
  const std::string rest =
      url_.substr(7, url_.find('?') == std::string::npos ? std::string::npos : url_.find('?') - 7);
  const auto colon = rest.rfind(':');
  const int port = colon == std::string::npos ? 7667 : std::atoi(rest.c_str() + colon + 1);
  receive_drops_.store(udp_receive_drops(port), std::memory_order_relaxed);
}

namespace {

/// file://PATH[?mode=r|w|a...]: liblcm fopen()s PATH by name, so a FIFO blocked start-up and
/// /dev/zero was read as an endless log (excavatord hung, --duration and SIGTERM unheard). A log
/// to read must be a regular file (file_input.hpp's rules; no size bound: liblcm streams it); a
/// log to write must not be an existing non-regular file.
void check_file_url(const std::string& url) {
  constexpr std::string_view kFile = "file://";
  if (url.rfind(kFile, 0) != 0) return;
  const std::size_t q = url.find('?');
  const std::string path =
      url.substr(kFile.size(), q == std::string::npos ? std::string::npos : q - kFile.size());
  std::string mode = "r";
  if (q != std::string::npos) {
    const std::size_t m = url.find("mode=", q);
    if (m != std::string::npos)
      mode = url.substr(m + 5,
                        url.find('&', m) == std::string::npos ? std::string::npos : url.find('&', m) - m - 5);
  }
  try {
    if (mode.find('r') != std::string::npos) {
      (void)core::InputFile(path, std::numeric_limits<std::uint64_t>::max(),
                            "log for LCM's file:// provider");
    } else {
      struct stat st {};
      if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
        throw core::FileInputError(path, "exists and is not a regular file, expected an LCM log to write");
    }
  } catch (const core::FileInputError& e) {
    throw std::runtime_error("LCM: URL '" + url + "': " + e.what());
  }
}

}  // namespace

namespace {

bool all_digits(std::string_view s) noexcept {
  return !s.empty() && s.size() <= 18 &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// A decimal port 1..65535, no sign, no leading zero; "" if good.
std::string port_problem(std::string_view port) {
  if (port.empty()) return "needs a port: HOST:PORT with PORT 1..65535";
  if (!all_digits(port) || port[0] == '0' || std::stoll(std::string(port)) > 65535)
    return "port '" + std::string(port) + "' is not a number 1..65535";
  return "";
}

// Dotted IPv4 in 224.0.0.0/4; "" if good.
std::string multicast_problem(std::string_view host) {
  if (host.empty()) return "needs a multicast group address: udpm://GROUP:PORT";
  const std::string not_ipv4 = "group '" + std::string(host) + "' is not a dotted IPv4 address";
  std::vector<int> octets;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = host.find('.', start);
    const std::string_view part = host.substr(start, dot == std::string_view::npos ? host.npos : dot - start);
    if (!all_digits(part) || part.size() > 3 || (part.size() > 1 && part[0] == '0')) return not_ipv4;
    octets.push_back(std::stoi(std::string(part)));
    if (octets.back() > 255) return not_ipv4;
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  if (octets.size() != 4) return not_ipv4;
  if (octets[0] < 224 || octets[0] > 239)
    return "group '" + std::string(host) + "' is not a multicast address (224.0.0.0 - 239.255.255.255)";
  return "";
}

}  // namespace

std::string lcm_url_problem(const std::string& url) {
  if (url.empty()) return "is empty; expected udpm://GROUP:PORT, memq://, file://PATH or tcpq://HOST:PORT";
  const std::size_t sep = url.find("://");
  if (sep == std::string::npos)
    return "has no provider: expected udpm://GROUP:PORT, memq://, file://PATH or tcpq://HOST:PORT";
  const std::string scheme = url.substr(0, sep);
  const std::size_t q = url.find('?', sep + 3);
  const std::string address = url.substr(sep + 3, q == std::string::npos ? std::string::npos : q - sep - 3);
  // The options: key=value&key=value, each key known to the provider and given once.
  std::vector<std::pair<std::string, std::string>> options;
  if (q != std::string::npos) {
    const std::string text = url.substr(q + 1);
    if (text.empty()) return "has an empty option list after '?'";
    std::size_t start = 0;
    for (;;) {
      const std::size_t amp = text.find('&', start);
      const std::string item = text.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
      const std::size_t eq = item.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
        return "option '" + item + "' is not key=value";
      for (const auto& [k, v] : options) {
        if (k == item.substr(0, eq)) return "option '" + k + "' is given twice";
      }
      options.emplace_back(item.substr(0, eq), item.substr(eq + 1));
      if (amp == std::string::npos) break;
      start = amp + 1;
    }
  }
  const auto unknown = [&](const std::string& key, const char* known) {
    return "option '" + key + "' is unknown to " + scheme + ":// (" + known + ")";
  };
  if (scheme == "udpm") {
    const std::size_t colon = address.rfind(':');
    if (colon == std::string::npos) return "needs a port: udpm://GROUP:PORT, e.g. udpm://239.255.76.67:7667";
    if (std::string why = multicast_problem(std::string_view(address).substr(0, colon)); !why.empty())
      return why;
    if (std::string why = port_problem(std::string_view(address).substr(colon + 1)); !why.empty()) return why;
    for (const auto& [k, v] : options) {
      if (k == "ttl") {
        if (!all_digits(v) || std::stoll(v) > 255) return "option ttl='" + v + "' is not an integer 0..255";
      } else if (k == "recv_buf_size") {
        if (!all_digits(v) || std::stoll(v) <= 0 || std::stoll(v) > std::numeric_limits<int>::max())
          return "option recv_buf_size='" + v + "' is not a positive number of bytes";
      } else {
        return unknown(k, "ttl, recv_buf_size");
      }
    }
    return "";
  }
  if (scheme == "memq") {
    if (!address.empty()) return "memq:// takes no address, got '" + address + "'";
    if (!options.empty()) return unknown(options.front().first, "none");
    return "";
  }
  if (scheme == "file") {
    if (address.empty()) return "needs a path: file://PATH";
    for (const auto& [k, v] : options) {
      if (k == "mode") {
        if (v != "r" && v != "w" && v != "a") return "option mode='" + v + "' is not r, w or a";
      } else if (k == "speed") {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (end != v.c_str() + v.size() || !(x >= 0) || !std::isfinite(x))
          return "option speed='" + v + "' is not a number >= 0";
      } else if (k == "start_timestamp") {
        if (!all_digits(v)) return "option start_timestamp='" + v + "' is not a whole number";
      } else {
        return unknown(k, "mode, speed, start_timestamp");
      }
    }
    return "";
  }
  if (scheme == "tcpq") {
    const std::size_t colon = address.rfind(':');
    if (colon == std::string::npos || colon == 0) return "needs HOST:PORT: tcpq://HOST:PORT";
    if (std::string why = port_problem(std::string_view(address).substr(colon + 1)); !why.empty()) return why;
    if (!options.empty()) return unknown(options.front().first, "none");
    return "";
  }
  return "provider '" + scheme + "://' is not one of udpm://, memq://, file://, tcpq://";
}

LcmTransport::LcmTransport(const std::string& url) : url_(url) {
  // Checked before lcm_create: a udpm:// URL without a port hung inside it (no timeout, no signal
  // heard), and liblcm only warns about options it does not know.
  if (std::string why = lcm_url_problem(url); !why.empty())
    throw std::runtime_error("LCM: URL '" + url + "': " + why);
  check_file_url(url);
  lcm_ = lcm_create(with_receive_buffer(url).c_str());
  if (lcm_ == nullptr) {
    throw std::runtime_error("LCM: cannot open URL '" + url +
                             "' (bad provider or options, or no multicast route: for udpm:// outside "
                             "a network with multicast, add a route for 224.0.0.0/4)");
  }
  // liblcm's own handle functions FD_SET its descriptor without a check; a provider that could
  // not connect (tcpq:// with no server) hands back -1 and lcm_handle_timeout() aborted the
  // process in glibc's FD_SET guard. No descriptor, no transport.
  if (lcm_get_fileno(as_lcm(lcm_)) < 0) {
    lcm_destroy(as_lcm(lcm_));
    lcm_ = nullptr;
    throw std::runtime_error("LCM: URL '" + url +
                             "' gave no receive descriptor (for tcpq://: no LCM TCP server listening at that "
                             "address)");
  }
}

LcmTransport::~LcmTransport() {
  for (auto& s : subscriptions_) lcm_unsubscribe(as_lcm(lcm_), s->sub);
  lcm_destroy(as_lcm(lcm_));
}

bool LcmTransport::publish(std::string_view channel, std::span<const std::uint8_t> bytes) {
  const std::string name(channel);
  return lcm_publish(as_lcm(lcm_), name.c_str(), bytes.data(), static_cast<unsigned int>(bytes.size())) == 0;
}

void LcmTransport::trampoline(const void* rbuf, const char* channel, void* user) noexcept {
  auto* s = static_cast<Subscription*>(user);
  const auto* buf = static_cast<const lcm_recv_buf_t*>(rbuf);
  s->owner->dispatch(
      s->handler, channel,
      std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(buf->data), buf->data_size));
}

void LcmTransport::subscribe(std::string_view channel, RawHandler handler) {
  auto s = std::make_unique<Subscription>();
  s->owner = this;
  s->handler = std::move(handler);
  const std::string pattern = escape_regex(channel);
  s->sub = lcm_subscribe(
      as_lcm(lcm_), pattern.c_str(),
      [](const lcm_recv_buf_t* rbuf, const char* ch, void* user) { trampoline(rbuf, ch, user); }, s.get());
  if (s->sub == nullptr)
    throw std::runtime_error("LCM: cannot subscribe to channel '" + std::string(channel) + "'");
  subscriptions_.push_back(std::move(s));
}

int LcmTransport::handle(int timeout_ms) {
  // A provider may lose its descriptor later (tcpq:// when the server goes away): an error, not
  // an FD_SET(-1) abort. The timeout is still waited, so a caller's poll loop does not spin.
  if (lcm_get_fileno(as_lcm(lcm_)) < 0) {
    if (timeout_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
    return -1;
  }
  int r = lcm_handle_timeout(as_lcm(lcm_), timeout_ms);
  if (r < 0) return -1;
  if (r == 0) return 0;
  int count = 1;
  // Drain what has already arrived, bounded so a flood cannot pin the caller forever.
  while (count < 1000 && lcm_get_fileno(as_lcm(lcm_)) >= 0 && (r = lcm_handle_timeout(as_lcm(lcm_), 0)) > 0)
    ++count;
  return r < 0 ? -1 : count;
}

// ---- InMemoryTransport -------------------------------------------------------------------------

bool InMemoryTransport::publish(std::string_view channel, std::span<const std::uint8_t> bytes) {
  if (fail_publish_.load()) return false;
  Message m{std::string(channel), std::vector<std::uint8_t>(bytes.begin(), bytes.end())};
  {
    std::lock_guard lock(mutex_);
    log_.push_back(m);
    queue_.push_back(std::move(m));
  }
  cv_.notify_all();
  return true;
}

void InMemoryTransport::subscribe(std::string_view channel, RawHandler handler) {
  std::lock_guard lock(mutex_);
  handlers_.emplace_back(std::string(channel), std::move(handler));
}

int InMemoryTransport::handle(int timeout_ms) {
  std::deque<Message> batch;
  std::vector<std::pair<std::string, RawHandler>> handlers;
  {
    std::unique_lock lock(mutex_);
    if (queue_.empty() && timeout_ms > 0) {
      cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [this] { return !queue_.empty(); });
    }
    batch.swap(queue_);
    handlers = handlers_;  // handlers run unlocked so they may publish
  }
  for (const auto& m : batch) {
    for (const auto& [channel, handler] : handlers) {
      if (channel == m.channel) dispatch(handler, m.channel, m.bytes);
    }
  }
  return static_cast<int>(batch.size());
}

std::vector<InMemoryTransport::Message> InMemoryTransport::published() const {
  std::lock_guard lock(mutex_);
  return log_;
}

}  // namespace exc::lcm
