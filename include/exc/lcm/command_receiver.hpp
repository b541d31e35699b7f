// CommandReceiver: the thread that takes commands off LCM and hands them to the 100 Hz loop.
//
// Its thread pumps Transport::handle(), decodes EXC_TELEOP / EXC_TASK, passes them through a
// CommandGate (auth.hpp, command_gate.hpp), stamps the local receive time from an injectable
// clock (CLOCK_MONOTONIC ns by default) and posts accepted commands to two wait-free mailboxes:
// the newest teleop sample (older ones are superseded) and a FIFO of task commands (none lost
// unless kTaskQueueCapacity are pending; overflow is counted).
//
// Answers (command_reply_t.lcm, EXC_REPLY): the receiver thread signs and publishes the answer to
// every validly signed command, with the key of the station it answers: the gate's refusals at
// once; an accepted teleop sample at once, then rate-limited per client (one answer per quarter
// of the teleop timeout unless the result changes); an accepted task command when the loop has
// handed back its verdict (post_verdict: accepted, or refused by the supervisor / task layer with
// the reason), or at once as RESULT_QUEUE_FULL if the loop's queue is full. What is not validly
// signed (no MAC, a bad MAC, a client without a key, undecodable bytes) gets no answer.
//
// Loop side: try_read() and post_verdict() are wait-free, lock-free and allocation-free, and
// never throw. Exactly one thread (the loop) may call them.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_gate.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/lcm/realtime_buffer.hpp"
#include "exc/lcm/transport.hpp"

namespace exc::lcm {

/// Nanosecond clock; must be callable from the receiver thread.
using NanoClock = std::function<std::int64_t()>;
/// CLOCK_MONOTONIC in nanoseconds.
std::int64_t monotonic_now_ns() noexcept;

struct ReceiverConfig {
  std::string teleop_channel = kTeleopChannel;
  std::string task_channel = kTaskChannel;
  std::string reply_channel = kReplyChannel;
  /// Teleop answers per client at most this often unless the result changes; 0 = a quarter of
  /// gate.max_age_ns (50 ms at the shipped teleop timeout), so a station's echoed daemon time
  /// stays well inside the age the gate allows [ns].
  std::int64_t teleop_reply_period_ns = 0;
  int handle_timeout_ms = 20;  ///< how long one handle() may wait; bounds stop() latency [ms]
  GateConfig gate;
  /// Key file or directory the keys came from; if set, the receiver thread re-reads it every
  /// key_reload_period_ns, so removing a station's key file revokes it without a restart. A
  /// path that no longer loads leaves no key at all (fail closed: every command is refused).
  std::string key_path;
  std::int64_t key_reload_period_ns = 2'000'000'000;
};

struct ReceiverCounts {
  GateCounts gate;                         ///< accepted / dropped per reason (decode failures = malformed)
  std::uint64_t task_queue_full = 0;       ///< accepted tasks lost because the loop did not drain them
  std::uint64_t transport_errors = 0;      ///< handle() returned an error
  std::uint64_t key_reload_failures = 0;   ///< re-reads of key_path that failed (then no key is valid)
  std::int64_t receive_buffer_drops = -1;  ///< Transport::receive_drops(): kernel drops, -1 unknown
  std::uint64_t replies_sent = 0;          ///< answers published on EXC_REPLY
  std::uint64_t replies_failed = 0;        ///< answers the transport refused
  std::uint64_t verdicts_lost = 0;         ///< loop verdicts that found the hand-back queue full
};

class CommandReceiver {
 public:
  static constexpr std::size_t kTaskQueueCapacity = 16;

