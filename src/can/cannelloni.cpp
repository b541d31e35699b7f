// cannelloni UDP backend and its wire format (see the header for the layout).
#include "exc/can/cannelloni.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <netdb.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

#include "clock.hpp"

namespace exc::can {
namespace {

constexpr std::uint8_t kFdFlag = 0x80;
constexpr std::size_t kFdMaxLen = 64;

std::uint32_t get_be32(const std::uint8_t* p) noexcept {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
}
void put_be32(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

std::uint16_t parse_port(std::string_view s, std::string_view what, bool allow_zero) {
  unsigned v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size() || v > 65535 || (v == 0 && !allow_zero)) {
    throw std::invalid_argument(std::string(what) + " '" + std::string(s) +
                                "' is not a port number 1..65535" + (allow_zero ? " (or 0)" : ""));
  }
  return static_cast<std::uint16_t>(v);
}

/// HOST must be a dotted-quad IPv4 address (four decimal parts 0..255, as inet_pton reads it) or
/// a host name (RFC 1123 labels of letters, digits and '-', the last one starting with a letter).
/// getaddrinfo() would take "999999" as the address 0.15.66.63, "10.1" as 10.0.0.1 and
/// "0x7f000001" as 127.0.0.1 (inet_aton's legacy forms): a mistyped port read as an address.
void check_host(std::string_view host) {
  const std::string h(host);
  in_addr a{};
  if (::inet_pton(AF_INET, h.c_str(), &a) == 1) return;
  const auto bad = [&](const std::string& why) { throw std::invalid_argument("host '" + h + "' " + why); };
  if (h.size() > 253) bad("is longer than 253 characters");
  const bool numeric = h.find_first_not_of("0123456789.") == std::string::npos;
  if (numeric) bad("is not an IPv4 address a.b.c.d with each part 0..255");
  std::size_t start = 0;
  std::string_view last;
  for (;;) {
    const std::size_t dot = h.find('.', start);
    const std::string_view label =
        std::string_view(h).substr(start, dot == std::string::npos ? dot : dot - start);
    if (label.empty() || label.size() > 63) bad("has an empty or over-long (> 63) name label");
    for (const char c : label) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
      if (!ok) bad("is neither an IPv4 address nor a host name (letters, digits, '-' and '.')");
    }
    if (label.front() == '-' || label.back() == '-') bad("has a name label starting or ending with '-'");
    last = label;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  const char c0 = last.front();
  if (!((c0 >= 'a' && c0 <= 'z') || (c0 >= 'A' && c0 <= 'Z')))
    bad("is not an IPv4 address a.b.c.d, and a host name's last label starts with a letter");
}

}  // namespace

const char* to_string(CannelloniError e) noexcept {
  switch (e) {
    case CannelloniError::kOk:
      return "ok";
    case CannelloniError::kTooShort:
      return "datagram shorter than the 5-byte header";
    case CannelloniError::kBadVersion:
      return "unsupported cannelloni version";
    case CannelloniError::kBadOpcode:
      return "not a DATA packet";
    case CannelloniError::kTruncated:
      return "frame truncated";
    case CannelloniError::kBadLength:
      return "frame length out of range";
    case CannelloniError::kTrailingBytes:
      return "bytes after the last frame";
    case CannelloniError::kTooManyFrames:
      return "more frames than the receive buffer holds";
  }
  return "unknown cannelloni error";
}

CannelloniPacket parse_cannelloni(std::span<const std::uint8_t> d, std::span<CanFrame> out) noexcept {
  CannelloniPacket r;
  if (d.size() < kCannelloniHeaderSize) {
    r.error = CannelloniError::kTooShort;
    return r;
  }
  if (d[0] != kCannelloniVersion) {
    r.error = CannelloniError::kBadVersion;
    return r;
  }
  if (d[1] != kCannelloniOpData) {
    r.error = CannelloniError::kBadOpcode;
    r.error_offset = 1;
    return r;
  }
  r.sequence = d[2];
  r.count = static_cast<std::uint16_t>(d[3] << 8 | d[4]);
  std::size_t pos = kCannelloniHeaderSize;
  const auto fail = [&](CannelloniError e) {
    r.error = e;
    r.error_offset = pos;
    return r;
  };
  for (std::size_t i = 0; i < r.count; ++i) {
    if (d.size() - pos < 5) return fail(CannelloniError::kTruncated);
    const std::uint32_t can_id = get_be32(&d[pos]);
    const std::uint8_t len_byte = d[pos + 4];
    const bool fd = (len_byte & kFdFlag) != 0;
    const std::size_t len = len_byte & ~kFdFlag;
    const std::size_t frame_start = pos;
    pos += 5;
    if (fd) {
      if (len > kFdMaxLen) return fail(CannelloniError::kBadLength);
      if (d.size() - pos < 1 + len) return fail(CannelloniError::kTruncated);
      pos += 1 + len;  // flags byte and data: CanFrame cannot carry FD payloads
      ++r.skipped_fd;
      continue;
    }
    if (len > CAN_MAX_DLEN) {
      pos = frame_start + 4;
      return fail(CannelloniError::kBadLength);
    }
    // As in cannelloni: remote frames carry a length but no data bytes on the wire.
    const bool remote = (can_id & CAN_RTR_FLAG) != 0 && (can_id & CAN_ERR_FLAG) == 0;
    const std::size_t wire_len = remote ? 0 : len;
    if (d.size() - pos < wire_len) return fail(CannelloniError::kTruncated);
    if (r.frames == out.size()) return fail(CannelloniError::kTooManyFrames);
    CanFrame& f = out[r.frames];
    f = CanFrame{};
    f.error = (can_id & CAN_ERR_FLAG) != 0;
    f.extended = !f.error && (can_id & CAN_EFF_FLAG) != 0;
    f.remote = remote;
    f.id = f.error ? can_id & CAN_ERR_MASK : can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    f.len = static_cast<std::uint8_t>(len);
    std::copy_n(d.begin() + static_cast<std::ptrdiff_t>(pos), wire_len, f.data.begin());
    pos += wire_len;
    ++r.frames;
  }
  if (pos != d.size()) return fail(CannelloniError::kTrailingBytes);
  return r;
}

std::size_t encode_cannelloni(std::span<const CanFrame> frames, std::uint8_t seq,
                              std::span<std::uint8_t> out) noexcept {
  if (frames.size() > 0xFFFF || out.size() < kCannelloniHeaderSize) return 0;
  out[0] = kCannelloniVersion;
  out[1] = kCannelloniOpData;
  out[2] = seq;
  out[3] = static_cast<std::uint8_t>(frames.size() >> 8);
  out[4] = static_cast<std::uint8_t>(frames.size());
  std::size_t pos = kCannelloniHeaderSize;
  for (const CanFrame& f : frames) {
    const std::uint32_t max_id = f.error ? CAN_ERR_MASK : (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    if (f.len > CAN_MAX_DLEN || f.id > max_id) return 0;
    std::uint32_t can_id = f.id;
    if (f.error) {
      can_id |= CAN_ERR_FLAG;
    } else {
      if (f.extended) can_id |= CAN_EFF_FLAG;
      if (f.remote) can_id |= CAN_RTR_FLAG;
    }
    const std::size_t wire_len = (f.remote && !f.error) ? 0 : f.len;
    if (out.size() - pos < 5 + wire_len) return 0;
    put_be32(&out[pos], can_id);
    out[pos + 4] = f.len;
    std::copy_n(f.data.begin(), wire_len, out.begin() + static_cast<std::ptrdiff_t>(pos + 5));
    pos += 5 + wire_len;
  }
  return pos;
}

CannelloniEndpoint parse_cannelloni_endpoint(std::string_view spec) {
  // HOST:PORT[:LOCAL_PORT]; HOST is IPv4 or a name (IPv6 literals would need brackets: not used).
  CannelloniEndpoint ep;
  const auto c1 = spec.find(':');
  if (c1 == std::string_view::npos || c1 == 0) {
    throw std::invalid_argument("expected HOST:PORT[:LOCAL_PORT], got '" + std::string(spec) + "'");
  }
  ep.host = std::string(spec.substr(0, c1));
  check_host(ep.host);
  const std::string_view rest = spec.substr(c1 + 1);
  const auto c2 = rest.find(':');
  ep.remote_port = parse_port(rest.substr(0, c2), "remote port", false);
  ep.local_port =
      c2 == std::string_view::npos ? ep.remote_port : parse_port(rest.substr(c2 + 1), "local port", true);
  return ep;
}

CannelloniBus::CannelloniBus(const CannelloniEndpoint& ep, std::span<const std::uint32_t> rx_ids)
    : name_("cannelloni:" + ep.host + ":" + std::to_string(ep.remote_port) + ":" +
            std::to_string(ep.local_port)),
      rx_ids_(rx_ids.begin(), rx_ids.end()) {
  std::sort(rx_ids_.begin(), rx_ids_.end());
  try {
    check_host(ep.host);  // an endpoint built in code gets the URL's rule too
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(name_ + ": " + e.what());
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  // An address is taken only in the strict dotted-quad form (check_host); a name is resolved.
  in_addr numeric{};
  if (::inet_pton(AF_INET, ep.host.c_str(), &numeric) == 1) hints.ai_flags = AI_NUMERICHOST;
  addrinfo* res = nullptr;
  if (const int rc = ::getaddrinfo(ep.host.c_str(), nullptr, &hints, &res); rc != 0 || res == nullptr) {
    throw std::runtime_error(name_ + ": cannot resolve host '" + ep.host + "': " + ::gai_strerror(rc));
  }
  std::memcpy(&remote_, res->ai_addr, sizeof remote_);
  ::freeaddrinfo(res);
  remote_.sin_port = htons(ep.remote_port);

  const auto fail = [&](const char* what) {
    const int err = errno;
    if (fd_ >= 0) ::close(fd_);
    throw std::runtime_error(name_ + ": " + what + ": " + std::strerror(err));
  };
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket(AF_INET, SOCK_DGRAM)");
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_port = htons(ep.local_port);
  const bool loopback = (ntohl(remote_.sin_addr.s_addr) >> 24) == 127;
  local.sin_addr.s_addr = htonl(loopback ? INADDR_LOOPBACK : INADDR_ANY);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) < 0) fail("bind");
  socklen_t len = sizeof local;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &len) < 0) fail("getsockname");
  local_port_ = ntohs(local.sin_port);
  const int on = 1;
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) fail("setsockopt(SO_TIMESTAMPNS)");
}

