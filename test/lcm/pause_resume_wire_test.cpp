// KIND_PAUSE / KIND_RESUME over the wire: signed task_cmd_t and teleop_cmd_t through the real
// CommandReceiver (its CommandGate: MAC, session, daemon time, seq, control) over memq:// into the
// daemon's ControlLoop on the simulated excavator, in lock-step (as
// test/daemon/trajectory_wire_test.cpp). Judged by the plant's truth (the true tip) and by the
// PLC command frames on the bus.
//
// The dig is paused in its first phase (the approach through the air to the excavation point):
// that phase moves the arm on every plant and soil, so the pause is judged on a moving arm
// whatever becomes of the later phases on the current soil (docs/SOIL.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"

namespace exc::daemon {
namespace {

using rig::WireRig;

// The daemon with the arm commissioned (the plant's true arm parameters, what exc-calibrate-arm
// finds to < 3 cm), so the dig is planned where the plant's soil is.
core::MachineConfig commissioned(const sim::SimBus& bus) {
  core::MachineConfig m = core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  m.arm = bus.true_arm_parameters();
  return m;
}

struct Rig : WireRig {
  Rig() : WireRig(42, commissioned) {}
  /// Enables, starts a dig and runs it until the arm is moving on its path (truth tip speed).
  void dig_and_move() {
    engage();
    ASSERT_TRUE(io.state.enabled) << io.status.message.data();
    task(exc::task_cmd_t::KIND_DIG, {6.5, sim.truth().soil_surface_z_m, 0.3});
    for (int i = 0; i < 400 && tip_speed_over(0.1) < 0.1; ++i) {
    }
    ASSERT_TRUE(loop.task_running()) << io.status.message.data();
    ASSERT_GE(tip_speed_over(0.1), 0.1) << "the dig never moved the arm: " << io.status.message.data();
  }
  [[nodiscard]] std::array<double, 2> tip() const { return {sim.truth().tip_m[0], sim.truth().tip_m[1]}; }
  /// Runs `s` seconds and returns the true tip's mean speed over them [m/s].
  double tip_speed_over(double s) {
    const auto a = tip();
    run_s(s);
    const auto b = tip();
    return std::hypot(b[0] - a[0], b[1] - a[1]) / s;
  }
  [[nodiscard]] std::uint64_t dropped(lcm::DropReason r) const {
    return rx.counts().gate.dropped[static_cast<std::size_t>(r)];
  }
};

TEST(PauseResumeWire, APausedDigHoldsOnItsPathAndResumesFromThere) {
  Rig r;
  r.dig_and_move();
  r.task(exc::task_cmd_t::KIND_PAUSE);
  r.cycle();
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING}) << r.io.status.message.data();
  // The controller ramps the path rate to 0 in 0.5 s; the plant's valves lag behind the command.
  r.run_s(1.5);
  EXPECT_TRUE(r.loop.task_running());
  EXPECT_STREQ(r.io.status.message.data(), "dig cycle 1/1: paused");
  // The loop's own status (updated every cycle; EXC_TASK_STATUS goes out on a change).
  const double progress_paused = r.loop.task_status().progress;
  const double held = r.tip_speed_over(1.0);
  std::printf("paused: true tip speed %.4f m/s over 1 s, progress held at %.3f\n", held, progress_paused);
  EXPECT_LT(held, 0.01) << "the arm moved while paused";
  EXPECT_EQ(r.loop.task_status().progress, progress_paused) << "the path advanced while paused";
  EXPECT_TRUE(r.loop.task_running());

  r.task(exc::task_cmd_t::KIND_RESUME);
  r.cycle();
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_RESUME});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING}) << r.io.status.message.data();
  const double moving = r.tip_speed_over(1.5);
  std::printf("resumed: true tip speed %.4f m/s over 1.5 s, progress %.3f\n", moving,
              r.loop.task_status().progress);
  EXPECT_GT(moving, 0.05) << r.io.status.message.data();
  EXPECT_GT(r.loop.task_status().progress, progress_paused);
  EXPECT_NE(std::string(r.io.status.message.data()).find("dig cycle 1/1"), std::string::npos)
      << r.io.status.message.data();
}

TEST(PauseResumeWire, PauseOrResumeWithNoDigOrGradeIsRejectedWithTheReason) {
  Rig r;
  r.engage();
  const std::int64_t rejected = r.loop.counts().tasks_rejected;
  r.task(exc::task_cmd_t::KIND_PAUSE);
  r.cycles(2);
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.io.status.message.data(), "rejected: pause: no dig or grade running");
  r.task(exc::task_cmd_t::KIND_RESUME);
  r.cycles(2);
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_RESUME});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.io.status.message.data(), "rejected: resume: no dig or grade running");
  EXPECT_EQ(r.loop.counts().tasks_rejected, rejected + 2);
  EXPECT_TRUE(r.tap.neutral());
}

