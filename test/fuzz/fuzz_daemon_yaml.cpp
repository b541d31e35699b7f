// libFuzzer target: excavatord's daemon config file (/etc/excavatord/excavatord.yaml) through
// parse_daemon_config, as the service reads it at start. Invariants: a refusal is a
// core::ConfigError naming the file first and leaves the options untouched (only a wholly valid
// file is applied); an accepted file's options, written back with daemon_config_to_yaml, read
// back to the same text (a relative machine path is resolved once, against the file's folder).
#include <string>

#include "daemon_config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  using namespace exc;
  const std::string text(fuzz::as_text(data, size));
  const std::string label = "/etc/excavatord/excavatord.yaml";
  daemon::Options o;
  const std::string before = daemon::daemon_config_to_yaml(o);
  try {
    daemon::parse_daemon_config(text, label, o);
  } catch (const core::ConfigError& e) {
    fuzz::check(fuzz::names_input(e.what(), label));
    fuzz::check(daemon::daemon_config_to_yaml(o) == before);
    return 0;
  }
  fuzz::check(o.priority >= 1 && o.priority <= 99);
  fuzz::check(o.status_interval_s >= 0 && o.status_interval_s <= 3600);
  const std::string saved = daemon::daemon_config_to_yaml(o);
  daemon::Options again;
  daemon::parse_daemon_config(saved, label, again);
  fuzz::check(daemon::daemon_config_to_yaml(again) == saved);
  return 0;
}
