// CommandReceiver: LCM thread -> CommandGate -> wait-free mailboxes read by the loop.
#include "exc/lcm/command_receiver.hpp"

#include <time.h>

#include <algorithm>
#include <cstring>
#include <string>

namespace exc::lcm {

std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

CommandReceiver::CommandReceiver(Transport& transport, const Key& key, ReceiverConfig config, NanoClock clock)
    : CommandReceiver(transport, KeyRing::shared(key), std::move(config), std::move(clock)) {}

CommandReceiver::CommandReceiver(Transport& transport, KeyRing keys, ReceiverConfig config, NanoClock clock)
    : transport_(transport),
      config_(std::move(config)),
      clock_(std::move(clock)),
      gate_(std::move(keys), config_.gate) {
  // The transport has no unsubscribe: the handlers check a flag that the destructor clears, so a
  // transport pumped after this object is gone ignores the commands instead of touching freed memory.
  transport_.subscribe(config_.teleop_channel,
                       [this, alive = alive_](std::string_view channel, std::span<const std::uint8_t> bytes) {
                         if (alive->load(std::memory_order_acquire)) on_teleop(channel, bytes);
                       });
  transport_.subscribe(config_.task_channel,
                       [this, alive = alive_](std::string_view channel, std::span<const std::uint8_t> bytes) {
                         if (alive->load(std::memory_order_acquire)) on_task(channel, bytes);
                       });
}

CommandReceiver::~CommandReceiver() {
  stop();
  alive_->store(false, std::memory_order_release);
}

namespace {

constexpr std::size_t kMaxReplyClients = 64;  // teleop answer rate table (receiver thread)

// Only what passed the MAC check is answered: an outsider gets no oracle.
bool authentic(DropReason r) noexcept {
  return r != DropReason::kUnsigned && r != DropReason::kBadMac && r != DropReason::kUnknownClient;
}

ReplyResult result_of(DropReason r) noexcept {
  switch (r) {
    case DropReason::kNotController:
      return ReplyResult::kNotController;
    case DropReason::kStale:
      return ReplyResult::kStale;
    case DropReason::kWrongSession:
      return ReplyResult::kWrongSession;
    case DropReason::kReplayed:
      return ReplyResult::kReplayed;
    case DropReason::kOutOfOrder:
      return ReplyResult::kOutOfOrder;
    case DropReason::kSeqJump:
      return ReplyResult::kSeqJump;
    case DropReason::kTooManyClients:
      return ReplyResult::kTooManyClients;
    case DropReason::kMalformed:
    case DropReason::kUnsigned:
    case DropReason::kBadMac:
    case DropReason::kUnknownClient:
    case DropReason::kCount:
      break;
  }
  return ReplyResult::kMalformed;
}

// The gate's refusal in words, for the station's operator.
std::string refusal_text(DropReason r, const CommandGate& gate, std::int64_t now_ns, const char* malformed) {
  switch (r) {
    case DropReason::kNotController: {
      const auto c = gate.controller(now_ns);
      return c ? "refused: client '" + std::string(c->view()) + "' holds control"
               : std::string("refused: nobody holds control (enable first)");
    }
    case DropReason::kStale:
      return "refused: stale: the echoed daemon time is older than the teleop timeout or ahead of the "
             "published one";
    case DropReason::kWrongSession:
      return "refused: wrong session: the command was signed for another daemon run";
    case DropReason::kReplayed:
      return "refused: replayed: seq equal to the last accepted one";
    case DropReason::kOutOfOrder:
      return "refused: out of order: seq below the last accepted one";
    case DropReason::kSeqJump:
      return "refused: seq jump: seq more than 60 s of microseconds ahead of the daemon time";
    case DropReason::kTooManyClients:
      return "refused: too many clients active";
    case DropReason::kMalformed:
      return std::string("refused: malformed: ") +
             (malformed != nullptr ? malformed : "a field is out of range");
    case DropReason::kUnsigned:
    case DropReason::kBadMac:
    case DropReason::kUnknownClient:
    case DropReason::kCount:
      break;
  }
  return "refused";
}

}  // namespace

void CommandReceiver::on_teleop(std::string_view channel, std::span<const std::uint8_t> bytes) {
  // Stamp first: the 200 ms teleop timeout is about when the sample arrived, not when the gate
  // finished with it.
  const std::int64_t now = clock_();
  exc::teleop_cmd_t msg;
  if (!decode_message(bytes, msg)) {
    gate_.count_malformed();
    return;
  }
  TeleopCommand cmd;
  const std::optional<DropReason> verdict = gate_.check_teleop(channel, bytes, msg, now, cmd);
  if (!verdict) teleop_.write(cmd);
  if (verdict && !authentic(*verdict)) return;
  const ReplyResult result = verdict ? result_of(*verdict) : ReplyResult::kAccepted;
  if (!teleop_reply_due(msg.client_id, result, now)) return;
  TeleopCommand scratch;
  reply(channel, msg.client_id, msg.seq, 0, result,
        verdict ? refusal_text(*verdict, gate_, now, to_teleop_command(msg, scratch))
                : std::string("accepted"));
}

void CommandReceiver::on_task(std::string_view channel, std::span<const std::uint8_t> bytes) {
  const std::int64_t now = clock_();
  exc::task_cmd_t msg;
  if (!decode_message(bytes, msg)) {
    gate_.count_malformed();
    return;
  }
  TaskCommand cmd;
  const std::optional<DropReason> verdict = gate_.check_task(channel, bytes, msg, now, cmd);
  if (!verdict) {
    // Accepted by the gate: the loop answers once it has acted on it (post_verdict).
    if (tasks_.try_push(cmd)) return;
    task_queue_full_.fetch_add(1, std::memory_order_relaxed);
    reply(channel, msg.client_id, msg.seq, msg.kind, ReplyResult::kQueueFull,
          "refused: the control loop's task queue is full");
    return;
  }
  if (!authentic(*verdict)) return;
  TaskCommand scratch;
  reply(channel, msg.client_id, msg.seq, msg.kind, result_of(*verdict),
        refusal_text(*verdict, gate_, now, to_task_command(msg, scratch)));
}

bool CommandReceiver::teleop_reply_due(std::string_view client, ReplyResult result, std::int64_t now_ns) {
  const std::int64_t period =
      config_.teleop_reply_period_ns > 0 ? config_.teleop_reply_period_ns : config_.gate.max_age_ns / 4;
  TeleopReplyState* entry = nullptr;
  for (TeleopReplyState& e : teleop_replies_) {
    if (e.client == client) entry = &e;
  }
  if (entry == nullptr) {
    if (teleop_replies_.size() < kMaxReplyClients) {
      entry = &teleop_replies_.emplace_back();
    } else {
      entry = &*std::min_element(teleop_replies_.begin(), teleop_replies_.end(),
                                 [](const auto& a, const auto& b) { return a.last_ns < b.last_ns; });
    }
    entry->client = std::string(client);
  } else if (entry->last == result && now_ns - entry->last_ns < period) {
    return false;
  }
  entry->last = result;
  entry->last_ns = now_ns;
  return true;
}

void CommandReceiver::reply(std::string_view channel, std::string_view client, std::int64_t seq,
                            std::int8_t kind, ReplyResult result, std::string_view reason) {
  const Key* key = gate_.key_for(client);
  if (key == nullptr) return;  // revoked since: nobody to answer
  exc::command_reply_t m{};
  m.version = exc::command_reply_t::VERSION;
  m.time_ns = gate_.daemon_time_ns();
  m.session_id = gate_.session_id();
  m.client_id = std::string(client);
  m.channel = std::string(channel);
  m.seq = seq;
  m.kind = kind;
  m.result = static_cast<std::int8_t>(result);
  m.reason = std::string(reason);
  const bool ok =
      sign(*key, config_.reply_channel, m) && publish_message(transport_, config_.reply_channel, m);
  (ok ? replies_sent_ : replies_failed_).fetch_add(1, std::memory_order_relaxed);
}

void CommandReceiver::answer_verdicts() {
  CommandVerdict v;
  while (verdicts_.try_pop(v)) {
    reply(config_.task_channel, v.client.view(), v.seq, static_cast<std::int8_t>(v.kind), v.result,
          std::string_view(v.reason.data(), ::strnlen(v.reason.data(), v.reason.size())));
  }
}

void CommandReceiver::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void CommandReceiver::stop() {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
}

int CommandReceiver::poll(int timeout_ms) {
  // What the loop decided goes out before and right after the wait, not a timeout later.
  answer_verdicts();
  const int r = transport_.handle(timeout_ms);
  answer_verdicts();
  if (r < 0) transport_errors_.fetch_add(1, std::memory_order_relaxed);
  return r;
}

bool CommandReceiver::reload_keys() {
  if (config_.key_path.empty()) return true;
  std::string error;
  std::optional<KeyRing> keys = load_keys(config_.key_path, error);
  if (!keys) {
    key_reload_failures_.fetch_add(1, std::memory_order_relaxed);
    gate_.set_keys(KeyRing{});  // fail closed: a key that cannot be checked any more is revoked
    return false;
  }
  gate_.set_keys(std::move(*keys));
  return true;
}

void CommandReceiver::run() {
  std::int64_t next_drops_ns = 0;
  std::int64_t next_keys_ns = monotonic_now_ns() + config_.key_reload_period_ns;
  while (running_.load(std::memory_order_relaxed)) {
    // The kernel's drop counter of the LCM socket, about once a second (reads /proc).
    if (const std::int64_t now = monotonic_now_ns(); now >= next_drops_ns) {
      transport_.refresh_receive_drops();
      next_drops_ns = now + 1'000'000'000;
    }
    // Same thread as the gate's checks: no lock needed to swap the keys.
    if (const std::int64_t now = monotonic_now_ns(); !config_.key_path.empty() && now >= next_keys_ns) {
      reload_keys();
      next_keys_ns = now + config_.key_reload_period_ns;
    }
    if (poll(config_.handle_timeout_ms) < 0) {
      // A broken transport must not turn into a busy loop; the loop's teleop timeout stops the arm.
      timespec pause{0, 10'000'000};
      ::nanosleep(&pause, nullptr);
    }
  }
}

ReceiverCounts CommandReceiver::counts() const noexcept {
  ReceiverCounts c;
  c.gate = gate_.counts();
  c.task_queue_full = task_queue_full_.load(std::memory_order_relaxed);
  c.transport_errors = transport_errors_.load(std::memory_order_relaxed);
  c.key_reload_failures = key_reload_failures_.load(std::memory_order_relaxed);
  c.receive_buffer_drops = transport_.receive_drops();
  c.replies_sent = replies_sent_.load(std::memory_order_relaxed);
  c.replies_failed = replies_failed_.load(std::memory_order_relaxed);
  c.verdicts_lost = verdicts_lost_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace exc::lcm
