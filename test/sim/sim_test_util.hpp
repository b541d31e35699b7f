// Shared helpers of the exc_sim tests.
#pragma once

#include <string>

#include "exc/sim/plant_config.hpp"

namespace exc::sim::test {

inline std::string plant_file(const std::string& name) {
  return std::string(EXC_SOURCE_DIR) + "/sim/plants/" + name + ".yaml";
}

/// The ze205e plant with the soil moved out of reach (no-load tests).
inline PlantConfig no_load(const std::string& name = "ze205e") {
  PlantConfig c = load_plant(plant_file(name));
  c.soil.x_min_m = 1000.0;
  return c;
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

}  // namespace exc::sim::test
