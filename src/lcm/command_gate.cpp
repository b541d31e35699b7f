// CommandGate: authentication, freshness and the one-controller rule (see the header).
#include "exc/lcm/command_gate.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace exc::lcm {

const char* to_string(DropReason reason) noexcept {
  switch (reason) {
    case DropReason::kMalformed:
      return "malformed";
    case DropReason::kUnsigned:
      return "unsigned";
    case DropReason::kBadMac:
      return "bad_mac";
    case DropReason::kUnknownClient:
      return "unknown_client";
    case DropReason::kWrongSession:
      return "wrong_session";
    case DropReason::kStale:
      return "stale";
    case DropReason::kSeqJump:
      return "seq_jump";
    case DropReason::kReplayed:
      return "replayed";
    case DropReason::kOutOfOrder:
      return "out_of_order";
    case DropReason::kNotController:
      return "not_controller";
    case DropReason::kTooManyClients:
      return "too_many_clients";
    case DropReason::kCount:
      break;
  }
  return "unknown";
}

std::uint64_t GateCounts::dropped_total() const noexcept {
  std::uint64_t sum = 0;
  for (const auto d : dropped) sum += d;
  return sum;
}

namespace {

std::int64_t random_session_id() {
  std::int64_t id = 0;
  while (id <= 0) {  // positive: readable in lcm-spy, and 0 stays "none"
    std::uint64_t r = 0;
    randombytes_buf(&r, sizeof(r));
    id = static_cast<std::int64_t>(r >> 1);
  }
  return id;
}

template <class Msg>
std::vector<std::uint8_t> encoded(const Msg& msg) {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

}  // namespace

CommandGate::CommandGate(const Key& key, GateConfig config) : CommandGate(KeyRing::shared(key), config) {}

CommandGate::CommandGate(KeyRing keys, GateConfig config) : keys_(std::move(keys)), config_(config) {
  if (!sodium_ready()) throw std::runtime_error("libsodium: initialisation failed");
  if (config_.session_id == 0) config_.session_id = random_session_id();
}

CommandGate::Client* CommandGate::find_or_add(const ClientId& id, std::int64_t daemon_now_ns) noexcept {
  for (std::size_t i = 0; i < client_count_; ++i) {
    if (clients_[i].id == id) return &clients_[i];
  }
  if (client_count_ < kMaxClients) {
    Client* c = &clients_[client_count_++];
    *c = Client{};
    c->id = id;
    return c;
  }
  // Full: forgetting an entry re-opens its seq space, which is safe only once every command it
  // could have signed so far is stale (its echoed daemon time is older than max_age_ns; a command
  // with a smaller seq was signed earlier, so it echoes no newer time). Evict the longest idle.
  Client* oldest = nullptr;
  for (std::size_t i = 0; i < client_count_; ++i) {
    Client& c = clients_[i];
    if (controller_ && *controller_ == c.id) continue;
    if (daemon_now_ns - c.last_daemon_time_ns <= config_.max_age_ns) continue;
    if (oldest == nullptr || c.last_daemon_time_ns < oldest->last_daemon_time_ns) oldest = &c;
  }
  if (oldest == nullptr) return nullptr;
  *oldest = Client{};
  oldest->id = id;
  return oldest;
}

template <class Msg, class Out>
std::optional<DropReason> CommandGate::admit(std::string_view channel, std::span<const std::uint8_t> bytes,
                                             const Msg& msg, Out& out, std::int64_t Client::*last_seq,
                                             const char* (*translate)(const Msg&, Out&) noexcept) {
  // Authenticate before looking at anything else, so nothing unauthenticated changes state.
  if (msg.auth != Msg::AUTH_HMAC_SHA512_256) return DropReason::kUnsigned;
  const Key* key = keys_.find(msg.client_id);
  if (key == nullptr) return DropReason::kUnknownClient;
  if (!verify_received(*key, channel, bytes)) return DropReason::kBadMac;
  if (msg.session_id != config_.session_id) return DropReason::kWrongSession;
  const std::int64_t daemon_now = daemon_time_ns_.load(std::memory_order_acquire);
  // Ahead of anything published cannot have been heard; older than max_age is a held-back command.
  // Compared without subtracting the echo: daemon_now - INT64_MIN overflowed (undefined; in
  // practice it wrapped negative and passed as fresh for ever: fuzz_lcm_commands).
  if (msg.daemon_time_ns > daemon_now || msg.daemon_time_ns < daemon_now - config_.max_age_ns)
    return DropReason::kStale;
  if (translate(msg, out) != nullptr) return DropReason::kMalformed;
  if (out.seq > daemon_now / 1000 + kMaxSeqLeadUs) return DropReason::kSeqJump;

  Client* client = find_or_add(out.client, daemon_now);
  if (client == nullptr) return DropReason::kTooManyClients;
  std::int64_t& last = client->*last_seq;
  if (out.seq == last) return DropReason::kReplayed;
  if (out.seq < last) return DropReason::kOutOfOrder;
  last = out.seq;
  client->last_daemon_time_ns = std::max(client->last_daemon_time_ns, msg.daemon_time_ns);
  return std::nullopt;
}

void CommandGate::count_teleop_loss(const exc::teleop_cmd_t& msg, std::int64_t now_ns) noexcept {
  // The station numbers its samples contiguously (teleop_cmd_t.lcm), so a gap between two
  // authentic samples of one client is what the network (or a full socket buffer) lost. Gate
  // drops (stale, replayed, ...) are authentic samples too and so are no gap: they are counted
  // under their own reason. A gap larger than the time since the previous sample allows at
  // kMaxTeleopRateHz is a new stream (the station restarted and seeded its seq again), not a
  // loss. Only clients already in the table are followed (the first sample opens no gap).
  Client* client = nullptr;
  for (std::size_t i = 0; i < client_count_ && client == nullptr; ++i) {
    if (clients_[i].id.view() == msg.client_id) client = &clients_[i];
  }
  if (client == nullptr) return;
  const std::int64_t prev = client->auth_teleop_seq;
  if (prev != 0 && msg.seq > prev + 1) {
    const std::int64_t gap = msg.seq - prev - 1;
    const std::int64_t elapsed_ns = std::max<std::int64_t>(0, now_ns - client->auth_teleop_ns);
    const std::int64_t possible = elapsed_ns / (1'000'000'000 / kMaxTeleopRateHz) + kLossSlack;
    if (gap <= possible) lost_teleop_.fetch_add(static_cast<std::uint64_t>(gap), std::memory_order_relaxed);
  }
  client->auth_teleop_seq = msg.seq;
  client->auth_teleop_ns = now_ns;
}

bool CommandGate::holds_control(const ClientId& id, std::int64_t now_ns) const noexcept {
  return controller_ && *controller_ == id && now_ns - controller_last_ns_ <= config_.control_timeout_ns;
}

void CommandGate::set_controller(const ClientId& id, std::int64_t now_ns) noexcept {
  if (!controller_ || !(*controller_ == id)) ++control_epoch_;
  controller_ = id;
  controller_last_ns_ = now_ns;
}

std::optional<DropReason> CommandGate::check_teleop(std::string_view channel, const exc::teleop_cmd_t& msg,
                                                    std::int64_t now_ns, TeleopCommand& out) {
  return check_teleop(channel, encoded(msg), msg, now_ns, out);
}

std::optional<DropReason> CommandGate::check_task(std::string_view channel, const exc::task_cmd_t& msg,
                                                  std::int64_t now_ns, TaskCommand& out) {
  return check_task(channel, encoded(msg), msg, now_ns, out);
}

std::optional<DropReason> CommandGate::check_teleop(std::string_view channel,
                                                    std::span<const std::uint8_t> bytes,
                                                    const exc::teleop_cmd_t& msg, std::int64_t now_ns,
                                                    TeleopCommand& out) {
  auto verdict = admit(channel, bytes, msg, out, &Client::last_teleop_seq, &to_teleop_command);
  if (!verdict || (*verdict != DropReason::kUnsigned && *verdict != DropReason::kUnknownClient &&
                   *verdict != DropReason::kBadMac)) {
    count_teleop_loss(msg, now_ns);
  }
  if (!verdict && !holds_control(out.client, now_ns)) verdict = DropReason::kNotController;
  if (verdict) {
    bump(*verdict);
    return verdict;
  }
  controller_last_ns_ = now_ns;
  out.receive_time_ns = now_ns;
  out.control_epoch = control_epoch_;
  accepted_teleop_.fetch_add(1, std::memory_order_relaxed);
  return std::nullopt;
}

std::optional<DropReason> CommandGate::check_task(std::string_view channel,
                                                  std::span<const std::uint8_t> bytes,
                                                  const exc::task_cmd_t& msg, std::int64_t now_ns,
                                                  TaskCommand& out) {
  auto verdict = admit(channel, bytes, msg, out, &Client::last_task_seq, &to_task_command);
  if (!verdict) {
    const bool holder = holds_control(out.client, now_ns);
    const bool free = !controller(now_ns).has_value();
    switch (out.kind) {
      case TaskKind::kEnable:
        if (holder || free) {
          set_controller(out.client, now_ns);
        } else {
          verdict = DropReason::kNotController;
        }
        break;
      case TaskKind::kDisable:
        if (holder) {
          controller_.reset();
          ++control_epoch_;
        }
        break;  // a stop from anyone authenticated is always let through
      case TaskKind::kCancel:
      case TaskKind::kPause:
        // Stops: let through from anyone authenticated, like DISABLE (a second station or a
        // supervisor who sees danger must be able to hold the arm); only the holder's refresh
        // its control.
        if (holder) controller_last_ns_ = now_ns;
        break;
      case TaskKind::kResume:  // starts motion again: the controlling client's decision alone
      case TaskKind::kDig:
      case TaskKind::kGrade:
      case TaskKind::kTrajectory:
      case TaskKind::kCalibrationSweep:
        if (holder) {
          controller_last_ns_ = now_ns;
        } else {
          verdict = DropReason::kNotController;
        }
        break;
    }
  }
  if (verdict) {
    bump(*verdict);
    return verdict;
  }
  out.receive_time_ns = now_ns;
  out.control_epoch = control_epoch_;
  if (const auto c = controller(now_ns)) {
    out.control_client = *c;
  } else {
    out.control_client = ClientId{};
  }
  accepted_task_.fetch_add(1, std::memory_order_relaxed);
  return std::nullopt;
}

std::optional<ClientId> CommandGate::controller(std::int64_t now_ns) const noexcept {
  if (controller_ && now_ns - controller_last_ns_ <= config_.control_timeout_ns) return controller_;
  return std::nullopt;
}

GateCounts CommandGate::counts() const noexcept {
  GateCounts c;
  c.accepted_teleop = accepted_teleop_.load(std::memory_order_relaxed);
  c.accepted_task = accepted_task_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < kDropReasonCount; ++i)
    c.dropped[i] = dropped_[i].load(std::memory_order_relaxed);
  c.lost_teleop = lost_teleop_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace exc::lcm
