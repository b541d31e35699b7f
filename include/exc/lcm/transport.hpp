// Byte-level message transport with an interface that tests can mock (after Drake's
// DrakeLcmInterface), plus typed publish/subscribe helpers for the lcm-gen generated types.
//
// Implementations:
//  - LcmTransport: lcm::LCM over any LCM URL (udpm://..., memq://). With memq:// publisher and
//    subscriber must share the one LcmTransport object (the queue lives in the lcm_t instance).
//  - InMemoryTransport: a deterministic in-process bus for unit tests; publish() queues, handle()
//    delivers in publish order; sent messages are recorded for inspection.
//
// Threading: publish() may be called from any thread, also while another thread is inside
// handle(). subscribe() must not race with handle(). Handlers run inside handle(), on the calling
// thread. Nothing here is real-time safe: the 100 Hz loop talks to these only through
// StatePublisher / CommandReceiver (exc/lcm/state_publisher.hpp, command_receiver.hpp).
//
// Handlers never throw out of handle(): an exception escaping a handler is caught and counted
// (handler_exceptions()); typed helpers count decode failures per subscription.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "exc/lcm/wire_check.hpp"

namespace exc::lcm {

/// Receives one message: the channel it came on and its encoded bytes (valid during the call).
using RawHandler = std::function<void(std::string_view channel, std::span<const std::uint8_t> bytes)>;

class Transport {
 public:
  virtual ~Transport() = default;

  /// Sends bytes on channel. Returns false if the transport refused (no exception).
  virtual bool publish(std::string_view channel, std::span<const std::uint8_t> bytes) = 0;

  /// Calls handler for every message on channel (an exact channel name, not a pattern).
  virtual void subscribe(std::string_view channel, RawHandler handler) = 0;

  /// Waits up to timeout_ms (0 = poll) for messages and dispatches every message available.
  /// Returns the number of messages dispatched (0 on timeout), or -1 on a transport error.
  virtual int handle(int timeout_ms) = 0;

  /// Datagrams the kernel dropped before they reached us (receive buffer full), -1 if unknown,
  /// as of the last refresh_receive_drops(). Wait-free (an atomic load): the loop side may call it.
  [[nodiscard]] virtual std::int64_t receive_drops() const noexcept { return -1; }
  /// Re-reads the kernel's drop counter (file I/O, allocates: the receiver thread, ~1 Hz).
  virtual void refresh_receive_drops() {}

  /// Exceptions thrown by handlers and swallowed by handle().
  [[nodiscard]] std::uint64_t handler_exceptions() const noexcept {
    return handler_exceptions_.load(std::memory_order_relaxed);
  }

 protected:
  /// Runs handler, catching and counting anything it throws.
  void dispatch(const RawHandler& handler, std::string_view channel,
                std::span<const std::uint8_t> bytes) noexcept;

 private:
  std::atomic<std::uint64_t> handler_exceptions_{0};
};

/// Transport over liblcm. Construction throws std::runtime_error naming the URL if LCM cannot be
/// initialised or the provider has no descriptor to wait on (tcpq:// with no server listening:
/// liblcm itself would abort in FD_SET(-1)) (start-up only). handle() returns -1, after waiting
/// its timeout, while the provider has no descriptor. A udpm:// URL without recv_buf_size gets
/// recv_buf_size=kUdpmReceiveBuffer: the kernel default (~200 kB) holds well under a second of
/// EXC_STATE plus a command flood, and liblcm warns about it.
inline constexpr int kUdpmReceiveBuffer = 4 * 1024 * 1024;  // [bytes]
/// url with recv_buf_size=kUdpmReceiveBuffer added if it is udpm:// and names none.
std::string with_receive_buffer(const std::string& url);

/// Checks an LCM URL before liblcm sees it, with the rules of the providers this tree uses:
///   udpm://GROUP:PORT[?opts]  GROUP a dotted IPv4 multicast address (224.0.0.0 - 239.255.255.255),
///                             PORT 1..65535 (required: without one liblcm 1.3.1 hung in
///                             lcm_create); opts ttl=0..255, recv_buf_size=BYTES (> 0)
///   memq://                   no address, no options
///   file://PATH[?opts]        PATH not empty; opts mode=r|w|a, speed=NUMBER (>= 0),
///                             start_timestamp=INTEGER
///   tcpq://HOST:PORT          PORT 1..65535, no options
/// Options are key=value joined by '&', each key at most once. Returns "" if the URL is good,
/// else what is wrong with it (a sentence without the URL; the caller names the option).
/// Allocates (start-up code).
[[nodiscard]] std::string lcm_url_problem(const std::string& url);

class LcmTransport final : public Transport {
 public:
  explicit LcmTransport(const std::string& url);
  ~LcmTransport() override;
  LcmTransport(const LcmTransport&) = delete;
  LcmTransport& operator=(const LcmTransport&) = delete;

