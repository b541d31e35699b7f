// Test rigs of exc-bench: the simulated excavator driven by the daemon's own ControlLoop
// (DaemonRig), or open-loop by PLC command frames the bench writes itself (PlcRig).
//
// DaemonRig is the in-process, lock-step daemon of test/daemon/harness.hpp: the ControlLoop that
// excavatord runs, talking CAN frames to the SimBus, with teleop and task commands injected where
// the LCM receiver would post them (already authenticated). Time is simulated time; the loop gets
// sim.now_ns() as its clock. Ground truth (sim.truth()) is read by the bench only, never by the loop.
// The daemon's LoopRunner steps it and owns the period: the machine file's plc.command_period_s.
// PlcRig sends its frames at a period it is given (the machine file's, via machine_period_ns()).
//
// Both rigs can step in 1 ms sub-steps between control cycles (substep()), so latencies and step
// responses are resolved to the plant's MuJoCo step, not just to the control period.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "control_loop.hpp"
#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/joint_fit.hpp"
#include "exc/calib/machine_link.hpp"
#include "exc/calib/valve_timing.hpp"
#include "exc/can/j1939.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/sim/sim_bus.hpp"
#include "loop_runner.hpp"

namespace exc::bench {

inline constexpr std::int64_t kSubstepNs = 1'000'000;

/// The control period of a machine file [ns] (its plc.command_period_s).
std::int64_t machine_period_ns(const std::string& machine_file);

/// Commands as the LCM receiver thread would post them; reads never allocate.
class BenchCommands final : public daemon::CommandSource {
 public:
  bool read_teleop(lcm::TeleopCommand& out) noexcept override;
  bool read_task(lcm::TaskCommand& out) noexcept override;
  [[nodiscard]] std::uint64_t dropped() const noexcept override { return 0; }

  /// A client streaming this teleop sample every cycle (streaming) or posting it once.
  void teleop(std::array<double, 3> axes, bool deadman, bool streaming = true,
              lcm::TeleopMode mode = lcm::TeleopMode::kJoint, bool bucket_lock = false);
  /// The client goes silent (radio link lost).
  void silence() noexcept;
  /// Posts a task command (params as task_cmd_t.lcm for the kind); returns its seq.
  std::int64_t task(lcm::TaskKind kind, std::span<const double> params = {});

 private:
  lcm::TeleopCommand teleop_{};
  bool fresh_ = false;
  bool streaming_ = false;
  std::array<lcm::TaskCommand, 8> tasks_{};
  std::size_t head_ = 0, tail_ = 0;
  std::int64_t task_seq_ = 0;
};

/// Keeps the last published snapshot.
class LastStateSink final : public daemon::StateSink {
 public:
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override { last = s; }
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override { status = s; }
  lcm::ArmStateSnapshot last{};
  lcm::TaskStatusSnapshot status{};
};

struct DaemonRig {
  DaemonRig(const std::string& plant_file, const core::MachineConfig& machine, std::uint64_t seed);
  DaemonRig(sim::PlantConfig plant, const core::MachineConfig& machine, std::uint64_t seed);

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
  void run_cycles(std::int64_t n) noexcept { runner.run(n); }
  [[nodiscard]] double period_s() const noexcept { return runner.period_s(); }
  /// Lets the sensors report, enables (kEnable + teleop with the deadman held, sticks centred)
  /// and waits for the PLC. Returns whether the supervisor then allows joint teleop.
  bool engage();
  [[nodiscard]] bool daemon_neutral() const noexcept;
  [[nodiscard]] double t_s() const noexcept { return static_cast<double>(sim.now_ns()) * 1e-9; }

  core::MachineConfig machine;
  sim::SimBus sim;
  BenchCommands commands;
  LastStateSink sink;
  daemon::ControlLoop loop;
  daemon::LoopRunner runner;
};

/// The calibration procedures' MachineLink (exc/calib/machine_link.hpp) over a DaemonRig: what
/// LcmMachineLink gives against excavatord, in-process and in lock-step. advance() is one control
/// cycle; a teleop sample is posted once, as the LCM receiver posts one (the loop stamps it when
/// it reads it, so the daemon's teleop timeout applies as on the wire); the snapshots the loop
/// publishes are read through the same EXC_STATE / EXC_TASK_STATUS conversion as over LCM; the
/// truth is the SimBus's (EXC_SIM_TRUTH).
class RigLink final : public calib::MachineLink {
 public:
  explicit RigLink(DaemonRig& rig) : rig_(rig) {}
  bool advance() override;
  bool send_teleop(const std::array<double, 3>& axes, bool deadman) override;
  std::int64_t send_task(int kind, std::span<const double> params = {}) override;
  [[nodiscard]] std::string describe() const override;

