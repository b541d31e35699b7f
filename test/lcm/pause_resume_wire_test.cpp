// KIND_PAUSE / KIND_RESUME over the wire: signed task_cmd_t and teleop_cmd_t through the real
// CommandReceiver (its CommandGate: MAC, session, daemon time, seq, control) over memq:// into the
// daemon's ControlLoop on the simulated excavator, in lock-step (as
// test/daemon/trajectory_wire_test.cpp). Judged by the plant's truth (the true tip) and by the
// PLC command frames on the bus.
//
// The dig is paused in its first phase (the approach through the air to the excavation point):
// that phase moves the arm on every plant and soil, so the pause is judged on a moving arm
// whatever becomes of the later phases on the current soil (issue 13).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "control_loop.hpp"
#include "exc/can/j1939.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/sim/sim_bus.hpp"
#include "loop_runner.hpp"

namespace exc::daemon {
namespace {

/// The SimBus with the newest PLC command frame the daemon sent (the duties on the bus).
class TapBus final : public can::CanBus {
 public:
  explicit TapBus(sim::SimBus& sim) : sim_(sim) {}
  can::IoStatus send(const can::CanFrame& f) noexcept override {
    can::PlcCommand c;
    if (can::decode_plc_command(f, c) == can::DecodeStatus::kOk) last_duty = c.duty;
    return sim_.send(f);
  }
  can::IoStatus receive(can::CanFrame& f, std::int64_t timeout_ns) noexcept override {
    return sim_.receive(f, timeout_ns);
  }
  std::size_t drain(std::span<can::CanFrame> out) noexcept override { return sim_.drain(out); }
  [[nodiscard]] can::BusStats stats() const noexcept override { return sim_.stats(); }
  [[nodiscard]] can::BusState state() const noexcept override { return sim_.state(); }
  [[nodiscard]] bool neutral() const { return last_duty[0] == 0 && last_duty[1] == 0 && last_duty[2] == 0; }
  std::array<std::int16_t, 3> last_duty{};

 private:
  sim::SimBus& sim_;
};

/// The loop's side of the receiver, as the daemon's LcmIo.
class WireIo final : public CommandSource, public StateSink {
 public:
  explicit WireIo(lcm::CommandReceiver& rx) : rx_(rx) {}
  bool read_teleop(lcm::TeleopCommand& out) noexcept override { return rx_.try_read(out); }
  bool read_task(lcm::TaskCommand& out) noexcept override { return rx_.try_read(out); }
  [[nodiscard]] std::uint64_t dropped() const noexcept override { return rx_.counts().gate.dropped_total(); }
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override {
    state = s;
    rx_.note_daemon_time(s.time_ns);
  }
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override { status = s; }
  lcm::ArmStateSnapshot state{};
  lcm::TaskStatusSnapshot status{};

 private:
  lcm::CommandReceiver& rx_;
};

// The daemon with the arm commissioned (the plant's true arm parameters, what exc-calibrate-arm
// finds to < 3 cm), so the dig is planned where the plant's soil is.
core::MachineConfig commissioned(const sim::SimBus& bus) {
  core::MachineConfig m = core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  m.arm = bus.true_arm_parameters();
  return m;
}

struct WireRig {
  WireRig()
      : sim(sim::default_plant_path(), 42),
        machine(commissioned(sim)),
        tap(sim),
        transport("memq://"),
        key(lcm::Key::generate()),
        rx(transport, key, lcm::ReceiverConfig{}, [this] { return sim.now_ns(); }),
        io(rx),
        loop(machine, tap, io, io),
        runner(loop, control_period_ns(machine), sim, Pacing::kLockstep) {}