CannelloniBus::~CannelloniBus() {
  if (fd_ >= 0) ::close(fd_);
}

IoStatus CannelloniBus::send(const CanFrame& frame) noexcept {
  std::array<std::uint8_t, kCannelloniHeaderSize + 5 + 8> buf{};
  const std::size_t n = encode_cannelloni(std::span(&frame, 1), tx_seq_, buf);
  if (n == 0) {
    ++stats_.tx_errors;
    return IoStatus::kError;
  }
  const ssize_t w = ::sendto(fd_, buf.data(), n, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&remote_), sizeof remote_);
  if (w == static_cast<ssize_t>(n)) {
    ++tx_seq_;  // wraps mod 256 like cannelloni's
    ++stats_.tx_frames;
    return IoStatus::kOk;
  }
  if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    ++stats_.tx_dropped;
    return IoStatus::kWouldBlock;
  }
  // ECONNREFUSED (ICMP port unreachable from an earlier datagram) just means nobody listens yet:
  // UDP is connectionless, so it is an error for this frame, not a closed bus.
  ++stats_.tx_errors;
  return IoStatus::kError;
}

bool CannelloniBus::accepted(const CanFrame& f) const noexcept {
  if (f.error || rx_ids_.empty()) return true;
  return f.extended && std::binary_search(rx_ids_.begin(), rx_ids_.end(), f.id);
}

