// exc-teleop's outgoing commands (see command_stream.hpp).
#include "command_stream.hpp"

#include <chrono>
#include <utility>

#include "exc/lcm/channels.hpp"
#include "status_model.hpp"  // task_kind_name

namespace exc::teleop {

bool is_release(const TeleopSample& sent, const TeleopSample& next) noexcept {
  const auto moving = [](const TeleopSample& s) {
    return s.deadman && (s.axes[0] != 0.0 || s.axes[1] != 0.0 || s.axes[2] != 0.0);
  };
  return (sent.deadman && !next.deadman) || (moving(sent) && !moving(next));
}

CommandStream::CommandStream(exc::lcm::Transport& transport, const exc::lcm::Key& key, std::string client_id)
    : transport_(transport), key_(key), client_id_(std::move(client_id)) {
  teleop_.client_id = client_id_;
}

bool CommandStream::send(const TeleopSample& s) {
  if (!session_.stamp(teleop_)) return false;
  teleop_.mode = static_cast<std::int8_t>(s.mode);
  for (std::size_t i = 0; i < 3; ++i) teleop_.axes[i] = s.axes[i];
  teleop_.bucket_lock = s.bucket_lock;
  teleop_.deadman = s.deadman;
  const bool ok = exc::lcm::sign(key_, exc::lcm::kTeleopChannel, teleop_) &&
                  exc::lcm::publish_message(transport_, exc::lcm::kTeleopChannel, teleop_);
  if (!ok) {
    ++failures_;
    return false;
  }
  ++teleop_sent_;
  last_ = s;
  return true;
}

bool CommandStream::send(exc::task_cmd_t msg, std::string& why) {
  msg.client_id = client_id_;
  if (!session_.stamp(msg)) {
    why = "no EXC_STATE heard yet: nothing sent";
    return false;
  }
  if (!exc::lcm::sign(key_, exc::lcm::kTaskChannel, msg) ||
      !exc::lcm::publish_message(transport_, exc::lcm::kTaskChannel, msg)) {
    ++failures_;
    why = std::string("could not publish on ") + exc::lcm::kTaskChannel;
    return false;
  }
  ++tasks_sent_;
  last_task_seq_ = msg.seq;
  return true;
}

bool is_stop(std::int8_t kind) noexcept {
  return kind == exc::task_cmd_t::KIND_DISABLE || kind == exc::task_cmd_t::KIND_CANCEL ||
         kind == exc::task_cmd_t::KIND_PAUSE;
}

bool is_resendable(std::int8_t result) noexcept {
  return result == exc::command_reply_t::RESULT_WRONG_SESSION ||
         result == exc::command_reply_t::RESULT_STALE || result == exc::command_reply_t::RESULT_SEQ_JUMP ||
         result == exc::command_reply_t::RESULT_OUT_OF_ORDER ||
         result == exc::command_reply_t::RESULT_REPLAYED;
}

const char* result_name(std::int8_t result) noexcept {
  switch (result) {
    case exc::command_reply_t::RESULT_ACCEPTED:
      return "accepted";
    case exc::command_reply_t::RESULT_NOT_CONTROLLER:
      return "not the controller";
    case exc::command_reply_t::RESULT_STALE:
      return "stale";
    case exc::command_reply_t::RESULT_WRONG_SESSION:
      return "wrong session";
    case exc::command_reply_t::RESULT_REPLAYED:
      return "replayed";
    case exc::command_reply_t::RESULT_OUT_OF_ORDER:
      return "out of order";
    case exc::command_reply_t::RESULT_SEQ_JUMP:
      return "seq jump";
    case exc::command_reply_t::RESULT_MALFORMED:
      return "malformed";
    case exc::command_reply_t::RESULT_TOO_MANY_CLIENTS:
      return "too many clients";
    case exc::command_reply_t::RESULT_QUEUE_FULL:
      return "queue full";
    case exc::command_reply_t::RESULT_REJECTED:
      return "REJECTED";
    default:
      return "unknown result";
  }
}

bool CommandStream::on_reply(std::span<const std::uint8_t> bytes) {
  exc::command_reply_t m;
  if (!session_.on_reply(bytes, key_, client_id_, m)) return false;
  if (m.channel == exc::lcm::kTeleopChannel) {
    if (!teleop_answer_ || m.seq >= teleop_answer_->seq) teleop_answer_ = std::move(m);
    return true;
  }
  constexpr std::size_t kKeep = 32;
  if (task_answers_.size() >= kKeep) task_answers_.erase(task_answers_.begin());
  task_answers_.push_back(std::move(m));
  return true;
}

const exc::command_reply_t* CommandStream::answer_to(std::int64_t task_seq) const noexcept {
  for (auto it = task_answers_.rbegin(); it != task_answers_.rend(); ++it) {
    if (it->seq == task_seq) return &*it;
  }
  return nullptr;
}

TaskOutcome CommandStream::send_and_wait(const exc::task_cmd_t& msg, exc::command_reply_t& answer,
                                         std::string& why, const std::function<bool()>& interrupted) {
  const bool stop_kind = is_stop(msg.kind);
  for (int attempt = 1;; ++attempt) {
    if (!send(msg, why)) return TaskOutcome::kNotSent;
    const std::int64_t seq = last_task_seq_;
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(stop_kind ? kStopRetryMs : kAnswerTimeoutMs);
    const exc::command_reply_t* a = nullptr;
    while ((a = answer_to(seq)) == nullptr && std::chrono::steady_clock::now() < end) {
      if (interrupted && interrupted()) {
        why = "interrupted while waiting for the answer";
        return TaskOutcome::kNoAnswer;
      }
      transport_.handle(20);
    }
    const bool last = attempt >= kMaxAttempts;
    if (a != nullptr) {
      answer = *a;
      if (a->result == exc::command_reply_t::RESULT_ACCEPTED) return TaskOutcome::kAccepted;
      if (!is_resendable(a->result) || last) return TaskOutcome::kRefused;
      continue;  // the answer corrected the session / time / seq: send again
    }
    if (!stop_kind || last) {
      why = "no answer: wrong key or no daemon?";
      return TaskOutcome::kNoAnswer;
    }
  }
}

void CommandStream::track(const exc::task_cmd_t& msg, std::int64_t now_ns) {
  tracked_.push_back({msg, last_task_seq_, now_ns, 1});
}

std::vector<std::string> CommandStream::poll_tasks(std::int64_t now_ns) {
  std::vector<std::string> notes;
  for (auto it = tracked_.begin(); it != tracked_.end();) {
    const std::string what = task_kind_name(it->msg.kind);
    const exc::command_reply_t* a = answer_to(it->seq);
    const bool stop_kind = is_stop(it->msg.kind);
    const std::int64_t wait_ns =
        static_cast<std::int64_t>(stop_kind ? kStopRetryMs : kAnswerTimeoutMs) * 1'000'000;
    // An unanswered stop goes again only to a daemon that answers this station: one that never
    // did (a wrong key, a stand-in without answers) would not answer the repeats either.
    const bool unanswered =
        a == nullptr && stop_kind && session_.verified() && now_ns - it->sent_ns >= wait_ns;
    const bool retry =
        it->attempts < kMaxAttempts && ((a != nullptr && is_resendable(a->result)) || unanswered);
    if (retry) {
      std::string why;
      if (send(it->msg, why)) {
        it->seq = last_task_seq_;
        it->sent_ns = now_ns;
        ++it->attempts;
        ++it;
        continue;
      }
      notes.push_back(what + " not sent: " + why);
    } else if (a != nullptr) {
      notes.push_back(what + " " + result_name(a->result) + (a->reason.empty() ? "" : ": " + a->reason));
    } else if (now_ns - it->sent_ns >= wait_ns) {
      notes.push_back(what + ": no answer: wrong key or no daemon?");
    } else {
      ++it;
      continue;
    }
    it = tracked_.erase(it);
  }
  return notes;
}

bool CommandStream::stop(exc::lcm::TeleopMode mode, bool disable, int confirm_ms) {
  TeleopSample released;
  released.mode = mode;
  if (!session_.verified()) {
    // Nobody has answered this station: nothing to wait for (a stand-in, or a wrong key).
    for (int i = 0; i < kStopSamples; ++i) send(released);
    if (disable) {
      exc::task_cmd_t msg{};
      msg.kind = exc::task_cmd_t::KIND_DISABLE;
      msg.num_params = 0;
      std::string why;
      send(msg, why);
    }
    return false;
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(confirm_ms);
  std::int64_t first_release = 0;
  bool heard = false;
  while (!heard && std::chrono::steady_clock::now() < end) {
    if (send(released) && first_release == 0) first_release = teleop_.seq;
    const auto next = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
    while (!heard && std::chrono::steady_clock::now() < next) {
      transport_.handle(5);
      const auto& a = teleop_answer_;
      heard = first_release != 0 && a && a->seq >= first_release &&
              (a->result == exc::command_reply_t::RESULT_ACCEPTED ||
               a->result == exc::command_reply_t::RESULT_NOT_CONTROLLER);
    }
  }
  if (!disable) return heard;
  exc::task_cmd_t msg{};
  msg.kind = exc::task_cmd_t::KIND_DISABLE;
  msg.num_params = 0;
  exc::command_reply_t answer;
  std::string why;
  return send_and_wait(msg, answer, why) == TaskOutcome::kAccepted && heard;
}

}  // namespace exc::teleop
