// DaemonSession: session id, echoed daemon time and seq for a station's commands.
#include "exc/lcm/daemon_session.hpp"

#include <algorithm>
#include <chrono>

#include "exc/lcm/channels.hpp"

namespace exc::lcm {

void DaemonSession::new_session(std::int64_t session_id, std::int64_t time_ns) noexcept {
  session_id_ = session_id;
  time_ns_ = time_ns;
  last_seq_ = {};  // a new daemon has a fresh seq table: seed again from its time
}

bool DaemonSession::sent(Channel c, std::int64_t seq) const noexcept {
  if (seq <= 0) return false;
  for (const std::int64_t s : recent_[c]) {
    if (s == seq) return true;
  }
  return false;
}

void DaemonSession::on_state(const exc::arm_state_t& m) noexcept {
  if (verified_) return;          // the answers are the only source from now on
  if (m.session_id == 0) return;  // a daemon without sessions: nothing to bind to
  if (m.session_id != session_id_) {
    new_session(m.session_id, m.time_ns);
    return;
  }
  // Datagrams may arrive out of order: keep the newest time.
  time_ns_ = std::max(time_ns_, m.time_ns);
}

bool DaemonSession::on_reply(std::span<const std::uint8_t> bytes, const exc::lcm::Key& key,
                             std::string_view client_id, exc::command_reply_t& out) {
  // The MAC first, over the bytes as received: nothing unauthenticated is even decoded.
  if (!exc::lcm::verify_received(key, exc::lcm::kReplyChannel, bytes)) return false;
  exc::command_reply_t m;
  if (!exc::lcm::decode_message(bytes, m)) return false;
  if (m.version != exc::command_reply_t::VERSION || m.client_id != client_id || m.session_id == 0)
    return false;
  Channel c = kTeleop;
  if (m.channel == exc::lcm::kTaskChannel) {
    c = kTask;
  } else if (m.channel != exc::lcm::kTeleopChannel) {
    return false;
  }
  if (!sent(c, m.seq)) return false;  // answers nothing we sent lately
  if (!verified_ || m.session_id != session_id_) {
    // The first answer replaces whatever EXC_STATE suggested; a later one of another session
    // means the daemon restarted. Either way the seqs start over from the answer's time, except
    // that a first answer confirming the hint (same session, and a hinted time not ahead of the
    // daemon's: a forged far-ahead time also seeded far-ahead seqs) keeps the counters running.
    const bool same = m.session_id == session_id_ && time_ns_ <= m.time_ns;
    const auto last = last_seq_;
    new_session(m.session_id, m.time_ns);
    if (same) {
      last_seq_ = last;
    } else {
      recent_ = {};  // what was sent before went to another session: its answers count no more
    }
    verified_ = true;
  } else {
    time_ns_ = std::max(time_ns_, m.time_ns);
  }
  if (m.result == exc::command_reply_t::RESULT_SEQ_JUMP) {
    // The seed came from a time far ahead (a forged EXC_STATE): start over from the daemon's.
    last_seq_[c] = 0;
  } else if (m.result == exc::command_reply_t::RESULT_OUT_OF_ORDER ||
             m.result == exc::command_reply_t::RESULT_REPLAYED) {
    // Another process of this client id is ahead: jump past it (the next seed is the larger).
    last_seq_[c] = std::max(last_seq_[c], time_ns_ / 1000);
  }
  out = std::move(m);
  return true;
}

std::int64_t DaemonSession::next_seq(Channel c) noexcept {
  last_seq_[c] = last_seq_[c] == 0 ? time_ns_ / 1000 + 1 : last_seq_[c] + 1;
  recent_[c][recent_next_[c]] = last_seq_[c];
  recent_next_[c] = (recent_next_[c] + 1) % kRecent;
  return last_seq_[c];
}

bool wait_for_daemon(exc::lcm::Transport& transport, const DaemonSession& session, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!session.heard()) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
    if (left <= 0) break;
    transport.handle(static_cast<int>(std::min<long long>(left, 50)));
  }
  return session.heard();
}

}  // namespace exc::lcm
