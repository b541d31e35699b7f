// libFuzzer target: a plant file (sim/plants/*.yaml) through load_plant_from_string, as exc-sim,
// exc-bench and `--bus sim:PLANT` read it. Invariants: a refusal is a core::ConfigError naming
// the file first, nothing else escapes; an accepted plant validates in memory, and what
// `exc-sim --write-plant` would save reads back identical.
#include <string>

#include "exc/sim/plant_config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace exc;
  const std::string text(fuzz::as_text(data, size));
  sim::PlantConfig p;
  try {
    p = sim::load_plant_from_string(text, "plant.yaml");
  } catch (const core::ConfigError& e) {
    fuzz::check(fuzz::names_input(e.what(), "plant.yaml"));
    return 0;
  }
  sim::validate_plant(p);
  const std::string saved = sim::plant_to_yaml(p);
  const sim::PlantConfig again = sim::load_plant_from_string(saved, "plant.yaml (saved)");
  fuzz::check(sim::first_difference(p, again).empty());
  fuzz::check(sim::plant_to_yaml(again) == saved);
  return 0;
}
