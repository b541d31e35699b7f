#include "options.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#ifndef EXC_SOURCE_DIR
#define EXC_SOURCE_DIR "."
#endif
#ifndef EXC_INSTALL_SYSCONFDIR
#define EXC_INSTALL_SYSCONFDIR "/etc"
#endif

namespace exc::daemon {
namespace {

std::string where(const std::string& file, const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  std::ostringstream os;
  os << file << ':';
  if (m.is_null()) {
    os << " (no position)";
  } else {
    os << m.line + 1 << ':' << m.column + 1;  // yaml-cpp marks are 0-based
  }
  return os.str();
}

template <class T>
T scalar(const std::string& file, const std::string& key, const YAML::Node& n, const char* what) {
  if (!n.IsScalar()) throw std::runtime_error(where(file, n) + ": " + key + ": must be " + what);
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(where(file, n) + ": " + key + ": must be " + what);
  }
}

void load_config_file(const std::string& file, Options& o) {
  if (std::filesystem::is_directory(file))
    throw std::runtime_error(file + ": is a directory, not a config file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error(file + ": cannot be read (missing or not readable)");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file + ":" + std::to_string(e.mark.line + 1) + ":" +
                             std::to_string(e.mark.column + 1) + ": not valid YAML: " + e.msg);
  }
  if (root.IsNull()) return;  // an empty file sets nothing
  if (!root.IsMap()) throw std::runtime_error(where(file, root) + ": the top level must be a mapping");
  static const std::set<std::string> known = {"machine",  "bus",      "lcm",  "key_file",
                                              "realtime", "priority", "seed", "status_interval_s"};
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) throw std::runtime_error(where(file, kv.first) + ": " + key + ": unknown key");
    const YAML::Node& v = kv.second;
    if (key == "machine")
      o.machine_file = scalar<std::string>(file, key, v, "a file path");
    else if (key == "bus")
      o.bus = scalar<std::string>(file, key, v, "a bus URL");
    else if (key == "lcm")
      o.lcm_url = scalar<std::string>(file, key, v, "an LCM URL");
    else if (key == "key_file")
      o.key_file = scalar<std::string>(file, key, v, "a file path");
    else if (key == "realtime") {
      if (!parse_realtime_policy(scalar<std::string>(file, key, v, "a string"), o.realtime))
        throw std::runtime_error(where(file, v) + ": realtime: must be enforce, try or ignore");
    } else if (key == "priority") {
      o.priority = scalar<int>(file, key, v, "an integer");
      if (o.priority < 1 || o.priority > 99)
        throw std::runtime_error(where(file, v) + ": priority: must be 1..99");
    } else if (key == "seed")
      o.seed = scalar<std::uint64_t>(file, key, v, "a non-negative integer");
    else if (key == "status_interval_s") {
      o.status_interval_s = scalar<double>(file, key, v, "a number");
      if (!(o.status_interval_s >= 0))
        throw std::runtime_error(where(file, v) + ": status_interval_s: must be >= 0");
    }
  }
  if (!o.machine_file.empty() && std::filesystem::path(o.machine_file).is_relative()) {
    o.machine_file = (std::filesystem::path(file).parent_path() / o.machine_file).string();
  }
}

double parse_double(const std::string& flag, const std::string& v) {
  std::size_t used = 0;
  double d = 0;
  try {
    d = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || !(d >= 0))
    throw std::runtime_error(flag + ": '" + v + "' is not a non-negative number");
  return d;
}

}  // namespace

std::string default_machine_file() {
  std::string installed = std::string(EXC_INSTALL_SYSCONFDIR) + "/excavatord/machine.yaml";
  if (std::filesystem::exists(installed)) return installed;
  return std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml";
}

std::string usage() {
  return R"(usage: excavatord [options]

The 100 Hz control daemon of excavatord: reads four CAN inclinometers, estimates the arm,
supervises, and drives the PLC's valve frames; state out and commands in over LCM.

  --config FILE        daemon config file (YAML: machine, bus, lcm, key_file, realtime,
                       priority, seed, status_interval_s); flags override it
  --machine FILE       machine file (default: the installed machine.yaml, else ze205e.yaml)
  --bus URL            socketcan:IFACE | cannelloni:HOST:PORT[:LOCAL_PORT] | sim[:PLANT.yaml]
                       | replay:FILE.log   (default: sim, the embedded simulated excavator)
  --lcm URL            LCM URL (default udpm://239.255.76.67:7667?ttl=0; memq:// in-process)
  --key FILE           32-byte MAC key for commands (without one, every command is refused)
  --lockstep           sim bus: advance simulated time each cycle instead of sleeping
  --duration S         stop after S seconds (of simulated time with --lockstep)
  --seed N             sim bus: noise seed (default 1)
  --realtime=POLICY    enforce | try | ignore  (SCHED_FIFO + mlockall; default try)
  --priority N         SCHED_FIFO priority 1..99 (default 80)
  --status-interval S  print a status line every S seconds (0: none; default 1)
  --help, --version
)";
}

Options parse_options(int argc, const char* const* argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  Options o;
  // The config file first, so that flags override it wherever they stand.
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--config") {
      if (i + 1 >= args.size()) throw std::runtime_error("--config: needs a file");
      o.config_file = args[i + 1];
    } else if (args[i].rfind("--config=", 0) == 0) {
      o.config_file = args[i].substr(9);
    }
  }
  if (!o.config_file.empty()) load_config_file(o.config_file, o);
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    std::string value;
    bool inline_value = false;
    if (const auto eq = a.find('='); a.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
      inline_value = true;
    }
    auto next = [&]() -> std::string {
      if (inline_value) return value;
      if (i + 1 >= args.size()) throw std::runtime_error(a + ": needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h")
      o.help = true;
    else if (a == "--version")
      o.version = true;
    else if (a == "--config")
      next();
    else if (a == "--machine")
      o.machine_file = next();
    else if (a == "--bus")
      o.bus = next();
    else if (a == "--lcm")
      o.lcm_url = next();
    else if (a == "--key")
      o.key_file = next();
    else if (a == "--lockstep")
      o.lockstep = true;
    else if (a == "--duration")
      o.duration_s = parse_double(a, next());
    else if (a == "--status-interval")
      o.status_interval_s = parse_double(a, next());
    else if (a == "--seed")
      o.seed = static_cast<std::uint64_t>(parse_double(a, next()));
    else if (a == "--priority") {
      o.priority = static_cast<int>(parse_double(a, next()));
      if (o.priority < 1 || o.priority > 99) throw std::runtime_error("--priority: must be 1..99");
    } else if (a == "--realtime") {
      const std::string v = next();
      if (!parse_realtime_policy(v, o.realtime))
        throw std::runtime_error("--realtime: '" + v + "' is not enforce, try or ignore");
    } else {
      throw std::runtime_error("unknown argument '" + args[i] + "' (see --help)");
    }
  }
  if (o.machine_file.empty()) o.machine_file = default_machine_file();
  if (o.lockstep && o.bus.rfind("sim", 0) != 0)
    throw std::runtime_error("--lockstep: needs the sim bus (--bus sim[:PLANT])");
  return o;
}

}  // namespace exc::daemon
