// CommandGate: decides which received commands reach the control loop (docs/OVERVIEW.md "LCM").
//
// A command is accepted only if, in this order:
//  1. it is signed (auth = AUTH_HMAC_SHA512_256)                        else kUnsigned
//  2. the key ring has a key for its client_id (per-client keys)        else kUnknownClient
//  3. its MAC verifies, over the bytes as received, with that key, for
//     the channel it came on (auth.hpp)                                 else kBadMac
//  4. it names this daemon's session id (random per start)              else kWrongSession
//  5. the daemon time it echoes is not ahead of the newest one the
//     daemon published and at most max_age_ns behind it                 else kStale
//  6. every field is well-formed (messages.hpp)                         else kMalformed
//  7. its seq is at most kMaxSeqLeadUs above the daemon time in us      else kSeqJump
//  8. its seq is greater than the last seq accepted from that client on that channel
//                                       else kReplayed (equal) / kOutOfOrder (smaller)
//  9. the control rule allows it                                        else kNotController
// Steps 4-5 make a command worthless once the daemon restarted (replay of a recording) or once it
// is older than the teleop timeout in the daemon's own clock (a held-back command), without any
// clock shared between client and daemon: the client echoes the newest EXC_STATE.time_ns it heard.
// Step 7 bounds how far one authentic message can push a client's seq (a client seeding its seq
// from the daemon time it heard, as exc-teleop does, is always within it).
// Control: at most one client holds control. KIND_ENABLE takes it (if free, expired, or already
// held by the sender); KIND_DISABLE from the holder releases it. Control also lapses after
// control_timeout_ns without an accepted command from the holder. Teleop, dig, grade,
// trajectory, calibration sweep and KIND_RESUME need control. KIND_DISABLE, KIND_CANCEL and
// KIND_PAUSE from any authenticated client are accepted as stops (a stop must never be refused)
// but do not change who holds control. Every
// change of holder (take-over after a lapse, release) increments control_epoch, which accepted
// commands carry to the loop: the supervisor disengages when it changes (hand-over rule).
// Step 8 records the seq of every authentic, well-formed command, even one refused at step 9, so
// it cannot be replayed later. A fixed table of kMaxClients is kept; when it is full, the entry
// idle longest is evicted if everything it could still replay is stale by step 5 (its newest
// echoed daemon time is more than max_age_ns old); otherwise the new client is kTooManyClients.
//
// Not thread-safe: one thread (the CommandReceiver's) calls check_*. The counters and
// note_daemon_time() may be used from any thread (atomics; note_daemon_time is wait-free and is
// what the loop side calls). check_* allocate (MAC input): never call them from the 100 Hz loop.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <tuple>

#include "exc/lcm/auth.hpp"
#include "exc/lcm/messages.hpp"

namespace exc::lcm {

enum class DropReason : std::uint8_t {
  kMalformed = 0,   ///< undecodable bytes, or a field out of range
  kUnsigned,        ///< no MAC
  kBadMac,          ///< MAC does not verify (wrong key, tampered, other channel)
  kUnknownClient,   ///< per-client keys: no key for this client id (unknown or revoked)
  kWrongSession,    ///< signed for another daemon session (a replay after a restart)
  kStale,           ///< echoed daemon time older than max_age_ns, or newer than published
  kReplayed,        ///< seq equal to the last accepted one from that client
  kOutOfOrder,      ///< seq smaller than the last accepted one (stale)
  kSeqJump,         ///< seq more than kMaxSeqLeadUs above the daemon time in microseconds
  kNotController,   ///< another client holds control, or nobody does and this needs it
  kTooManyClients,  ///< client table full of clients whose commands are not all stale yet
  kCount
};
inline constexpr std::size_t kDropReasonCount = static_cast<std::size_t>(DropReason::kCount);
static_assert(kDropReasonCount == std::tuple_size_v<decltype(ArmStateSnapshot::dropped_by_reason)>,
              "arm_state_t has one dropped_* field per reason (messages.cpp maps them in this order)");
[[nodiscard]] const char* to_string(DropReason reason) noexcept;

struct GateConfig {
  /// Control lapses after this long without an accepted command from the holder [ns].
  std::int64_t control_timeout_ns = 5'000'000'000;
  /// A command whose echoed daemon time is older than this is stale: the teleop timeout [ns].
  std::int64_t max_age_ns = 200'000'000;
  /// This daemon run's session id; 0 = draw a random non-zero one (libsodium CSPRNG).
  std::int64_t session_id = 0;
};

/// Plain copy of the gate's counters.
struct GateCounts {
  std::uint64_t accepted_teleop = 0;
  std::uint64_t accepted_task = 0;
  std::array<std::uint64_t, kDropReasonCount> dropped{};
  /// Teleop samples lost on the way: gaps between consecutive authentic samples of a client
  /// (stations number them contiguously), not counting a new stream's jump (count_teleop_loss).
  std::uint64_t lost_teleop = 0;
  /// Drops that tell of trouble (floods, replays, forgeries, lost keys): every reason but
  /// kNotController, which is an authentic station that is simply not in control (an idle
  /// station streaming before its enable, a second station watching).
  [[nodiscard]] std::uint64_t dropped_abnormal() const noexcept {
    return dropped_total() - of(DropReason::kNotController);
  }
  [[nodiscard]] std::uint64_t dropped_total() const noexcept;
  [[nodiscard]] std::uint64_t of(DropReason r) const noexcept { return dropped[static_cast<std::size_t>(r)]; }
};

class CommandGate {
 public:
  static constexpr std::size_t kMaxClients = 16;
  /// Largest lead of a seq over the daemon time in microseconds (a minute's worth) [us].
  static constexpr std::int64_t kMaxSeqLeadUs = 60'000'000;
  /// Loss count: the fastest teleop stream expected (exc-teleop: 50 Hz at most) [Hz], and the gap
  /// always taken as a loss whatever the time since the previous sample [samples].
  static constexpr std::int64_t kMaxTeleopRateHz = 100;
  static constexpr std::int64_t kLossSlack = 16;