TEST(PauseResumeWire, APauseDuringATrajectoryIsRejectedAndTheTrajectoryGoesOn) {
  Rig r;
  r.engage();
  const core::JointVector th = r.loop.estimate().theta;
  r.task(exc::task_cmd_t::KIND_TRAJECTORY, {2.0, th[0] + 0.1, th[1] - 0.15, th[2] + 0.1});
  r.cycles(60);
  ASSERT_TRUE(r.loop.trajectory_running()) << r.io.status.message.data();
  r.task(exc::task_cmd_t::KIND_PAUSE);
  r.cycle();
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.io.status.message.data(), "rejected: pause: no dig or grade running");
  EXPECT_TRUE(r.loop.trajectory_running());
  EXPECT_FALSE(r.tap.neutral());
  r.cycle();  // the trajectory's own status again, as before the refusal
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_TRAJECTORY});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING});
  for (int i = 0; i < 400 && r.loop.trajectory_running(); ++i) r.cycle();
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_SUCCEEDED}) << r.io.status.message.data();
}

TEST(PauseResumeWire, AResumeWhileCancellingIsRejected) {
  Rig r;
  r.dig_and_move();
  r.task(exc::task_cmd_t::KIND_PAUSE);
  r.cycle();
  r.task(exc::task_cmd_t::KIND_CANCEL);
  r.cycle();
  r.task(exc::task_cmd_t::KIND_RESUME);
  r.cycle();
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_STREQ(r.io.status.message.data(), "rejected: resume: the task is cancelling");
  for (int i = 0; i < 400 && r.loop.task_running(); ++i) r.cycle();
  EXPECT_FALSE(r.loop.task_running());
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_CANCELLED}) << r.io.status.message.data();
}

// A pause is a stop: another authenticated client may send it (as CANCEL and DISABLE), but only
// the client holding control may resume.
TEST(PauseResumeWire, AnyAuthenticatedClientMayPauseOnlyTheControllerMayResume) {
  Rig r;
  r.dig_and_move();
  r.send(r.signed_task(exc::task_cmd_t::KIND_PAUSE, {}, "supervisor"));
  r.cycle();
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING}) << r.io.status.message.data();
  r.run_s(1.5);
  EXPECT_LT(r.tip_speed_over(0.5), 0.01);
  const std::uint64_t not_controller = r.dropped(lcm::DropReason::kNotController);
  r.send(r.signed_task(exc::task_cmd_t::KIND_RESUME, {}, "supervisor"));
  r.cycle();
  EXPECT_EQ(r.dropped(lcm::DropReason::kNotController), not_controller + 1);
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE}) << "the resume reached the loop";
  EXPECT_LT(r.tip_speed_over(1.0), 0.01) << "resumed by a client without control";
  EXPECT_TRUE(r.loop.task_running());
}

TEST(PauseResumeWire, UnsignedOrGarbledPausesAndResumesNeverReachTheLoop) {
  Rig r;
  r.dig_and_move();
  const std::int64_t accepted = r.loop.counts().tasks_accepted;
  // Unsigned.
  exc::task_cmd_t unsigned_pause = r.signed_task(exc::task_cmd_t::KIND_PAUSE);
  unsigned_pause.auth = exc::task_cmd_t::AUTH_NONE;
  r.send(unsigned_pause);
  // Signed, then the kind changed (a resume forged from a signed pause): the MAC no longer fits.
  exc::task_cmd_t forged = r.signed_task(exc::task_cmd_t::KIND_PAUSE);
  forged.kind = exc::task_cmd_t::KIND_RESUME;
  r.send(forged);
  // Signed, with a parameter added after signing.
  exc::task_cmd_t padded = r.signed_task(exc::task_cmd_t::KIND_PAUSE);
  padded.params = {1.0};
  padded.num_params = 1;
  r.send(padded);
  // Bytes cut short: undecodable.
  const exc::task_cmd_t whole = r.signed_task(exc::task_cmd_t::KIND_PAUSE);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(whole.getEncodedSize()));
  ASSERT_EQ(whole.encode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  bytes.resize(bytes.size() - 7);
  ASSERT_TRUE(r.transport.publish(lcm::kTaskChannel, bytes));
  // A signed pause with params (well signed, but malformed for its kind).
  exc::task_cmd_t with_params{};
  with_params.seq = r.next_seq();
  with_params.client_id = "station";
  with_params.session_id = r.rx.session_id();
  with_params.daemon_time_ns = r.io.state.time_ns;
  with_params.kind = exc::task_cmd_t::KIND_PAUSE;
  with_params.params = {0.5};
  with_params.num_params = 1;
  lcm::sign(r.key, lcm::kTaskChannel, with_params);
  r.send(with_params);

  const double moving = r.tip_speed_over(0.5);
  EXPECT_EQ(r.loop.counts().tasks_accepted, accepted) << "a refused command reached the loop";
  EXPECT_EQ(r.dropped(lcm::DropReason::kUnsigned), 1u);
  EXPECT_EQ(r.dropped(lcm::DropReason::kBadMac), 2u);
  EXPECT_EQ(r.dropped(lcm::DropReason::kMalformed), 2u);
  EXPECT_GT(moving, 0.05) << "the dig stopped on a refused pause";
  EXPECT_NE(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE});
}

}  // namespace
}  // namespace exc::daemon
