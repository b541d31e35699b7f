// The loop's verdicts on task commands, answered on EXC_REPLY: signed task_cmd_t through the real
// CommandReceiver over memq:// into the daemon's ControlLoop on the simulated excavator, in
// lock-step (the wire rig of the pause / resume test). Each command gets one answer, signed with
// the station's key: accepted, or refused with the reason the supervisor or the task layer gave
// (the same words EXC_TASK_STATUS carries), or by the gate (not the holder). Motion is judged by
// the plant's truth: a refused command moves nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "exc/command_reply_t.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"

namespace exc::daemon {
namespace {

using rig::WireRig;

constexpr std::int8_t kAccepted = exc::command_reply_t::RESULT_ACCEPTED;
constexpr std::int8_t kRejected = exc::command_reply_t::RESULT_REJECTED;
constexpr std::int8_t kNotController = exc::command_reply_t::RESULT_NOT_CONTROLLER;

core::MachineConfig commissioned(const sim::SimBus& bus) {
  core::MachineConfig m = core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  m.arm = bus.true_arm_parameters();
  return m;
}

struct Rig : WireRig {
  Rig() : WireRig(42, commissioned) {
    transport.subscribe(lcm::kReplyChannel, [this](std::string_view, std::span<const std::uint8_t> b) {
      exc::command_reply_t m;
      if (lcm::verify_received(key, lcm::kReplyChannel, b) && lcm::decode_message(b, m)) {
        answers.push_back(m);
      } else {
        ++unverified;
      }
    });
  }
  /// Sends a task and runs until its answer came (at most 10 cycles); the answer, or an empty one.
  exc::command_reply_t ask(std::int8_t kind, std::vector<double> p = {}, const char* client = "station") {
    const exc::task_cmd_t m = signed_task(kind, std::move(p), client);
    send(m);
    for (int i = 0; i < 10; ++i) {
      cycle();
      for (const auto& a : answers) {
        if (a.seq == m.seq && a.channel == lcm::kTaskChannel) {
          status_message = io.status.task_seq == m.seq ? std::string(io.status.message.data()) : "";
          return a;
        }
      }
    }
    return {};
  }
  [[nodiscard]] double tip_moved_over(double s) {
    const double x = sim.truth().tip_m[0], z = sim.truth().tip_m[1];
    run_s(s);
    return std::hypot(sim.truth().tip_m[0] - x, sim.truth().tip_m[1] - z);
  }
  std::vector<exc::command_reply_t> answers;
  int unverified = 0;
  std::string status_message;  // EXC_TASK_STATUS's message about the answered command
};

TEST(CommandVerdicts, TheLoopAnswersEveryTaskWithItsFateAndItsReason) {
  Rig r;
  r.cycle();  // EXC_STATE heard; the inclinometers have not reported yet
  // 1. The supervisor refuses an enable with no valid pose: REJECTED with its reason.
  exc::command_reply_t a = r.ask(exc::task_cmd_t::KIND_ENABLE);
  ASSERT_EQ(a.seq != 0, true) << "no answer to the enable";
  EXPECT_EQ(int{a.result}, int{kRejected}) << a.reason;
  EXPECT_FALSE(a.reason.empty());
  EXPECT_EQ(a.reason, r.status_message) << "the answer and EXC_TASK_STATUS disagree";
  EXPECT_EQ(a.session_id, r.rx.session_id());
  EXPECT_EQ(int{a.kind}, int{exc::task_cmd_t::KIND_ENABLE});
  EXPECT_FALSE(r.io.state.enabled);

  // 2. With the sensors reporting: accepted, and enabled.
  r.runner.run_s(0.3);
  r.cycle();
  a = r.ask(exc::task_cmd_t::KIND_ENABLE);
  EXPECT_EQ(int{a.result}, int{kAccepted}) << a.reason;
  EXPECT_EQ(a.reason, "enabled");
  r.cycles(5);
  EXPECT_TRUE(r.io.state.enabled);

  // 3. The task layer refuses a dig out of reach, with its reason, and nothing moves.
  a = r.ask(exc::task_cmd_t::KIND_DIG, {1e3, 0.0, 0.3});
  EXPECT_EQ(int{a.result}, int{kRejected}) << a.reason;
  EXPECT_FALSE(a.reason.empty());
  EXPECT_EQ(a.reason, r.status_message);
  EXPECT_LT(r.tip_moved_over(1.0), 0.002) << "a refused dig moved the arm (truth)";

  // 4. A pause with nothing to pause: REJECTED with the task layer's words.
  a = r.ask(exc::task_cmd_t::KIND_PAUSE);
  EXPECT_EQ(int{a.result}, int{kRejected});
  EXPECT_EQ(a.reason, "rejected: pause: no dig or grade running");

  // 5. Another station's enable while "station" holds control: refused by the gate, who holds it.
  a = r.ask(exc::task_cmd_t::KIND_ENABLE, {}, "other");
  EXPECT_EQ(int{a.result}, int{kNotController});
  EXPECT_EQ(a.reason, "refused: client 'station' holds control");
  EXPECT_EQ(a.client_id, "other");

  // 6. Its stop is carried out: accepted, and the machine is disabled.
  a = r.ask(exc::task_cmd_t::KIND_DISABLE, {}, "other");
  EXPECT_EQ(int{a.result}, int{kAccepted}) << a.reason;
  r.cycles(3);
  EXPECT_FALSE(r.io.state.enabled);

  // One answer per task command, every answer signed with the station's key.
  const auto tasks = std::count_if(r.answers.begin(), r.answers.end(),
                                   [](const auto& x) { return x.channel == lcm::kTaskChannel; });
  EXPECT_EQ(tasks, 6);
  EXPECT_EQ(r.unverified, 0);
}

}  // namespace
}  // namespace exc::daemon
