// A daemon on the simulated excavator, in-process and in lock-step: the ControlLoop that
// excavatord runs, talking CAN frames to the SimBus exactly as it would to the machine, with
// commands injected where the LCM receiver would post them (already authenticated). The loop is
// stepped by the daemon's own LoopRunner, which owns the period (the machine file's
// plc.command_period_s, or the one a test asks for) and advances the SimBus's time by it.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <utility>

#include "control_loop.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/sim/sim_bus.hpp"
#include "loop_runner.hpp"

namespace exc::daemon::testing {

/// Commands as the receiver thread would post them. A fixed ring, so reads never allocate.
class FakeCommands final : public CommandSource {
 public:
  bool read_teleop(lcm::TeleopCommand& out) noexcept override {
    if (!teleop_fresh_) return false;
    out = teleop_;
    if (!streaming_) teleop_fresh_ = false;
    return true;
  }
  bool read_task(lcm::TaskCommand& out) noexcept override {
    if (head_ == tail_) return false;
    out = tasks_[head_++ % tasks_.size()];
    return true;
  }
  [[nodiscard]] std::uint64_t dropped() const noexcept override { return 0; }

  /// A client streaming teleop every cycle (streaming) or one sample only.
  void teleop(std::array<double, 3> axes, bool deadman, bool streaming = true,
              lcm::TeleopMode mode = lcm::TeleopMode::kJoint, bool bucket_lock = false) {
    teleop_.seq++;
    teleop_.client.assign("test");
    teleop_.axes = axes;
    teleop_.deadman = deadman;
    teleop_.mode = mode;
    teleop_.bucket_lock = bucket_lock;
    teleop_fresh_ = true;
    streaming_ = streaming;
  }
  /// The client goes silent (radio link lost).
  void silence() {
    teleop_fresh_ = false;
    streaming_ = false;
  }
  void task(lcm::TaskKind kind) { task(kind, {}); }
  /// A task with parameters (as the gate passes them on: count and values already checked).
  void task(lcm::TaskKind kind, std::initializer_list<double> params) {
    lcm::TaskCommand t;
    t.seq = ++task_seq_;
    t.client.assign("test");
    t.kind = kind;
    for (double v : params) {
      if (static_cast<std::size_t>(t.num_params) < t.params.size())
        t.params[static_cast<std::size_t>(t.num_params++)] = v;
    }
    tasks_[tail_++ % tasks_.size()] = t;
  }

 private:
  lcm::TeleopCommand teleop_{};
  bool teleop_fresh_ = false;
  bool streaming_ = false;
  std::array<lcm::TaskCommand, 8> tasks_{};
  std::size_t head_ = 0, tail_ = 0;
  std::int64_t task_seq_ = 0;
};

/// Keeps the last snapshots the loop published.
class RecordingSink final : public StateSink {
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

/// The machine file, with its control period replaced when `period_s` > 0.
inline core::MachineConfig load_machine(const char* machine_file, double period_s) {
  core::MachineConfig m = core::load_machine_config(machine_file);
  if (period_s > 0) m.plc.command_period_s = period_s;
  return m;
}

inline constexpr const char* kDefaultMachineFile = EXC_SOURCE_DIR "/config/machines/ze205e.yaml";

struct Harness {
  /// `period_s` > 0 runs the loop at that period instead of the machine file's.
  explicit Harness(std::uint64_t seed = 42, const char* machine_file = kDefaultMachineFile,
                   double period_s = 0)
      : sim(sim::default_plant_path(), seed),
        machine(load_machine(machine_file, period_s)),
        loop(machine, sim, commands, sink),
        runner(loop, control_period_ns(machine), sim, Pacing::kLockstep) {}
  /// The machine file made from the plant (e.g. the shipped file with the plant's true arm).
  Harness(std::uint64_t seed, const std::function<core::MachineConfig(const sim::SimBus&)>& machine_for)
      : sim(sim::default_plant_path(), seed),
        machine(machine_for(sim)),
        loop(machine, sim, commands, sink),
        runner(loop, control_period_ns(machine), sim, Pacing::kLockstep) {}

  /// Another plant (e.g. xe75d's file, a member of the family), the machine file made from it.
  Harness(sim::PlantConfig plant, std::uint64_t seed,
          const std::function<core::MachineConfig(const sim::SimBus&)>& machine_for)
      : sim(std::move(plant), seed),
        machine(machine_for(sim)),
        loop(machine, sim, commands, sink),
        runner(loop, control_period_ns(machine), sim, Pacing::kLockstep) {}

  /// n control cycles, lock-step.
  void run(std::int64_t n) { runner.run(n); }
  /// The cycles that make `seconds` at the runner's period.
  void run_s(double seconds) { runner.run_s(seconds); }
  [[nodiscard]] double period_s() const { return runner.period_s(); }

  /// Explicit enable with the deadman held and the sticks centred, then wait for the PLC.
  void engage() {
    run_s(0.3);  // the operator enables once the sensors have reported for a while
    commands.teleop({0, 0, 0}, true);
    commands.task(lcm::TaskKind::kEnable);
    run_s(0.1);
  }

  [[nodiscard]] bool neutral() const {
    const auto& d = sink.last_state.duty;
    return d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0;
  }

  sim::SimBus sim;
  core::MachineConfig machine;
  FakeCommands commands;
  RecordingSink sink;
  ControlLoop loop;
  LoopRunner runner;
};

}  // namespace exc::daemon::testing
