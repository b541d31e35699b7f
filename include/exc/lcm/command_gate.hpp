// CommandGate: decides which received commands reach the control loop (DESIGN.md "LCM").
//
// A command is accepted only if, in this order:
//  1. it is signed (auth = AUTH_HMAC_SHA512_256)               else kUnsigned
//  2. its MAC verifies for the channel it came on (auth.hpp)   else kBadMac
//  3. every field is well-formed (messages.hpp)                else kMalformed
//  4. its seq is greater than the last seq accepted from that client on that channel
//                                       else kReplayed (equal) / kOutOfOrder (smaller)
//  5. the control rule allows it                               else kNotController
// Control: at most one client holds control. KIND_ENABLE takes it (if free, expired, or already
// held by the sender); KIND_DISABLE from the holder releases it. Control also lapses after
// control_timeout_ns without an accepted command from the holder. Teleop, dig, grade and
// trajectory need control. KIND_DISABLE and KIND_CANCEL from any authenticated client are
// accepted as stops (a stop must never be refused) but do not change who holds control.
// Step 4 records the seq of every authentic, well-formed command, even one refused at step 5, so
// it cannot be replayed later. A fixed table of kMaxClients is kept; a new client beyond it is
// dropped with kTooManyClients.
//
// Not thread-safe: one thread (the CommandReceiver's) calls check_*. The counters may be read
// from any thread. check_* allocate (MAC encoding): never call them from the 100 Hz loop.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string_view>

#include "exc/lcm/auth.hpp"
#include "exc/lcm/messages.hpp"

namespace exc::lcm {

enum class DropReason : std::uint8_t {
  kMalformed = 0,   ///< undecodable bytes, or a field out of range
  kUnsigned,        ///< no MAC
  kBadMac,          ///< MAC does not verify (wrong key, tampered, other channel)
  kReplayed,        ///< seq equal to the last accepted one from that client
  kOutOfOrder,      ///< seq smaller than the last accepted one (stale)
  kNotController,   ///< another client holds control, or nobody does and this needs it
  kTooManyClients,  ///< client table full
  kCount
};
inline constexpr std::size_t kDropReasonCount = static_cast<std::size_t>(DropReason::kCount);
[[nodiscard]] const char* to_string(DropReason reason) noexcept;

struct GateConfig {
  /// Control lapses after this long without an accepted command from the holder [ns].
  std::int64_t control_timeout_ns = 5'000'000'000;
};

/// Plain copy of the gate's counters.
struct GateCounts {
  std::uint64_t accepted_teleop = 0;
  std::uint64_t accepted_task = 0;
  std::array<std::uint64_t, kDropReasonCount> dropped{};
  [[nodiscard]] std::uint64_t dropped_total() const noexcept;
  [[nodiscard]] std::uint64_t of(DropReason r) const noexcept { return dropped[static_cast<std::size_t>(r)]; }
};

class CommandGate {
 public:
  static constexpr std::size_t kMaxClients = 16;

  explicit CommandGate(const Key& key, GateConfig config = {});

  /// Judges a decoded teleop command received on channel at local time now_ns. On acceptance
  /// fills out (receive_time_ns = now_ns) and returns nullopt; otherwise returns why it dropped.
  std::optional<DropReason> check_teleop(std::string_view channel, const exc::teleop_cmd_t& msg,
                                         std::int64_t now_ns, TeleopCommand& out);
  /// Same for task commands; also applies the control rule of the header comment.
  std::optional<DropReason> check_task(std::string_view channel, const exc::task_cmd_t& msg,
                                       std::int64_t now_ns, TaskCommand& out);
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
  };
  template <class Msg, class Out>
  std::optional<DropReason> admit(std::string_view channel, const Msg& msg, Out& out,
                                  std::int64_t Client::*last_seq,
                                  const char* (*translate)(const Msg&, Out&) noexcept);
  void bump(DropReason r) noexcept {
    dropped_[static_cast<std::size_t>(r)].fetch_add(1, std::memory_order_relaxed);
  }
  [[nodiscard]] bool holds_control(const ClientId& id, std::int64_t now_ns) const noexcept;

  Key key_;
  GateConfig config_;
  std::array<Client, kMaxClients> clients_{};
  std::size_t client_count_ = 0;
  std::optional<ClientId> controller_;
  std::int64_t controller_last_ns_ = 0;
  std::atomic<std::uint64_t> accepted_teleop_{0};
  std::atomic<std::uint64_t> accepted_task_{0};
  std::array<std::atomic<std::uint64_t>, kDropReasonCount> dropped_{};
};

}  // namespace exc::lcm
