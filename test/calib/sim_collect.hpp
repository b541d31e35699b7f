// Calibration data taken from the simulated plant in lock-step (tests and the calibration's
// accuracy figures): what the operator and the measuring device would record, from the CAN frames the
// inclinometers send and, for the displacement, the plant's truth plus seeded noise.
// Stands in for the `collect` procedures through the daemon until they exist.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/joint_data.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/rig/lockstep_rig.hpp"
#include "exc/sim/sim_bus.hpp"

namespace exc::calib::testing {

/// The plant of `plant_file` without soil forces (the arm moves in air over its whole range):
/// the rig's own, so the calibration figures and exc-bench take the same plant.
using rig::plant_without_soil;

/// Averaged phi of the four sensors over `seconds` of frames (mapped by the machine file).
[[nodiscard]] core::SensorAngles average_phi(sim::SimBus& bus, const core::MachineConfig& machine,
                                             double seconds);

/// Every planned pose: set_pose, settle, average phi over 1 s; the displacement of the measured
/// point against the first pose of the same point is the truth plus N(0, noise_m) per component.
[[nodiscard]] ArmData collect_arm_data(sim::SimBus& bus, const core::MachineConfig& machine, const Plan& plan,
                                       double noise_m, std::uint64_t seed);

/// Constant-duty runs per joint and direction through the soft limits: p_ref across the range
/// both ways, then each of `levels` for a few seconds each way; theta and omega from the daemon's
/// estimator (core::Estimator on the decoded frames with the machine file's arm), as EXC_STATE
/// would carry them. Returns also the seconds of simulated time spent.
[[nodiscard]] SweepData collect_sweeps(sim::SimBus& bus, const core::MachineConfig& machine, double p_ref,
                                       const std::vector<double>& levels, double run_s = 2.5);

/// Mean tip error [m] over n random still poses inside the soft limits: Eq. (1)-(2) on the
/// averaged phi with `arm` against the plant's true tip.
[[nodiscard]] double tip_error_mean(sim::SimBus& bus, const core::MachineConfig& machine,
                                    const core::ArmParameters& arm, int n, std::uint64_t seed);

}  // namespace exc::calib::testing