 private:
  DaemonRig& rig_;
  std::int64_t last_seq_ = -1;
  std::int64_t last_status_time_ns_ = -1;
};

/// The plant driven open-loop by the bench's own PLC command frames (stroke times, sweeps).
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

/// The machine file to use: --machine, else config/machines/<plant name>.yaml in the source tree
/// or the installed share directory; empty when none exists.
std::string find_machine_file(const std::string& plant_name);

// ---- commissioning (exp_commission.cpp) ---------------------------------------------------

/// What commissioning a plant produced: both procedures through the in-process daemon (RigLink),
/// the solve and the fit, and the calibrated machine file.
struct Commissioning {
  core::MachineConfig nominal;
  core::MachineConfig calibrated;
  calib::ArmCollectResult arm;                  ///< poses through the daemon (nominal machine file)
  calib::ArmCalibrationResult arm_fit;          ///< Eq. (7)-(8)
  calib::SweepCollectResult sweeps;             ///< sweeps through the daemon (arm-calibrated file)
  calib::JointFitResult joint_fit;              ///< Eq. (9)-(10)
  calib::TimingCollectResult timing;            ///< valve-timing excitations (joint-fitted file)
  calib::ValveTimingFit timing_fit;             ///< dead time, lag, hysteresis, edge per joint/direction
  std::string arm_csv, sweeps_csv, timing_csv;  ///< the data as written beside the machine file
  /// Why fit-timing refused the data ("" = it fitted). The commissioning then goes on with the
  /// nominal valve timing (provenance.valves.note says so) instead of stopping: the arm and the joint
  /// model are good without it, and a technician's next step is the same (repeat collect-timing).
  std::string timing_refusal;
  double wall_s = 0.0;
};

/// Commissions the plant as a user would (calib/README.md, docs/CALIBRATION.md): exc-calibrate-arm
/// plan (8 + 4 poses) and collect with the tool driving and the truth + 2 mm noise as the
/// rangefinder, solve; then, on the arm-calibrated file, exc-fit-joints collect and fit; then, on
/// the joint-fitted file, exc-fit-joints collect-timing and fit-timing. The plant
/// runs in air (no soil forces). Throws std::runtime_error naming the step that failed; a refused
/// timing fit is not a failure (Commissioning::timing_refusal). Every gain is derived again after
/// each fit that changes the model (exc/calib/gain_design.hpp), as the CLIs do.
[[nodiscard]] Commissioning commission(const sim::PlantConfig& plant, const core::MachineConfig& nominal,
                                       std::uint64_t seed);

/// Writes c.calibrated to out_file atomically (FILE.bak keeps an old one) with the data beside it
/// (OUT.arm.csv, OUT.sweeps.csv: the files the provenance digests name).
void write_commissioning(const Commissioning& c, const std::string& out_file);

/// sha256 (hex) of the running executable's bytes (/proc/self/exe): the code part of the commission
/// cache's key. Computed once.
[[nodiscard]] const std::string& code_digest();
/// One sentence naming what the commission cache is keyed by, with the code digest's first 16 digits.
[[nodiscard]] std::string commission_key_note();
/// The commissioned machine file of (plant, nominal file, seed, code): from the cache
/// $TMPDIR/excavatord-commission/<sha256 of the plant file, the nominal file, the seed and
/// code_digest()>.yaml (a file commissioned by another build of exc-bench is not reused),
/// commissioning (and filling the cache) on a miss. `log` gets one line about what was done.
[[nodiscard]] std::string commissioned_machine_file(const std::string& plant_file,
                                                    const std::string& nominal_file, std::uint64_t seed,
                                                    std::string& log);

/// The same Commissioning once per process (calibration, joint_model and the cache share it).
[[nodiscard]] const Commissioning& commissioning_for(const std::string& plant_file,
                                                     const std::string& nominal_file, std::uint64_t seed);

/// Mean |tip estimated by the daemon - true tip| [m] over n random still poses inside the soft
/// limits (the plant in air, machine file m; exp_calibration.cpp).
[[nodiscard]] double still_tip_error_mean(const std::string& plant_file, const core::MachineConfig& m, int n,
                                          std::uint64_t seed);

/// The nominal machine file an installer writes for a plant nobody has a file for (a member of the
/// family): `base` (config/machines/ze205e.yaml) with the sensors mapped as they were mounted
/// (source address, axis, sign: the installer knows them; the mounting offsets are what the arm
/// calibration finds, 0 here), the catalogue's lengths (the plant's, rounded to 0.1 m), soft
/// joint limits 5 % of the range inside the cylinders' stroke ends, the workspace box scaled with
/// the boom length, the base's generic joint model. Provenance nominal.
[[nodiscard]] core::MachineConfig installer_nominal(const sim::PlantConfig& plant,
                                                    const core::MachineConfig& base);

/// True when no calibration has touched the machine file (provenance source nominal, and the
/// per-section records nominal).
[[nodiscard]] bool is_nominal(const core::MachineConfig& m);

}  // namespace exc::bench
