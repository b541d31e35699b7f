// The loop's CommandSource and StateSink over the LCM threads of exc_lcm: commands come from the
// CommandReceiver's wait-free mailboxes, state goes to the StatePublisher's triple buffer and to
// the console's. Every call here is wait-free and allocation-free.
#pragma once

#include "control_loop.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/realtime_buffer.hpp"
#include "exc/lcm/state_publisher.hpp"

namespace exc::daemon {

class LcmIo final : public CommandSource, public StateSink {
 public:
  LcmIo(lcm::CommandReceiver& receiver, lcm::StatePublisher& publisher) noexcept
      : receiver_(receiver), publisher_(publisher) {}

  bool read_teleop(lcm::TeleopCommand& out) noexcept override { return receiver_.try_read(out); }
  bool read_task(lcm::TaskCommand& out) noexcept override { return receiver_.try_read(out); }
  /// EXC_STATE.commands_dropped: the drops that tell of trouble (every reason but
  /// not_controller, which an idle station streaming before its enable causes at 50 Hz) plus the
  /// accepted tasks the loop's queue had no room for.
  [[nodiscard]] std::uint64_t dropped() const noexcept override {
    const lcm::ReceiverCounts c = receiver_.counts();
    return c.gate.dropped_abnormal() + c.task_queue_full;
  }
  /// The loop's verdict goes back to the receiver thread, which signs and publishes the answer.
  void answer(const lcm::CommandVerdict& v) noexcept override { (void)receiver_.post_verdict(v); }
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override {
    // The LCM side's part of EXC_STATE: the session id and the drops by reason. The daemon time
    // is noted before it goes out, so a client's echo of it is never "ahead" at the gate.
    lcm::ArmStateSnapshot out = s;
    out.session_id = receiver_.session_id();
    const lcm::ReceiverCounts c = receiver_.counts();
    for (std::size_t i = 0; i < lcm::kDropReasonCount; ++i)
      out.dropped_by_reason[i] = static_cast<std::int64_t>(c.gate.dropped[i]);
    out.dropped_queue_full = static_cast<std::int64_t>(c.task_queue_full);
    out.commands_lost = static_cast<std::int64_t>(c.gate.lost_teleop);
    out.receive_buffer_drops = c.receive_buffer_drops;
    receiver_.note_daemon_time(s.time_ns);
    publisher_.try_publish(out);
    console_.write(out);
  }
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override {
    publisher_.try_publish(s);
    console_status_.write(s);
  }

  void publish_guidance(const lcm::GuidanceSnapshot& g) noexcept override { publisher_.try_publish(g); }

  /// The console thread's side: the newest state (and task status) since its last read.
  bool read_console(lcm::ArmStateSnapshot& out) noexcept { return console_.try_read(out); }
  bool read_console(lcm::TaskStatusSnapshot& out) noexcept { return console_status_.try_read(out); }

 private:
  lcm::CommandReceiver& receiver_;
  lcm::StatePublisher& publisher_;
  lcm::LatestValue<lcm::ArmStateSnapshot> console_;
  lcm::LatestValue<lcm::TaskStatusSnapshot> console_status_;
};

}  // namespace exc::daemon
