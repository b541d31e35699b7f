// The one lock-step rig: the simulated excavator driven by the daemon's own ControlLoop
// (LockstepRig), or open-loop by PLC command frames written here (PlcRig). exc-bench, the daemon's
// closed-loop and wire tests and the calibration tests all build their daemon with it, so a figure
// and the test that holds it run the same loop on the same plant the same way.
//
// LockstepRig: the ControlLoop that excavatord runs, talking CAN frames to the SimBus exactly as it
// would to the machine. Commands are injected where the LCM receiver would post them (already
// authenticated: InjectedCommands), or, in WireRig, come signed over memq:// through the real
// CommandReceiver. Time is simulated time; the loop gets sim.now_ns() as its clock. Ground truth
// (sim.truth()) is read by the rig's user only, never by the loop. The daemon's LoopRunner steps it
// and owns the period: the machine file's plc.command_period_s.
// PlcRig sends its frames at a period it is given (the machine file's, via machine_period_ns()).
//
// Both rigs can step in 1 ms sub-steps between control cycles (substep()), so latencies and step
// responses are resolved to the plant's MuJoCo step, not just to the control period.
//
// Lock-step runs are seeded and deterministic: the same plant, machine file and seed give the same
// run bit for bit. Bench and test code: construction allocates and may throw; the loop inside is
// the daemon's own real-time code.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "control_loop.hpp"
#include "exc/calib/machine_link.hpp"
#include "exc/can/j1939.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/sim/sim_bus.hpp"
#include "loop_runner.hpp"

namespace exc::rig {

inline constexpr std::int64_t kSubstepNs = 1'000'000;

/// The control period of a machine file [ns] (its plc.command_period_s).
std::int64_t machine_period_ns(const std::string& machine_file);

/// Commands as the LCM receiver thread would post them (already authenticated); reads never
/// allocate, so the alloc test can run the loop on them.
class InjectedCommands final : public daemon::CommandSource {
 public:
  /// `client` is the client id every command carries (and the one holding control).
  explicit InjectedCommands(std::string client = "exc-bench") : client_(std::move(client)) {}
  bool read_teleop(lcm::TeleopCommand& out) noexcept override;
  bool read_task(lcm::TaskCommand& out) noexcept override;
  [[nodiscard]] std::uint64_t dropped() const noexcept override { return 0; }

  /// A client streaming this teleop sample every cycle (streaming) or posting it once.
  void teleop(std::array<double, 3> axes, bool deadman, bool streaming = true,
              lcm::TeleopMode mode = lcm::TeleopMode::kJoint, bool bucket_lock = false);
  /// The client goes silent (radio link lost).
  void silence() noexcept;
  /// Posts a task command (params as task_cmd_t.lcm for the kind, as the gate passes them on:
  /// count and values already checked; more than the message holds are dropped); returns its seq.
  std::int64_t task(lcm::TaskKind kind, std::span<const double> params = {});
  std::int64_t task(lcm::TaskKind kind, std::initializer_list<double> params) {
    return task(kind, std::span<const double>(params.begin(), params.size()));
  }

 private:
  std::string client_;
  lcm::TeleopCommand teleop_{};
  bool fresh_ = false;
  bool streaming_ = false;
  std::array<lcm::TaskCommand, 8> tasks_{};
  std::size_t head_ = 0, tail_ = 0;
  std::int64_t task_seq_ = 0;
};

/// Keeps the last snapshots the loop published, and how many.
class RecordingSink final : public daemon::StateSink {
 public:
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override {
    last_state = s;
    ++states;
  }
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override {
    last_status = s;
    ++statuses;
  }
  lcm::ArmStateSnapshot last_state{};
  lcm::TaskStatusSnapshot last_status{};
  std::int64_t states = 0, statuses = 0;
};

/// The SimBus with the newest PLC command frame the daemon sent, and how many it sent (the duties
/// on the bus, as the PLC receives them).
class TapBus final : public can::CanBus {
 public:
  explicit TapBus(sim::SimBus& sim) : sim_(sim) {}
  can::IoStatus send(const can::CanFrame& f) noexcept override;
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

/// The few ways the rigs' users differ.
struct RigOptions {
  std::string client = "exc-bench";  ///< the injected commands' client id
  /// The loop talks to the SimBus through a TapBus (LockstepRig::tap records the PLC frames).
  bool tap_plc_frames = false;
  /// Where the loop reads commands and publishes state instead of the rig's InjectedCommands and
  /// RecordingSink (WireRig: the CommandReceiver's mailboxes); nullptr = the rig's own.
  daemon::CommandSource* source = nullptr;
  daemon::StateSink* sink = nullptr;
};

/// The daemon's ControlLoop in lock-step with the simulated plant.
struct LockstepRig {
  /// The machine file the daemon believes, made from the plant (e.g. with its true arm).
  using MachineFor = std::function<core::MachineConfig(const sim::SimBus&)>;

