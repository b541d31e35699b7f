// excavatord's daemon config file (/etc/excavatord/excavatord.yaml when installed): the settings
// a service keeps between starts. Read by the config engine (exc/core/config_schema.hpp), with
// the same rules and error format as machine and plant files. Start-up only.
//
// Keys (all optional; an absent key keeps the value the Options already hold):
//   machine            machine file path; a relative path is taken relative to this file
//   bus                socketcan:IF | cannelloni:HOST:PORT[:LOCAL] | sim[:PLANT] | replay:FILE
//   lcm                LCM URL
//   key_file           MAC key file
//   realtime           enforce | try | ignore
//   priority           SCHED_FIFO priority, integer 1..99
//   seed               sim plant noise seed, non-negative decimal integer
//   status_interval_s  console status period [s], >= 0 (0 = none)
#pragma once

#include <string>

#include "exc/core/config_schema.hpp"
#include "options.hpp"

namespace exc::daemon {

/// Reads `file` into `o` (only when the whole file is valid). Throws core::ConfigError (a
/// std::runtime_error) whose what() reads `FILE:LINE:COL: key: rule`.
void load_daemon_config_file(const std::string& file, Options& o);

/// Same from text; `label` names it in messages. Every relative path the file names (machine,
/// key_file, the PLANT of bus sim:PLANT, the FILE of bus replay:FILE) is taken relative to
/// label's directory, never to the working directory; paths given on the command line are the
/// caller's (relative to the working directory).
void parse_daemon_config(const std::string& text, const std::string& label, Options& o);

/// The commented YAML of the file keys of `o` (every key written).
[[nodiscard]] std::string daemon_config_to_yaml(const Options& o);

/// The daemon config file's key reference (docs/CONFIG.md's table), from the schema itself.
[[nodiscard]] std::string daemon_config_reference();

}  // namespace exc::daemon
