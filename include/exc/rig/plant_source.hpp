// Where a rig gets its plant from: a plant file, a plant name ("ze205e"), or a member of the
// seeded family ("family:SEED", exc/sim/plant_family.hpp). exc-bench resolves --plant with
// these; the calibration tests load theirs the same way.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "exc/sim/plant_config.hpp"

namespace exc::rig {

/// The seed of a "family:SEED" spec, or nullopt when `spec` is not one. Throws
/// std::invalid_argument for "family:" followed by anything but a decimal number.
[[nodiscard]] std::optional<std::uint64_t> family_seed(const std::string& spec);

/// The plant `spec` names: "family:SEED" generates it, anything else is loaded as a plant file
/// (PlantConfigError on a bad file).
[[nodiscard]] sim::PlantConfig load_plant_source(const std::string& spec);

/// The soil's forces switched off (cutting, bearing, damping 0): the arm moves in air.
[[nodiscard]] sim::PlantConfig without_soil(sim::PlantConfig c);

}  // namespace exc::rig
