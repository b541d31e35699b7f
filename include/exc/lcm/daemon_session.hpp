// What an operator station (exc-teleop, the calibration tools) knows about the daemon it commands
// (exc/lcm/command_gate.hpp, the daemon's side of the same protocol): the
// daemon's session id (random per daemon start) and the newest daemon time. Every command
// carries both, so the daemon drops a command recorded in another session (replay after a
// restart) or held back longer than its teleop timeout, without the client's and the daemon's
// clocks being synchronised. Nothing is sent before the daemon has been heard.
//
// Whom to believe: EXC_STATE is unsigned, so anyone on the network can publish one with another
// session id or a daemon time far ahead; a station that took it at its word was locked out for
// good by one such datagram (every command "stale"), and its stops vanished into a forged
// session. So EXC_STATE is only a hint, used until the daemon's first answer: the answers on
// EXC_REPLY (command_reply_t.lcm) are signed with this station's key and name the command they
// answer, and from the first one on the session id and the daemon time come from answers alone.
// An answer counts only if its MAC verifies with this station's key, it is for this client id,
// and it answers one of the last kRecent commands this station sent on that channel since the
// session it believes was confirmed: a recorded answer replayed later answers nothing we sent.
//
// seq: per channel (EXC_TELEOP, EXC_TASK), seeded at daemon time in microseconds + 1 (so a
// restarted client, or the next one-shot `task`, stays ahead of its predecessor and within the
// gate's bound, CommandGate::kMaxSeqLeadUs), then contiguous (+1 per command): the daemon counts
// a gap between two samples as lost (commands_lost). An answer "seq jump" (the seed came from a
// forged, far-ahead time) or "out of order" / "replayed" re-seeds that channel from the answer's
// daemon time.
//
// Not thread-safe; not for a real-time loop (it is the client's). Lives in the LCM room because
// every station signs the same way: exc-teleop and the calibration tools' LCM link both use it.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "exc/arm_state_t.hpp"
#include "exc/command_reply_t.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace exc::lcm {

class DaemonSession {
 public:
  /// One EXC_STATE message: a hint, until the first verified answer (then ignored).
  void on_state(const exc::arm_state_t& m) noexcept;
  /// One EXC_REPLY datagram as received. Verifies it (MAC with key, version, client_id, a seq
  /// sent in this session) and, if good, adopts its session id and daemon time and decodes it
  /// into out. Returns whether it was a good answer to this station.
  bool on_reply(std::span<const std::uint8_t> bytes, const exc::lcm::Key& key, std::string_view client_id,
                exc::command_reply_t& out);

  [[nodiscard]] bool heard() const noexcept { return session_id_ != 0; }
  /// The daemon has answered: session id and time come from signed answers only.
  [[nodiscard]] bool verified() const noexcept { return verified_; }
  [[nodiscard]] std::int64_t session_id() const noexcept { return session_id_; }
  [[nodiscard]] std::int64_t daemon_time_ns() const noexcept { return time_ns_; }

  /// Sets msg's session_id, daemon_time_ns and next seq (teleop_cmd_t / task_cmd_t). False, and
  /// msg unchanged, if no EXC_STATE has been heard yet.
  template <class Msg>
  bool stamp(Msg& msg) noexcept {
    if (!heard()) return false;
    msg.session_id = session_id_;
    msg.daemon_time_ns = time_ns_;
    msg.seq = next_seq(channel_of(msg));
    return true;
  }

 private:
  enum Channel : std::size_t { kTeleop = 0, kTask = 1 };
  static constexpr Channel channel_of(const exc::teleop_cmd_t&) noexcept { return kTeleop; }
  static constexpr Channel channel_of(const exc::task_cmd_t&) noexcept { return kTask; }
  static constexpr std::size_t kRecent = 64;  // > 1 s of teleop at 50 Hz: answers take ~10 ms
  std::int64_t next_seq(Channel c) noexcept;
  void new_session(std::int64_t session_id, std::int64_t time_ns) noexcept;
  [[nodiscard]] bool sent(Channel c, std::int64_t seq) const noexcept;

  std::int64_t session_id_ = 0;
  std::int64_t time_ns_ = 0;
  bool verified_ = false;
  std::array<std::int64_t, 2> last_seq_{};  // last seq stamped per channel (0: seed at the next)
  std::array<std::array<std::int64_t, kRecent>, 2> recent_{};  // the last seqs sent, per channel
  std::array<std::size_t, 2> recent_next_{};
};

/// Pumps transport (on which the caller has subscribed EXC_STATE into session) until the daemon
/// was heard or timeout_ms passed. Returns session.heard().
bool wait_for_daemon(exc::lcm::Transport& transport, const DaemonSession& session, int timeout_ms);

}  // namespace exc::lcm
