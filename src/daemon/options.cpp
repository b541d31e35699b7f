#include "options.hpp"

#include <filesystem>
#include <stdexcept>

#include "daemon_config.hpp"
#include "exc/can/cannelloni.hpp"
#include "exc/lcm/url_check.hpp"
#include "exc_cli.hpp"

#ifndef EXC_SOURCE_DIR
#define EXC_SOURCE_DIR "."
#endif
#ifndef EXC_INSTALL_SYSCONFDIR
#define EXC_INSTALL_SYSCONFDIR "/etc"
#endif

namespace exc::daemon {
namespace {

constexpr const char* kDescription =
    "The 100 Hz control daemon of excavatord: reads four CAN inclinometers, estimates the arm,\n"
    "supervises, and drives the PLC's valve frames; state out and commands in over LCM.\n"
    "Settings: these flags, over the --config file, over the defaults shown.\n";

constexpr const char* kExitStatus =
    "Exit status: 0 stopped as asked (SIGTERM, SIGINT, --duration); 2 bad arguments, a bad\n"
    "--config file, or a failed start (machine file, key file, bus or LCM refused, real-time\n"
    "refused under --realtime=enforce); 1 a failure while running.";

/// A cannelloni URL given on the command line is checked here, so that a bad port is a usage
/// error naming --bus; every other URL is checked by the bus itself when it opens.
std::string check_bus(const std::string& url) {
  constexpr std::string_view kCannelloni = "cannelloni:";
  if (url.rfind(kCannelloni, 0) != 0) return "";
  try {
    (void)can::parse_cannelloni_endpoint(std::string_view(url).substr(kCannelloni.size()));
  } catch (const std::exception& e) {
    return std::string(e.what()) + ", got '" + url + "'";
  }
  return "";
}

/// Every flag, bound to `o`; --help shows the values `o` holds as the defaults.
void build(CLI::App& app, Options& o, std::string& realtime) {
  cli::configure(app, "excavatord");
  app.description(kDescription);
  app.footer(kExitStatus);
  cli::add_text(app, "--config", o.config_file, "FILE",
                "daemon config file (YAML: machine, bus, lcm, key_file, realtime, priority, seed, "
                "status_interval_s); flags override it (default: none)");
  cli::add_text(app, "--machine", o.machine_file, "FILE",
                "machine file (default: the installed machine.yaml, else config/machines/ze205e.yaml)");
  cli::add_text(app, "--bus", o.bus, "URL",
                "socketcan:IFACE | cannelloni:HOST:PORT[:LOCAL_PORT] | sim[:PLANT.yaml] | replay:FILE.log "
                "(sim: the embedded simulated excavator)")
      ->check(CLI::Validator(check_bus, "", "BUS"));
  cli::add_text(app, "--lcm", o.lcm_url, "URL", "LCM URL (memq:// in-process)")
      ->check(lcm::lcm_url_validator());
  cli::add_text(app, "--key", o.key_file, "FILE",
                "32-byte MAC key for commands (default: none, and then every command is refused)");
  cli::add_switch(app, "--lockstep", o.lockstep,
                  "sim bus: advance simulated time each cycle instead of sleeping (default: off)");
  // 0, or one 10 ms cycle up to a year: 1e-12 rounded to 0 ns (= run for ever) and 1e300
  // overflowed the end time in ns.
  cli::add_number(app, "--duration", o.duration_s, cli::zero_or_between(1e-3, 365.0 * 24 * 3600), "S",
                  "stop after S seconds (of simulated time with --lockstep; 0: run until SIGTERM)");
  cli::add_unsigned(app, "--seed", o.seed, "sim bus: plant noise seed");
  app.add_option("--realtime", realtime, "SCHED_FIFO + mlockall: enforce | try | ignore")
      ->type_name("POLICY")
      ->capture_default_str()
      ->check(CLI::IsMember({"enforce", "try", "ignore"}).description(""));
  cli::add_integer(app, "--priority", o.priority, 1, 99, "SCHED_FIFO priority of the loop thread, 1..99");
  cli::add_number(app, "--status-interval", o.status_interval_s, cli::between(0, 3600), "S",
                  "print a status line every S seconds, 0..3600 (0: none)");
  cli::add_text(app, "--log", o.log_dir, "DIR",
                "record a session log in DIR: CAN frames (candump), EXC_STATE and commands (LCM log), "
                "events (text); rotated and bounded (default: none)");
  cli::add_number(app, "--log-max-file", o.log_max_file_mb, cli::between(0.01, 1e6), "MIB",
                  "rotate each session log file at this size");
  cli::add_number(app, "--log-max-total", o.log_max_total_mb, cli::between(0.01, 1e7), "MIB",
                  "delete the oldest session files in DIR above this total");
}

const char* policy_name(RealtimePolicy p) {
  switch (p) {
    case RealtimePolicy::kEnforce:
      return "enforce";
    case RealtimePolicy::kIgnore:
      return "ignore";
    case RealtimePolicy::kTry:
      break;
  }
  return "try";
}

std::string installed_machine_file() {
  return std::string(EXC_INSTALL_SYSCONFDIR) + "/excavatord/machine.yaml";
}

/// One pass over argv into `o`: flags that are given overwrite what `o` holds.
cli::Parsed parse_into(int argc, const char* const* argv, Options& o) {
  std::string realtime = policy_name(o.realtime);
  CLI::App app;
  build(app, o, realtime);
  const cli::Parsed p = cli::parse(app, argc, argv);
  if (p == cli::Parsed::kRun && !parse_realtime_policy(realtime, o.realtime))
    throw std::runtime_error("--realtime: '" + realtime + "' is not enforce, try or ignore");
  return p;
}

}  // namespace

BuildDefaults build_defaults(bool with_simulator) {
  if (with_simulator) return {"sim", true};
  return {"socketcan:can0", false};
}

const BuildDefaults& build_defaults() {
#ifdef EXC_WITH_SIM
  static const BuildDefaults d = build_defaults(true);
#else
  static const BuildDefaults d = build_defaults(false);
#endif
  return d;
}

std::string default_machine_file(const BuildDefaults& d) {
  std::string installed = installed_machine_file();
  if (std::filesystem::exists(installed)) return installed;
  if (!d.source_machine) return "";
  return std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml";
}

std::string usage() {
  Options o;
  std::string realtime = policy_name(o.realtime);
  CLI::App app;
  build(app, o, realtime);
  return app.help();
}

Options parse_options(int argc, const char* const* argv) {
  // Two passes: the first checks every flag and finds --config; the second applies the flags
  // over what the config file set, so that flags override it wherever they stand.
  Options first;
  switch (parse_into(argc, argv, first)) {
    case cli::Parsed::kHelp:
      first.help = true;
      return first;
    case cli::Parsed::kVersion:
      first.version = true;
      return first;
    case cli::Parsed::kRun:
      break;
  }
  Options o;
  if (!first.config_file.empty()) load_daemon_config_file(first.config_file, o);
  (void)parse_into(argc, argv, o);
  // --lcm was checked by its validator; a URL still bad here came from the config file.
  if (const std::string why = lcm::lcm_url_problem(o.lcm_url); !why.empty())
    throw std::runtime_error(first.config_file + ": lcm: LCM URL " + why + ", got '" + o.lcm_url + "'");
  if (o.machine_file.empty()) o.machine_file = default_machine_file();
  if (o.machine_file.empty()) {
    throw std::runtime_error("--machine: no machine file given and none installed at " +
                             installed_machine_file() +
                             " (this build has no simulator, so no built-in file: install the machine's "
                             "commissioned file there, or pass --machine FILE)");
  }
  if (o.lockstep && o.bus.rfind("sim", 0) != 0)
    throw std::runtime_error("--lockstep: needs the sim bus (--bus sim[:PLANT])");
  return o;
}

}  // namespace exc::daemon
