// exc-teleop's outgoing commands: every teleop sample and task command is bound to the daemon's
// session, stamped with the newest daemon time and a fresh seq (daemon_session.hpp), signed with this
// station's key (exc/lcm/auth.hpp) and published. Nothing goes out before the daemon was heard.
//
// A release (is_release) goes out at once, off the fixed rate.
//
// The stop (stop()): teleop samples with the deadman released and every axis zero, then, if
// asked, one KIND_DISABLE task command. It is what exc-teleop sends whenever it loses its
// operator's input (SIGHUP, end of input on the terminal, the joystick unplugged or its FIFO
// closed) and when the operator quits. Once the daemon has answered this station (a daemon that
// answers, daemon_session.hpp), a stop is confirmed: released samples go out until one is answered
// (accepted, or "not the controller": either way the daemon heard it), the disable until it is
// answered, each repeated for at most the confirmation time; before that (a stand-in that never
// answers) kStopSamples released samples and one disable go out, unconfirmed.
//
// Answers (EXC_REPLY, command_reply_t.lcm): the owner feeds every datagram to on_reply(), which
// keeps the answers to this station's task commands; send_and_wait() sends one task command and
// waits for its answer: a gate refusal caused by what the station believed (wrong session, stale,
// seq jump, out of order, replayed: the answer corrects the session) is sent again with the
// corrected stamp; a stop (disable, cancel, pause) with no answer is sent again; at most
// kMaxAttempts sends. Task commands from keys in the stream (track / poll_tasks) follow the same
// rules without blocking the stream, except that an unanswered stop is sent again only once the
// daemon has answered this station at all.
//
// Not thread-safe; not real-time code.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "exc/command_reply_t.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/daemon_session.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/teleop_cmd_t.hpp"
#include "teleop_input.hpp"

namespace exc::teleop {

/// True when `next` stops what `sent` (the last sample sent) was doing: the deadman let go, or
/// every axis back to 0 after a deflected one. exc-teleop sends such a sample at once instead of
/// at the next period (up to 1/rate later): the daemon neutralises the valves in the cycle it
/// reads it, so the stop does not wait for the stream's period, nor for the daemon's timeout.
[[nodiscard]] bool is_release(const TeleopSample& sent, const TeleopSample& next) noexcept;

/// What became of a task command sent with send_and_wait().
enum class TaskOutcome {
  kAccepted,  ///< the daemon accepted it (answer in `answer`)
  kRefused,   ///< the daemon refused it (answer in `answer`, its reason in answer.reason)
  kNoAnswer,  ///< no answer in time: a wrong key, or no daemon
  kNotSent,   ///< nothing went out (no daemon heard, publish failed; why says)
};

/// True for the stops any authenticated station may send (disable, cancel, pause).
[[nodiscard]] bool is_stop(std::int8_t kind) noexcept;
/// True for a gate refusal the station's own session / seq caused (the answer corrects it).
[[nodiscard]] bool is_resendable(std::int8_t result) noexcept;
/// "accepted", "not the controller", ... (command_reply_t RESULT_*).
[[nodiscard]] const char* result_name(std::int8_t result) noexcept;

class CommandStream {
 public:
  static constexpr int kStopSamples = 3;
  static constexpr int kMaxAttempts = 4;
  /// How long a stop waits for its answer before it is sent again [ms].
  static constexpr int kStopRetryMs = 300;
  /// How long any other task command waits for its answer [ms].
  static constexpr int kAnswerTimeoutMs = 2000;

  /// key and transport must outlive this. The owner feeds every EXC_STATE to on_state().
  CommandStream(exc::lcm::Transport& transport, const exc::lcm::Key& key, std::string client_id);

  [[nodiscard]] const lcm::DaemonSession& session() const noexcept { return session_; }
  /// The session learns the daemon's session id and time from every EXC_STATE.
  void on_state(const exc::arm_state_t& m) noexcept { session_.on_state(m); }

  /// One teleop sample. False if not sent: no daemon heard yet, or publishing failed (counted).
  bool send(const TeleopSample& sample);
  /// One task command (kind / params already set). False if not sent, with why.
  bool send(exc::task_cmd_t msg, std::string& why);
  /// The stop (see the top of the file). Returns whether it was confirmed by the daemon.
  bool stop(exc::lcm::TeleopMode mode, bool disable, int confirm_ms = 1000);

  /// One EXC_REPLY datagram as received; false if it is no good answer to this station.
  bool on_reply(std::span<const std::uint8_t> bytes);
  /// The answer to the task command with this seq, if it arrived.
  [[nodiscard]] const exc::command_reply_t* answer_to(std::int64_t task_seq) const noexcept;
  /// The newest answer to one of this station's teleop samples.
  [[nodiscard]] const std::optional<exc::command_reply_t>& last_teleop_answer() const noexcept {
    return teleop_answer_;
  }
  /// Sends msg and waits for its answer (rules at the top), pumping the transport. `interrupted`
  /// ends the wait early (a signal). On kAccepted / kRefused answer holds the daemon's answer.
  TaskOutcome send_and_wait(const exc::task_cmd_t& msg, exc::command_reply_t& answer, std::string& why,
                            const std::function<bool()>& interrupted = {});

  /// Stream mode: msg was sent (send()); follow it: poll_tasks() reports its answer, sends a stop
  /// again while unanswered, and gives up with "no answer" after kAnswerTimeoutMs.
  void track(const exc::task_cmd_t& msg, std::int64_t now_ns);
  /// Texts for the operator about the tracked commands (answers, no answers) since the last call.
  std::vector<std::string> poll_tasks(std::int64_t now_ns);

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
  lcm::DaemonSession session_;
  exc::teleop_cmd_t teleop_{};
  TeleopSample last_;
  std::uint64_t teleop_sent_ = 0, tasks_sent_ = 0, failures_ = 0;
  std::int64_t last_task_seq_ = 0;
  std::vector<exc::command_reply_t> task_answers_;  // the newest ones (bounded)
  std::optional<exc::command_reply_t> teleop_answer_;
  struct Tracked {
    exc::task_cmd_t msg;
    std::int64_t seq = 0;
    std::int64_t sent_ns = 0;
    int attempts = 1;
  };
  std::vector<Tracked> tracked_;
};

}  // namespace exc::teleop
