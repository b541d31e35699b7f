// CommandGate: authentication, freshness and the one-controller rule (see the header).
#include "exc/lcm/command_gate.hpp"

namespace exc::lcm {

const char* to_string(DropReason reason) noexcept {
  switch (reason) {
    case DropReason::kMalformed:
      return "malformed";
    case DropReason::kUnsigned:
      return "unsigned";
    case DropReason::kBadMac:
      return "bad_mac";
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

CommandGate::CommandGate(const Key& key, GateConfig config) : key_(key), config_(config) {}

template <class Msg, class Out>
std::optional<DropReason> CommandGate::admit(std::string_view channel, const Msg& msg, Out& out,
                                             std::int64_t Client::*last_seq,
                                             const char* (*translate)(const Msg&, Out&) noexcept) {
  // Authenticate before looking at anything else, so nothing unauthenticated changes state.
  if (msg.auth != Msg::AUTH_HMAC_SHA512_256) return DropReason::kUnsigned;
  if (!verify(key_, channel, msg)) return DropReason::kBadMac;
  if (translate(msg, out) != nullptr) return DropReason::kMalformed;

  Client* client = nullptr;
  for (std::size_t i = 0; i < client_count_; ++i) {
    if (clients_[i].id == out.client) client = &clients_[i];
  }
  if (client == nullptr) {
    // Evicting an entry would forget its last seq and re-open it to replays; refuse instead.
    if (client_count_ == kMaxClients) return DropReason::kTooManyClients;
    client = &clients_[client_count_++];
    client->id = out.client;
  }
  std::int64_t& last = client->*last_seq;
  if (out.seq == last) return DropReason::kReplayed;
  if (out.seq < last) return DropReason::kOutOfOrder;
  last = out.seq;
  return std::nullopt;
}

bool CommandGate::holds_control(const ClientId& id, std::int64_t now_ns) const noexcept {
  return controller_ && *controller_ == id && now_ns - controller_last_ns_ <= config_.control_timeout_ns;
}

std::optional<DropReason> CommandGate::check_teleop(std::string_view channel, const exc::teleop_cmd_t& msg,
                                                    std::int64_t now_ns, TeleopCommand& out) {
  auto verdict = admit(channel, msg, out, &Client::last_teleop_seq, &to_teleop_command);
  if (!verdict && !holds_control(out.client, now_ns)) verdict = DropReason::kNotController;
  if (verdict) {
    bump(*verdict);
    return verdict;
  }
  controller_last_ns_ = now_ns;
  out.receive_time_ns = now_ns;
  accepted_teleop_.fetch_add(1, std::memory_order_relaxed);
  return std::nullopt;
}

std::optional<DropReason> CommandGate::check_task(std::string_view channel, const exc::task_cmd_t& msg,
                                                  std::int64_t now_ns, TaskCommand& out) {
  auto verdict = admit(channel, msg, out, &Client::last_task_seq, &to_task_command);
  if (!verdict) {
    const bool holder = holds_control(out.client, now_ns);
    const bool free = !controller(now_ns).has_value();
    switch (out.kind) {
      case TaskKind::kEnable:
        if (holder || free) {
          controller_ = out.client;
          controller_last_ns_ = now_ns;
        } else {
          verdict = DropReason::kNotController;
        }
        break;
      case TaskKind::kDisable:
        if (holder) controller_.reset();
        break;  // a stop from anyone authenticated is always let through
      case TaskKind::kCancel:
        if (holder) controller_last_ns_ = now_ns;
        break;
      case TaskKind::kDig:
      case TaskKind::kGrade:
      case TaskKind::kTrajectory:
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
  return c;
}

}  // namespace exc::lcm
