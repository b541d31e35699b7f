// The daemon on the wire, in one process: signed task_cmd_t / teleop_cmd_t from an operator's
// station through the real CommandReceiver (its CommandGate: MAC, session, daemon time, seq,
// control) over memq:// into the ControlLoop on the simulated excavator, in lock-step. The
// receiver's clock is the simulation's, so the gate and the loop judge ages in one clock domain,
// as on the machine. A tap on the SimBus keeps the newest PLC command frame (the duties on the
// bus). Shared by the wire tests of test/daemon and test/lcm.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "control_loop.hpp"
#include "exc/can/j1939.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/sim/sim_bus.hpp"
#include "loop_runner.hpp"

namespace exc::daemon::testing {

/// The SimBus with the newest PLC command frame the daemon sent, and how many it sent.
class TapBus final : public can::CanBus {
 public:
  explicit TapBus(sim::SimBus& sim) : sim_(sim) {}
  can::IoStatus send(const can::CanFrame& f) noexcept override {
    can::PlcCommand c;
    if (can::decode_plc_command(f, c) == can::DecodeStatus::kOk) {
      last_duty = c.duty;
      ++commands;
    }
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
  std::int64_t commands = 0;

 private:
  sim::SimBus& sim_;
};

/// The loop's side of the receiver, as the daemon's LcmIo: commands from its mailboxes, the
/// published daemon time noted for the gate's age rule, every published task state kept.
class WireIo final : public CommandSource, public StateSink {
 public:
  explicit WireIo(lcm::CommandReceiver& rx) : rx_(rx) {}
  bool read_teleop(lcm::TeleopCommand& out) noexcept override { return rx_.try_read(out); }
  bool read_task(lcm::TaskCommand& out) noexcept override { return rx_.try_read(out); }
  [[nodiscard]] std::uint64_t dropped() const noexcept override { return rx_.counts().gate.dropped_total(); }
  void answer(const lcm::CommandVerdict& v) noexcept override { (void)rx_.post_verdict(v); }
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override {
    state = s;
    rx_.note_daemon_time(s.time_ns);
  }
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override {
    status = s;
    statuses.push_back(s.state);
  }
  lcm::ArmStateSnapshot state{};
  lcm::TaskStatusSnapshot status{};
  std::vector<std::int8_t> statuses;

 private:
  lcm::CommandReceiver& rx_;
};

/// The rig: plant (seed), the machine file the daemon believes (made from the plant, e.g. with
/// its true arm), and the station's signed commands.
struct WireRig {
  using MachineFor = std::function<core::MachineConfig(const sim::SimBus&)>;
  WireRig(std::uint64_t seed, const MachineFor& machine_for)
      : sim(sim::default_plant_path(), seed),
        machine(machine_for(sim)),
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
  /// A task command signed for this session, echoing the newest EXC_STATE time heard.
  exc::task_cmd_t signed_task(std::int8_t kind, std::vector<double> p = {}, const char* client = "station") {
    exc::task_cmd_t m{};
    m.seq = next_seq();
    m.client_id = client;
    m.session_id = rx.session_id();
    m.daemon_time_ns = io.state.time_ns;
    m.kind = kind;
    m.num_params = static_cast<std::int16_t>(p.size());
    m.params = std::move(p);
    lcm::sign(key, lcm::kTaskChannel, m);
    return m;
  }
  void send(const exc::task_cmd_t& m) { ASSERT_TRUE(lcm::publish_message(transport, lcm::kTaskChannel, m)); }
  void task(std::int8_t kind, std::vector<double> p = {}) { send(signed_task(kind, std::move(p))); }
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

}  // namespace exc::daemon::testing
