// The daemon config file's schema. Everything else (strictness, positions, messages) is the
// config engine's.
#include "daemon_config.hpp"

#include <filesystem>
#include <limits>
#include <utility>

namespace exc::daemon {
namespace {

namespace cfg = core::config;

constexpr std::array<cfg::Choice<RealtimePolicy>, 3> kRealtimeChoices{{{"enforce", RealtimePolicy::kEnforce},
                                                                       {"try", RealtimePolicy::kTry},
                                                                       {"ignore", RealtimePolicy::kIgnore}}};

struct DaemonSchema {
  using Value = Options;
  static constexpr const char* kKind = "daemon config file";
  static constexpr const char* kHeader =
      "# excavatord daemon configuration. Flags on the command line override these (excavatord --help).\n";
  static constexpr int kMaxDepth = 2;  // a flat mapping (2: a list value is refused by type)
  template <class V>
  static void describe(V& v, Options& o) {
    using cfg::kOptional;
    using cfg::TextRule;
    v.text("machine", o.machine_file, TextRule::kNonEmpty,
           "machine file (relative to this file); none: the installed default", kOptional);
    v.text("bus", o.bus, TextRule::kNonEmpty,
           "socketcan:IF | cannelloni:HOST:PORT[:LOCAL] | sim[:PLANT] | replay:FILE (PLANT, FILE relative to "
           "this file)",
           kOptional);
    v.text("lcm", o.lcm_url, TextRule::kNonEmpty, "LCM URL", kOptional);
    v.text("key_file", o.key_file, TextRule::kAny, "MAC key file (relative to this file)", kOptional);
    v.choice("realtime", o.realtime, kRealtimeChoices, "enforce | try | ignore", kOptional);
    v.integer("priority", o.priority, 1, 99, "SCHED_FIFO priority of the loop thread", kOptional);
    v.integer("seed", o.seed, 0, std::numeric_limits<long long>::max(), "sim bus only: plant noise seed",
              kOptional);
    // Bounded: a huge interval overflowed the console thread's wait (it spun and blocked shutdown).
    v.real("status_interval_s", o.status_interval_s, cfg::closed(0.0, 3600.0, cfg::kSeconds),
           "console status line period, 0 = none", kOptional);
  }
  static constexpr std::array<cfg::Check<Options>, 0> kChecks{};
  // The installer's file: the service's bus, LCM URL, key and scheduling (flags override it).
  static constexpr std::array<cfg::Owner, 1> kOwners{{{"", "technician (installer)"}}};
};

}  // namespace

namespace {

/// `path` taken relative to the config file's directory when it is relative (one rule for every
/// path in the file: the daemon must not pick up whichever file lies in its working directory).
std::string beside(const std::string& label, const std::string& path) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(label).parent_path() / path).string();
}

/// A bus URL with its file part (sim:PLANT, replay:LOG) resolved as above.
std::string bus_beside(const std::string& label, const std::string& bus) {
  for (const std::string scheme : {"sim:", "replay:"}) {
    if (bus.rfind(scheme, 0) == 0 && bus.size() > scheme.size())
      return scheme + beside(label, bus.substr(scheme.size()));
  }
  return bus;
}

// Marks a key the file did not set (no YAML text reads as this: it holds a NUL).
const std::string kUnset("\0unset", 6);

}  // namespace

void parse_daemon_config(const std::string& text, const std::string& label, Options& o) {
  Options y = o;
  // Set again only when the file names them, and then resolved against the file's directory.
  y.machine_file = kUnset;
  y.key_file = kUnset;
  y.bus = kUnset;
  cfg::parse_into<DaemonSchema>(text, label, y);
  y.machine_file = y.machine_file == kUnset ? o.machine_file : beside(label, y.machine_file);
  y.key_file = y.key_file == kUnset ? o.key_file : beside(label, y.key_file);
  y.bus = y.bus == kUnset ? o.bus : bus_beside(label, y.bus);
  o = std::move(y);
}

void load_daemon_config_file(const std::string& file, Options& o) {
  parse_daemon_config(cfg::read_file(file, DaemonSchema::kKind), file, o);
}

std::string daemon_config_to_yaml(const Options& o) {
  return cfg::to_yaml<DaemonSchema>(o);
}

std::string daemon_config_reference() {
  // Defaults: Options' own, what excavatord uses when neither the file nor a flag sets a key.
  return cfg::reference<DaemonSchema>();
}

}  // namespace exc::daemon