  bool publish(std::string_view channel, std::span<const std::uint8_t> bytes) override;
  void subscribe(std::string_view channel, RawHandler handler) override;
  int handle(int timeout_ms) override;

  [[nodiscard]] const std::string& url() const noexcept { return url_; }
  /// udpm://: the "drops" column of /proc/self/net/udp{,6} summed over this process's UDP
  /// sockets on the URL's port (the socket liblcm receives on); other providers: -1.
  [[nodiscard]] std::int64_t receive_drops() const noexcept override {
    return receive_drops_.load(std::memory_order_relaxed);
  }
  void refresh_receive_drops() override;

 private:
  struct Subscription;
  static void trampoline(const void* rbuf, const char* channel, void* user) noexcept;

  std::string url_;
  void* lcm_ = nullptr;  // lcm_t*, kept opaque so this header does not pull in lcm.h
  std::vector<std::unique_ptr<Subscription>> subscriptions_;
  std::atomic<std::int64_t> receive_drops_{-1};
};

/// Sum of the kernel's drop counters of this process's UDP sockets bound to port, from
/// /proc/self/net/udp and udp6; -1 if none is found or /proc is not readable.
std::int64_t udp_receive_drops(int port);

/// Deterministic in-process transport for unit tests.
class InMemoryTransport final : public Transport {
 public:
  struct Message {
    std::string channel;
    std::vector<std::uint8_t> bytes;
  };

  bool publish(std::string_view channel, std::span<const std::uint8_t> bytes) override;
  void subscribe(std::string_view channel, RawHandler handler) override;
  /// Delivers everything queued so far; waits (up to timeout_ms) only if the queue is empty.
  int handle(int timeout_ms) override;

  /// Every message ever published, in order (for assertions).
  [[nodiscard]] std::vector<Message> published() const;
  /// Makes the next publish() calls fail (to test error paths).
  void set_fail_publish(bool fail) noexcept { fail_publish_.store(fail); }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Message> queue_;
  std::vector<Message> log_;
  std::vector<std::pair<std::string, RawHandler>> handlers_;
  std::atomic<bool> fail_publish_{false};
};

/// Counters of one typed subscription (readable from any thread).
struct SubscriptionCounters {
  std::atomic<std::uint64_t> received{0};         ///< messages decoded and passed on
  std::atomic<std::uint64_t> decode_failures{0};  ///< bytes that were not a valid message
};

/// Encodes msg with its lcm-gen encode() and publishes it. Returns false if encoding or the
/// transport failed. Allocates (not for the loop).
template <class Msg>
bool publish_message(Transport& transport, std::string_view channel, const Msg& msg) {
  const int size = msg.getEncodedSize();
  if (size <= 0) return false;
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(size));
  if (msg.encode(buffer.data(), 0, size) != size) return false;
  return transport.publish(channel, buffer);
}

/// Decodes bytes into msg. Never throws: hostile lengths in variable-size fields are reported as
/// failure. For the received command types the lengths are checked before the generated decode()
/// runs (wire_check.hpp: it has undefined behaviour on some of them); the try also catches what
/// it throws from std::vector::resize on other types.
template <class Msg>
bool decode_message(std::span<const std::uint8_t> bytes, Msg& msg) noexcept {
  if (wire_error(bytes, &msg) != nullptr) return false;
  try {
    return msg.decode(bytes.data(), 0, static_cast<int>(bytes.size())) == static_cast<int>(bytes.size());
  } catch (...) {
    return false;
  }
}

/// Subscribes on_message to channel for messages of type Msg. Bytes that do not decode as Msg
/// (wrong type fingerprint, truncated, trailing bytes, hostile lengths) are counted and dropped.
template <class Msg>
std::shared_ptr<const SubscriptionCounters> subscribe_message(Transport& transport, std::string_view channel,
                                                              std::function<void(const Msg&)> on_message) {
  auto counters = std::make_shared<SubscriptionCounters>();
  transport.subscribe(channel, [counters, on_message = std::move(on_message)](
                                   std::string_view, std::span<const std::uint8_t> bytes) {
    Msg msg;
    if (!decode_message(bytes, msg)) {
      counters->decode_failures.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    counters->received.fetch_add(1, std::memory_order_relaxed);
    on_message(msg);
  });
  return counters;
}

}  // namespace exc::lcm