  // seq from the daemon time in microseconds (as exc-teleop), one counter for every client id
  // here: the gate only needs each client's to increase.
  std::int64_t next_seq() {
    const std::int64_t s = std::max(last_seq + 1, io.state.time_ns / 1000);
    last_seq = s;
    return s;
  }
  exc::task_cmd_t signed_task(std::int8_t kind, const char* client = "station") {
    exc::task_cmd_t m{};
    m.seq = next_seq();
    m.client_id = client;
    m.session_id = rx.session_id();
    m.daemon_time_ns = io.state.time_ns;
    m.kind = kind;
    m.num_params = 0;
    lcm::sign(key, lcm::kTaskChannel, m);
    return m;
  }
  void send(const exc::task_cmd_t& m) { ASSERT_TRUE(lcm::publish_message(transport, lcm::kTaskChannel, m)); }
  void task(std::int8_t kind, std::vector<double> p = {}) {
    exc::task_cmd_t m{};
    m.seq = next_seq();
    m.client_id = "station";
    m.session_id = rx.session_id();
    m.daemon_time_ns = io.state.time_ns;
    m.kind = kind;
    m.num_params = static_cast<std::int16_t>(p.size());
    m.params = std::move(p);
    lcm::sign(key, lcm::kTaskChannel, m);
    send(m);
  }
  void teleop_deadman() {
    exc::teleop_cmd_t m{};
    m.seq = next_seq();
    m.client_id = "station";
    m.session_id = rx.session_id();
    m.daemon_time_ns = io.state.time_ns;
    m.mode = exc::teleop_cmd_t::MODE_JOINT;
    m.deadman = true;
    lcm::sign(key, lcm::kTeleopChannel, m);
    ASSERT_TRUE(lcm::publish_message(transport, lcm::kTeleopChannel, m));
  }
  /// One cycle with the station streaming the deadman (centred sticks) before it.
  void cycle() {
    teleop_deadman();
    while (rx.poll(0) > 0) {
    }
    runner.step();
  }
  void cycles(int n) {
    for (int i = 0; i < n; ++i) cycle();
  }
  void run_s(double s) { cycles(static_cast<int>(std::lround(s / runner.period_s()))); }
  void engage() {
    runner.run_s(0.3);  // the sensors report
    cycle();            // EXC_STATE heard: the station knows the daemon time
    task(exc::task_cmd_t::KIND_ENABLE);
    cycles(10);
  }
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

  sim::SimBus sim;
  core::MachineConfig machine;
  TapBus tap;
  lcm::LcmTransport transport;
  lcm::Key key;
  lcm::CommandReceiver rx;
  WireIo io;
  ControlLoop loop;
  LoopRunner runner;
  std::int64_t last_seq = 0;
};

TEST(PauseResumeWire, APausedDigHoldsOnItsPathAndResumesFromThere) {
  WireRig r;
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
  WireRig r;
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
  WireRig r;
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
  WireRig r;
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
  WireRig r;
  r.dig_and_move();
  r.send(r.signed_task(exc::task_cmd_t::KIND_PAUSE, "supervisor"));
  r.cycle();
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE});
  EXPECT_EQ(int{r.io.status.state}, int{exc::task_status_t::STATE_RUNNING}) << r.io.status.message.data();
  r.run_s(1.5);
  EXPECT_LT(r.tip_speed_over(0.5), 0.01);
  const std::uint64_t not_controller = r.dropped(lcm::DropReason::kNotController);
  r.send(r.signed_task(exc::task_cmd_t::KIND_RESUME, "supervisor"));
  r.cycle();
  EXPECT_EQ(r.dropped(lcm::DropReason::kNotController), not_controller + 1);
  EXPECT_EQ(int{r.io.status.kind}, int{exc::task_cmd_t::KIND_PAUSE}) << "the resume reached the loop";
  EXPECT_LT(r.tip_speed_over(1.0), 0.01) << "resumed by a client without control";
  EXPECT_TRUE(r.loop.task_running());
}

TEST(PauseResumeWire, UnsignedOrGarbledPausesAndResumesNeverReachTheLoop) {
  WireRig r;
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
