// exc-teleop's outgoing commands: every teleop sample and task command is bound to the daemon's
// session, stamped with the newest daemon time and a fresh seq (session.hpp), signed with this
// station's key (exc/lcm/auth.hpp) and published. Nothing goes out before the daemon was heard.
//
// A release (is_release) goes out at once, off the fixed rate.
//
// The stop (stop()): kStopSamples teleop samples with the deadman released and every axis zero,
// then, if asked, one KIND_DISABLE task command. It is what exc-teleop sends whenever it loses its
// operator's input (SIGHUP, end of input on the terminal, the joystick unplugged or its FIFO
// closed) and when the operator quits.
//
// Not thread-safe; not real-time code.
#pragma once

#include <cstdint>
#include <string>

#include "exc/lcm/auth.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/teleop_cmd_t.hpp"
#include "session.hpp"
#include "teleop_input.hpp"

namespace exc::teleop {

/// True when `next` stops what `sent` (the last sample sent) was doing: the deadman let go, or
/// every axis back to 0 after a deflected one. exc-teleop sends such a sample at once instead of
/// at the next period (up to 1/rate later): the daemon neutralises the valves in the cycle it
/// reads it, so the stop does not wait for the stream's period, nor for the daemon's timeout.
[[nodiscard]] bool is_release(const TeleopSample& sent, const TeleopSample& next) noexcept;

class CommandStream {
 public:
  static constexpr int kStopSamples = 3;

  /// key and transport must outlive this. The owner feeds every EXC_STATE to on_state().
  CommandStream(exc::lcm::Transport& transport, const exc::lcm::Key& key, std::string client_id);

  [[nodiscard]] const DaemonSession& session() const noexcept { return session_; }
  /// The session learns the daemon's session id and time from every EXC_STATE.
  void on_state(const exc::arm_state_t& m) noexcept { session_.on_state(m); }

  /// One teleop sample. False if not sent: no daemon heard yet, or publishing failed (counted).
  bool send(const TeleopSample& sample);
  /// One task command (kind / params already set). False if not sent, with why.
  bool send(exc::task_cmd_t msg, std::string& why);
  /// The stop: kStopSamples released samples (in mode), then KIND_DISABLE if disable.
  void stop(exc::lcm::TeleopMode mode, bool disable);

  [[nodiscard]] std::uint64_t teleop_sent() const noexcept { return teleop_sent_; }
  [[nodiscard]] std::uint64_t tasks_sent() const noexcept { return tasks_sent_; }
  /// The seq of the last task command sent (0 before any): its EXC_TASK_STATUS carries it.
  [[nodiscard]] std::int64_t last_task_seq() const noexcept { return last_task_seq_; }
  [[nodiscard]] std::uint64_t failures() const noexcept { return failures_; }
  /// The last teleop sample actually sent, and its seq.
  [[nodiscard]] const TeleopSample& last_sent() const noexcept { return last_; }

 private:
  exc::lcm::Transport& transport_;
  const exc::lcm::Key& key_;
  std::string client_id_;
  DaemonSession session_;
  exc::teleop_cmd_t teleop_{};
  TeleopSample last_;
  std::uint64_t teleop_sent_ = 0, tasks_sent_ = 0, failures_ = 0;
  std::int64_t last_task_seq_ = 0;
};

}  // namespace exc::teleop
