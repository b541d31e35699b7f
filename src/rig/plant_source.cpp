#include "exc/rig/plant_source.hpp"

#include <stdexcept>

#include "exc/sim/plant_family.hpp"

namespace exc::rig {

std::optional<std::uint64_t> family_seed(const std::string& spec) {
  const std::string prefix = "family:";
  if (spec.rfind(prefix, 0) != 0) return std::nullopt;
  const std::string digits = spec.substr(prefix.size());
  if (digits.empty() || digits.size() > 19 || digits.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument("--plant " + spec + ": want family:SEED with SEED a decimal number");
  return std::stoull(digits);
}

sim::PlantConfig load_plant_source(const std::string& spec) {
  if (const auto seed = family_seed(spec)) return sim::make_family_plant(*seed);
  return sim::load_plant(spec);
}

sim::PlantConfig without_soil(sim::PlantConfig c) {
  c.soil.cutting_n_per_m = 0.0;
  c.soil.bearing_n_per_m = 0.0;
  c.soil.damping_ns_per_m2 = 0.0;
  c.soil.model = sim::SoilModel::kNone;  // the earthmoving soil off too
  return c;
}

}  // namespace exc::rig