  /// The plant (a plant file, or a PlantConfig such as a family member), the machine file, the seed.
  LockstepRig(const std::string& plant_file, const core::MachineConfig& machine, std::uint64_t seed,
              RigOptions options = {});
  LockstepRig(sim::PlantConfig plant, const core::MachineConfig& machine, std::uint64_t seed,
              RigOptions options = {});
  LockstepRig(const std::string& plant_file, std::uint64_t seed, const MachineFor& machine_for,
              RigOptions options = {});
  LockstepRig(sim::PlantConfig plant, std::uint64_t seed, const MachineFor& machine_for,
              RigOptions options = {});

  /// One lock-step control cycle: loop.cycle(now), then the rest of the period in one go.
  void cycle() noexcept { runner.step(); }
  /// The loop's cycle at the current time only; then substep() substeps_per_cycle() times (the
  /// last sub-step ends the period).
  void cycle_only() noexcept { runner.cycle(); }
  /// Advances the plant by 1 ms within the period.
  void substep() noexcept { runner.advance_within(kSubstepNs); }
  [[nodiscard]] int substeps_per_cycle() const noexcept {
    return static_cast<int>(runner.period_ns() / kSubstepNs);
  }
  /// n control cycles, lock-step.
  void run(std::int64_t n) noexcept { runner.run(n); }
  /// The cycles that make `seconds` at the runner's period.
  void run_s(double seconds) noexcept { runner.run_s(seconds); }
  [[nodiscard]] double period_s() const noexcept { return runner.period_s(); }
  /// Lets the sensors report, enables (kEnable + teleop with the deadman held, sticks centred)
  /// and waits for the PLC. Returns whether the supervisor then allows joint teleop.
  bool engage();
  /// The daemon's newest published duties are all zero (the rig's own sink).
  [[nodiscard]] bool neutral() const noexcept;
  [[nodiscard]] double t_s() const noexcept { return static_cast<double>(sim.now_ns()) * 1e-9; }

  sim::SimBus sim;
  core::MachineConfig machine;
  TapBus tap;
  InjectedCommands commands;
  RecordingSink sink;
  daemon::ControlLoop loop;
  daemon::LoopRunner runner;
};

/// The loop's side of the receiver, as the daemon's LcmIo: commands from its mailboxes, the
/// published daemon time noted for the gate's age rule, every published task state kept.
class WireIo final : public daemon::CommandSource, public daemon::StateSink {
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

/// The station's end of WireRig and the receiver between it and the loop, built before the
/// rig's loop (which reads from io). `clock` is the receiver's: the rig's simulated time.
struct WireStation {
  explicit WireStation(lcm::NanoClock clock);
  lcm::LcmTransport transport;
  lcm::Key key;
  lcm::CommandReceiver rx;
  WireIo io;
};

/// The daemon on the wire, in one process: signed task_cmd_t / teleop_cmd_t from an operator's
/// station through the real CommandReceiver (its CommandGate: MAC, session, daemon time, seq,
/// control) over memq:// into the loop, in lock-step. The receiver's clock is the simulation's,
/// so the gate and the loop judge ages in one clock domain, as on the machine. The loop talks to
/// the plant through the tap (the duties on the bus).
struct WireRig : WireStation, LockstepRig {
  /// The default plant (sim::default_plant_path()) of `seed`, the machine file made from it.
  WireRig(std::uint64_t seed, const MachineFor& machine_for);