  /// One shared key for every client.
  explicit CommandGate(const Key& key, GateConfig config = {});
  /// Keys per client (or shared), see auth.hpp KeyRing.
  explicit CommandGate(KeyRing keys, GateConfig config = {});

  /// Judges a teleop command received on channel at local time now_ns: bytes as received, msg
  /// their decoding. On acceptance fills out (receive_time_ns = now_ns) and returns nullopt;
  /// otherwise returns why it dropped.
  std::optional<DropReason> check_teleop(std::string_view channel, std::span<const std::uint8_t> bytes,
                                         const exc::teleop_cmd_t& msg, std::int64_t now_ns,
                                         TeleopCommand& out);
  /// Same for task commands; also applies the control rule of the header comment.
  std::optional<DropReason> check_task(std::string_view channel, std::span<const std::uint8_t> bytes,
                                       const exc::task_cmd_t& msg, std::int64_t now_ns, TaskCommand& out);
  /// Convenience for tests: as above over msg's own encoding.
  std::optional<DropReason> check_teleop(std::string_view channel, const exc::teleop_cmd_t& msg,
                                         std::int64_t now_ns, TeleopCommand& out);
  std::optional<DropReason> check_task(std::string_view channel, const exc::task_cmd_t& msg,
                                       std::int64_t now_ns, TaskCommand& out);

  /// The newest daemon time published in EXC_STATE (loop side: wait-free, noexcept) [ns].
  void note_daemon_time(std::int64_t daemon_time_ns) noexcept {
    daemon_time_ns_.store(daemon_time_ns, std::memory_order_release);
  }
  [[nodiscard]] std::int64_t session_id() const noexcept { return config_.session_id; }
  /// The newest daemon time noted (what commands must echo) [ns].
  [[nodiscard]] std::int64_t daemon_time_ns() const noexcept {
    return daemon_time_ns_.load(std::memory_order_acquire);
  }
  [[nodiscard]] const GateConfig& config() const noexcept { return config_; }
  /// The key an answer to client_id is signed with (its own, or the shared one); nullptr if none.
  /// Receiver thread only (as check_*).
  [[nodiscard]] const Key* key_for(std::string_view client_id) const noexcept {
    return keys_.find(client_id);
  }
  /// Replaces the keys (a re-read key directory: a removed station is refused from now on).
  void set_keys(KeyRing keys) { keys_ = std::move(keys); }
  /// Counts bytes that did not decode as the channel's type.
  void count_malformed() noexcept { bump(DropReason::kMalformed); }

  /// Client holding control at now_ns (nullopt if none or lapsed).
  [[nodiscard]] std::optional<ClientId> controller(std::int64_t now_ns) const noexcept;
  [[nodiscard]] GateCounts counts() const noexcept;

 private:
  struct Client {
    ClientId id;
    std::int64_t last_teleop_seq = 0;
    std::int64_t last_task_seq = 0;
    std::int64_t last_daemon_time_ns = 0;  ///< newest daemon time its recorded commands echoed
    std::int64_t auth_teleop_seq = 0;      ///< seq of its last authentic teleop sample (loss count)
    std::int64_t auth_teleop_ns = 0;       ///< its receive time
  };
  void count_teleop_loss(const exc::teleop_cmd_t& msg, std::int64_t now_ns) noexcept;
  template <class Msg, class Out>
  std::optional<DropReason> admit(std::string_view channel, std::span<const std::uint8_t> bytes,
                                  const Msg& msg, Out& out, std::int64_t Client::*last_seq,
                                  const char* (*translate)(const Msg&, Out&) noexcept);
  Client* find_or_add(const ClientId& id, std::int64_t daemon_now_ns) noexcept;
  void set_controller(const ClientId& id, std::int64_t now_ns) noexcept;
  void bump(DropReason r) noexcept {
    dropped_[static_cast<std::size_t>(r)].fetch_add(1, std::memory_order_relaxed);
  }
  [[nodiscard]] bool holds_control(const ClientId& id, std::int64_t now_ns) const noexcept;

  KeyRing keys_;
  GateConfig config_;
  std::atomic<std::int64_t> daemon_time_ns_{0};
  std::uint32_t control_epoch_ = 0;
  std::array<Client, kMaxClients> clients_{};
  std::size_t client_count_ = 0;
  std::optional<ClientId> controller_;
  std::int64_t controller_last_ns_ = 0;
  std::atomic<std::uint64_t> accepted_teleop_{0};
  std::atomic<std::uint64_t> accepted_task_{0};
  std::array<std::atomic<std::uint64_t>, kDropReasonCount> dropped_{};
  std::atomic<std::uint64_t> lost_teleop_{0};
};

}  // namespace exc::lcm
