// Hand-over between two operator stations, over the wire: signed task_cmd_t and teleop_cmd_t of
// two clients through the real CommandReceiver (its CommandGate keeps the control epoch) over
// memq:// into the daemon's ControlLoop on the simulated excavator, in lock-step. Judged by the
// plant's truth (the boom angle) and by the PLC command frames on the bus.
//
// The rule (docs/SAFETY.md "Starting motion", supervisor rule 8): after a change of holder the new
// holder's motion waits for a centred-sticks sample of its OWN. Station A's last sample (centred,
// deadman held) is still fresh in the loop when B enables ~100 ms later; it must not arm B.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "exc/control/modes.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"

namespace exc::daemon {
namespace {

using rig::WireRig;

struct Rig : WireRig {
  Rig()
      : WireRig(11, [](const sim::SimBus&) {
          return core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
        }) {}

  /// One teleop sample of `client` (joint mode), signed for this session.
  void teleop_of(const char* client, std::array<double, 3> axes, bool deadman) {
    exc::teleop_cmd_t m{};
    m.seq = next_seq();
    m.client_id = client;
    m.session_id = rx.session_id();
    m.daemon_time_ns = io.state.time_ns;
    m.mode = exc::teleop_cmd_t::MODE_JOINT;
    m.deadman = deadman;
    for (std::size_t k = 0; k < 3; ++k) m.axes[k] = axes[k];
    lcm::sign(key, lcm::kTeleopChannel, m);
    ASSERT_TRUE(lcm::publish_message(transport, lcm::kTeleopChannel, m));
  }
  void task_of(const char* client, std::int8_t kind) { send(signed_task(kind, {}, client)); }
  /// One control cycle after everything sent so far went through the receiver.
  void step() {
    while (rx.poll(0) > 0) {
    }
    runner.step();
  }
  [[nodiscard]] double boom() const { return sim.truth().theta_rad[0]; }
};

TEST(HandOverWire, TheNewHoldersDeflectedFirstSampleDoesNotMoveTheArm) {
  Rig r;
  r.runner.run_s(0.3);  // the sensors report
  // Station A: deadman held, sticks centred, enables and holds control.
  r.teleop_of("A", {0, 0, 0}, true);
  r.step();
  r.task_of("A", exc::task_cmd_t::KIND_ENABLE);
  for (int i = 0; i < 20; ++i) {
    r.teleop_of("A", {0, 0, 0}, true);
    r.step();
  }
  ASSERT_TRUE(r.io.state.enabled) << r.io.status.message.data();
  // A hands over: its last sample is centred with the deadman held, then it releases control.
  r.teleop_of("A", {0, 0, 0}, true);
  r.step();
  r.task_of("A", exc::task_cmd_t::KIND_DISABLE);
  r.step();
  ASSERT_FALSE(r.io.state.enabled);
  // ~100 ms later B enables (A's sample is still younger than the teleop timeout), and B's first
  // sample is a deflected boom stick, held for 2 s.
  for (int i = 0; i < 9; ++i) r.step();
  r.task_of("B", exc::task_cmd_t::KIND_ENABLE);
  r.step();
  ASSERT_TRUE(r.io.state.enabled) << "B's enable: " << r.io.status.message.data();
  const double boom0 = r.boom();
  bool moved_frames = false;
  for (int i = 0; i < 200; ++i) {
    r.teleop_of("B", {0.8, 0, 0}, true);
    r.step();
    if (!r.tap.neutral()) moved_frames = true;
  }
  const double drift = std::abs(r.boom() - boom0);
  std::printf("hand-over: B deflected for 2 s before centring: true boom moved %.4f rad\n", drift);
  EXPECT_FALSE(moved_frames) << "a PLC frame with a duty before B centred its sticks";
  EXPECT_LT(drift, 0.005);
  EXPECT_EQ(r.io.state.fault_code, static_cast<std::int32_t>(control::Fault::kSticksNotCentred))
      << r.io.state.fault_text.data();
  // B centres: armed; its deflection now drives (the rule is not a lock-out).
  r.teleop_of("B", {0, 0, 0}, true);
  r.step();
  r.teleop_of("B", {0, 0, 0}, true);
  r.step();
  const double boom1 = r.boom();
  for (int i = 0; i < 100; ++i) {
    r.teleop_of("B", {0.8, 0, 0}, true);
    r.step();
  }
  EXPECT_GT(std::abs(r.boom() - boom1), 0.02) << "B's centred sample did not arm B";
}

}  // namespace
}  // namespace exc::daemon