  // seq from the daemon time in microseconds (as exc-teleop), one counter for every client id
  // here: the gate only needs each client's to increase.
  std::int64_t next_seq();
  /// A task command signed for this session, echoing the newest EXC_STATE time heard.
  exc::task_cmd_t signed_task(std::int8_t kind, std::vector<double> p = {}, const char* client = "station");
  /// Publishes on the task channel; std::runtime_error when the transport refuses.
  void send(const exc::task_cmd_t& m);
  void task(std::int8_t kind, std::vector<double> p = {}) { send(signed_task(kind, std::move(p))); }
  /// The station's teleop sample: deadman held, sticks centred.
  void teleop_deadman();
  /// One cycle with the station streaming the deadman (centred sticks) before it.
  void cycle();
  void cycles(int n) {
    for (int i = 0; i < n; ++i) cycle();
  }
  void run_s(double s);
  void engage();

  std::int64_t last_seq = 0;
};

/// The calibration procedures' MachineLink (exc/calib/machine_link.hpp) over a LockstepRig: what
/// LcmMachineLink gives against excavatord, in-process and in lock-step. advance() is one control
/// cycle; a teleop sample is posted once, as the LCM receiver posts one (the loop stamps it when
/// it reads it, so the daemon's teleop timeout applies as on the wire); the snapshots the loop
/// publishes are read through the same EXC_STATE / EXC_TASK_STATUS conversion as over LCM; the
/// truth is the SimBus's (EXC_SIM_TRUTH).
class RigLink final : public calib::MachineLink {
 public:
  explicit RigLink(LockstepRig& rig) : rig_(rig) {}
  bool advance() override;
  bool send_teleop(const std::array<double, 3>& axes, bool deadman) override;
  std::int64_t send_task(int kind, std::span<const double> params = {}) override;
  [[nodiscard]] std::string describe() const override;

 private:
  LockstepRig& rig_;
  std::int64_t last_seq_ = -1;
  std::int64_t last_status_time_ns_ = -1;
};

/// One PLC command frame on `bus`: the duties [-1, 1] scaled to the wire, the alive counter
/// (advanced, 4 bits), the enable bit. The open-loop rigs' only way to command the valves.
void send_plc_command(can::CanBus& bus, const std::array<double, 3>& duty, bool enable,
                      std::uint8_t& counter) noexcept;

/// The plant driven open-loop by the rig's own PLC command frames (stroke times, sweeps).
class PlcRig {
 public:
  /// Command frames every `period_ns` (machine_period_ns() of the machine file).
  PlcRig(const std::string& plant_file, std::uint64_t seed, std::int64_t period_ns);
  PlcRig(sim::PlantConfig plant, std::uint64_t seed, std::int64_t period_ns);

  /// Sends one command frame (alive counter advancing) and drains the frames the bus has for us.
  void command(const std::array<double, 3>& duty, bool enable) noexcept;
  /// Sends neutral with enable clear, then with enable set (the PLC's rising edge) and checks
  /// that the PLC reports enabled.
  bool enable();
  /// Advances the plant by one command period.
  void advance_period() noexcept { sim.advance(period_ns_); }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] double period_s() const noexcept { return static_cast<double>(period_ns_) * 1e-9; }
  [[nodiscard]] int substeps_per_period() const noexcept { return static_cast<int>(period_ns_ / kSubstepNs); }

  sim::SimBus sim;

 private:
  std::int64_t period_ns_;
  std::uint8_t counter_ = 0;
  std::array<can::CanFrame, 256> rx_{};
};

/// The plant of `plant_file` with the soil's forces switched off (cutting, bearing, damping 0): the
/// arm moves in air wherever the bucket goes. The boom's lower stop puts the stick end below ground
/// level, so no-load strokes and steps over the whole range need this (on a machine: over a pit).
sim::PlantConfig plant_without_soil(const std::string& plant_file);

}  // namespace exc::rig
