// The --lcm option's check, shared by every program that takes an LCM URL (excavatord,
// exc-teleop, exc-sim, exc-calibrate-arm, exc-fit-joints): a bad URL is a usage error (exit 2)
// naming the option and what is wrong (transport.hpp lcm_url_problem), before liblcm sees it.
// Start-up code only (allocates).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "exc/lcm/transport.hpp"

namespace exc::lcm {

/// A CLI11 validator for an LCM URL option: "" if good, else the problem and the value given.
inline CLI::Validator lcm_url_validator() {
  return CLI::Validator(
      [](const std::string& url) {
        const std::string why = lcm_url_problem(url);
        return why.empty() ? std::string() : "LCM URL " + why + ", got '" + url + "'";
      },
      "", "LCM_URL");
}

}  // namespace exc::lcm
