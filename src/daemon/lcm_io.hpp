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
  [[nodiscard]] std::uint64_t dropped() const noexcept override {
    const lcm::ReceiverCounts c = receiver_.counts();
    return c.gate.dropped_total() + c.task_queue_full;
  }
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override {
    publisher_.try_publish(s);
    console_.write(s);
  }
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override {
    publisher_.try_publish(s);
    console_status_.write(s);
  }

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
