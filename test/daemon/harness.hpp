// The daemon tests' lock-step rig: exc/rig/lockstep_rig.hpp's LockstepRig (the ControlLoop that
// excavatord runs on the simulated excavator, commands injected where the LCM receiver would post
// them) with the tests' defaults: the default plant, seed 42, the shipped ze205e machine file of
// this source tree, optionally at another control period.
#pragma once

#include <cstdint>
#include <utility>

#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"
#include "exc/sim/sim_bus.hpp"

namespace exc::daemon::testing {

using rig::InjectedCommands;
using rig::RecordingSink;

/// The machine file, with its control period replaced when `period_s` > 0.
inline core::MachineConfig load_machine(const char* machine_file, double period_s) {
  core::MachineConfig m = core::load_machine_config(machine_file);
  if (period_s > 0) m.plc.command_period_s = period_s;
  return m;
}

inline constexpr const char* kDefaultMachineFile = EXC_SOURCE_DIR "/config/machines/ze205e.yaml";

/// The tests' commands carry the client id "test".
inline rig::RigOptions test_client() {
  rig::RigOptions o;
  o.client = "test";
  return o;
}

struct Harness : rig::LockstepRig {
  /// `period_s` > 0 runs the loop at that period instead of the machine file's.
  explicit Harness(std::uint64_t seed = 42, const char* machine_file = kDefaultMachineFile,
                   double period_s = 0)
      : LockstepRig(sim::default_plant_path(), load_machine(machine_file, period_s), seed, test_client()) {}
  /// The machine file made from the plant (e.g. the shipped file with the plant's true arm).
  Harness(std::uint64_t seed, const MachineFor& machine_for)
      : LockstepRig(sim::default_plant_path(), seed, machine_for, test_client()) {}
  /// Another plant (e.g. xe75d's file, a member of the family), the machine file made from it.
  Harness(sim::PlantConfig plant, std::uint64_t seed, const MachineFor& machine_for)
      : LockstepRig(std::move(plant), seed, machine_for, test_client()) {}
};

}  // namespace exc::daemon::testing