  /// Subscribes to the command channels on transport (which must outlive this object; once this
  /// object is destroyed its subscriptions stay registered but ignore everything).
  CommandReceiver(Transport& transport, const Key& key, ReceiverConfig config = {},
                  NanoClock clock = monotonic_now_ns);
  /// Same with a key ring (per-client keys, auth.hpp).
  CommandReceiver(Transport& transport, KeyRing keys, ReceiverConfig config = {},
                  NanoClock clock = monotonic_now_ns);
  ~CommandReceiver();
  CommandReceiver(const CommandReceiver&) = delete;
  CommandReceiver& operator=(const CommandReceiver&) = delete;

  /// Starts the receiver thread (which then owns transport.handle()).
  void start();
  /// Stops and joins it (within about handle_timeout_ms). Idempotent.
  void stop();
  /// Without start(): pumps the transport once on the calling thread (deterministic tests), and
  /// answers the verdicts posted so far before and after.
  int poll(int timeout_ms);
  /// Re-reads config.key_path now (the thread does it periodically). Not while the thread runs.
  /// Returns false (and refuses every command from now on) if it no longer loads.
  bool reload_keys();

  // ---- loop side: wait-free, no allocation, no exceptions ----
  /// Newest accepted teleop sample since the last call; false if none arrived.
  bool try_read(TeleopCommand& out) noexcept { return teleop_.try_read(out); }
  /// Oldest accepted, not yet read task command; false if none pending.
  bool try_read(TaskCommand& out) noexcept { return tasks_.try_pop(out); }
  /// Hands the loop's verdict on a task command it read back to the receiver thread, which
  /// answers the station. False (counted) if kTaskQueueCapacity verdicts are still pending.
  bool post_verdict(const CommandVerdict& v) noexcept {
    if (verdicts_.try_push(v)) return true;
    verdicts_lost_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  /// Without start(): answers the verdicts posted so far on the calling thread (tests).
  void answer_verdicts();

  /// The newest daemon time published in EXC_STATE (wait-free; the loop side calls it) [ns].
  void note_daemon_time(std::int64_t daemon_time_ns) noexcept { gate_.note_daemon_time(daemon_time_ns); }
  /// The session id commands must carry (published in EXC_STATE).
  [[nodiscard]] std::int64_t session_id() const noexcept { return gate_.session_id(); }

  /// Counters; readable from any thread.
  [[nodiscard]] ReceiverCounts counts() const noexcept;

 private:
  void on_teleop(std::string_view channel, std::span<const std::uint8_t> bytes);
  void on_task(std::string_view channel, std::span<const std::uint8_t> bytes);
  void run();
  /// Signs and publishes one answer (receiver thread). daemon_time_ns / session from the gate.
  void reply(std::string_view channel, std::string_view client, std::int64_t seq, std::int8_t kind,
             ReplyResult result, std::string_view reason);
  /// Teleop answers: whether this one goes out now (rate rule above), noting it if so.
  bool teleop_reply_due(std::string_view client, ReplyResult result, std::int64_t now_ns);

  Transport& transport_;
  ReceiverConfig config_;
  NanoClock clock_;
  CommandGate gate_;
  LatestValue<TeleopCommand> teleop_;
  SpscQueue<TaskCommand, kTaskQueueCapacity> tasks_;
  SpscQueue<CommandVerdict, kTaskQueueCapacity> verdicts_;
  struct TeleopReplyState {
    std::string client;
    std::int64_t last_ns = 0;
    ReplyResult last = ReplyResult::kAccepted;
  };
  std::vector<TeleopReplyState> teleop_replies_;  // receiver thread only; bounded (kMaxReplyClients)
  std::atomic<std::uint64_t> replies_sent_{0}, replies_failed_{0}, verdicts_lost_{0};
  std::atomic<std::uint64_t> task_queue_full_{0};
  std::atomic<std::uint64_t> transport_errors_{0};
  std::atomic<std::uint64_t> key_reload_failures_{0};
  std::atomic<bool> running_{false};
  std::shared_ptr<std::atomic<bool>> alive_ = std::make_shared<std::atomic<bool>>(true);
  std::thread thread_;
};

}  // namespace exc::lcm