CannelloniBus::ReadResult CannelloniBus::read_datagram() noexcept {
  std::array<std::uint8_t, kCannelloniMaxDatagram + 1> buf{};  // +1 detects oversize datagrams
  sockaddr_in from{};
  iovec iov{buf.data(), buf.size()};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec))> control{};
  msghdr msg{};
  msg.msg_name = &from;
  msg.msg_namelen = sizeof from;
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control.data();
  msg.msg_controllen = control.size();
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return ReadResult::kEmpty;
    if (errno == ECONNREFUSED) return ReadResult::kEmpty;  // ICMP from our own earlier send
    ++stats_.rx_errors;
    return ReadResult::kError;
  }
  // The kernel's arrival stamp (SO_TIMESTAMPNS), not the time we got round to reading: the
  // estimator judges staleness and velocity on when frames arrived.
  std::int64_t now = detail::monotonic_ns();
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS &&
        c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      now =
          detail::realtime_to_monotonic_ns(static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec);
    }
  }
  if (from.sin_addr.s_addr != remote_.sin_addr.s_addr || from.sin_port != remote_.sin_port) {
    ++stats_.rx_errors;  // not our peer: never let a stray sender inject frames
    return ReadResult::kGot;
  }
  const CannelloniPacket p =
      parse_cannelloni(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), pending_);
  if (p.error != CannelloniError::kOk) {
    ++stats_.rx_errors;
    return ReadResult::kGot;
  }
  // A jump of half the sequence space or more is not 200 losses but a restarted peer or a late
  // datagram: resynchronise without counting. Frames are delivered either way (the alive
  // counters inside the frames judge freshness).
  const auto gap = static_cast<std::uint8_t>(p.sequence - static_cast<std::uint8_t>(last_rx_seq_ + 1));
  if (have_rx_seq_ && gap < 128) stats_.rx_dropped += gap;
  have_rx_seq_ = true;
  last_rx_seq_ = p.sequence;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < p.frames; ++i) {
    CanFrame& f = pending_[i];
    if (!accepted(f)) continue;
    f.timestamp_ns = now;
    if (f.error) {
      ++stats_.error_frames;
      state_ = next_bus_state(state_, f);
    } else {
      ++stats_.rx_frames;
    }
    pending_[kept++] = f;
  }
  pending_head_ = 0;
  pending_count_ = kept;
  return ReadResult::kGot;
}

