// exc-teleop's outgoing commands (see command_stream.hpp).
#include "command_stream.hpp"

#include <utility>

#include "exc/lcm/channels.hpp"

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

void CommandStream::stop(exc::lcm::TeleopMode mode, bool disable) {
  TeleopSample released;
  released.mode = mode;
  for (int i = 0; i < kStopSamples; ++i) send(released);
  if (disable) {
    exc::task_cmd_t msg{};
    msg.kind = exc::task_cmd_t::KIND_DISABLE;
    msg.num_params = 0;
    std::string why;
    send(msg, why);
  }
}

}  // namespace exc::teleop
