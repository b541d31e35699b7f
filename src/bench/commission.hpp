// exc-bench's commissioning (exp_commission.cpp) and where it finds a plant's machine file: both
// calibration procedures through the in-process lock-step daemon (exc/rig/lockstep_rig.hpp's
// RigLink), as a technician runs them on a machine. Bench code: allocates and throws.
#pragma once

#include <cstdint>
#include <string>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/joint_fit.hpp"
#include "exc/calib/valve_timing.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"
#include "exc/rig/plant_source.hpp"
#include "exc/sim/plant_config.hpp"

namespace exc::bench {

// The bench drives the plant through the one lock-step rig (src/rig).
using rig::family_seed;
using rig::InjectedCommands;
using rig::kSubstepNs;
using rig::load_plant_source;
using rig::LockstepRig;
using rig::machine_period_ns;
using rig::plant_without_soil;
using rig::PlcRig;
using rig::RecordingSink;
using rig::RigLink;
using rig::without_soil;

/// The machine file to use: --machine, else config/machines/<plant name>.yaml in the source tree
/// or the installed share directory; empty when none exists.
std::string find_machine_file(const std::string& plant_name);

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
