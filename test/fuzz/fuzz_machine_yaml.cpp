// libFuzzer target: a machine file (config/machines/*.yaml) through the config engine's
// from-text loader, as excavatord and the calibration CLIs read it. Invariants: a refusal is a
// core::ConfigError naming the file first (FILE:LINE:COL: key: rule), nothing else escapes; an
// accepted file validates in memory, and what save would write reads back field for field
// identical (the calibration CLIs rewrite machine files: nothing may change on the way).
#include <string>

#include "exc/core/machine_config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace exc;
  const std::string_view text = fuzz::as_text(data, size);
  core::MachineConfig m;
  try {
    m = core::parse_machine_config(text, "machine.yaml");
  } catch (const core::ConfigError& e) {
    fuzz::check(fuzz::names_input(e.what(), "machine.yaml"));
    return 0;
  }
  core::validate_machine_config(m);  // throws (and so aborts) if load let through what validate refuses
  const std::string saved = core::to_yaml_string(m);
  const core::MachineConfig again = core::parse_machine_config(saved, "machine.yaml (saved)");
  fuzz::check(core::first_difference(m, again).empty());
  fuzz::check(core::to_yaml_string(again) == saved);
  return 0;
}