namespace {
constexpr int kMaxEmptyDatagramsPerReceive = 64;
}  // namespace

IoStatus CannelloniBus::receive(CanFrame& frame, std::int64_t timeout_ns) noexcept {
  const std::int64_t deadline = timeout_ns > 0 ? detail::monotonic_ns() + timeout_ns : 0;
  // Datagrams that carry no frame for us (another sender, all filtered) are read and dropped; a
  // bounded number per call, so a flood on the port cannot hold the caller's thread.
  int empty_datagrams = 0;
  for (;;) {
    if (pending_count_ > 0) {
      frame = pending_[pending_head_++];
      --pending_count_;
      return IoStatus::kOk;
    }
    const ReadResult r = read_datagram();
    if (r == ReadResult::kError) return IoStatus::kError;
    if (r == ReadResult::kGot) {
      if (++empty_datagrams >= kMaxEmptyDatagramsPerReceive) return IoStatus::kTimeout;
      continue;
    }
    const IoStatus w = detail::wait_for_more(fd_, timeout_ns, deadline);
    if (w == IoStatus::kError) ++stats_.rx_errors;
    if (w != IoStatus::kOk) return w;
  }
}

std::unique_ptr<CanBus> open_cannelloni(std::string_view spec, std::span<const std::uint32_t> rx_ids) {
  CannelloniEndpoint ep;
  try {
    ep = parse_cannelloni_endpoint(spec);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("CAN bus URL 'cannelloni:" + std::string(spec) + "': " + e.what());
  }
  return std::make_unique<CannelloniBus>(ep, rx_ids);
}

}  // namespace exc::can
