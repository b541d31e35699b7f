// exc-kinematics: forward and inverse kinematics of one machine file, for a person at a terminal.
// Everything happens in run_kinematics_cli() (kinematics_cli.cpp), which the tests call directly.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "exc_cli.hpp"
#include "kinematics_cli.hpp"

int main(int argc, char** argv) {
  // run_kinematics_cli reports every expected error itself; run_main is the last resort (exit 1).
  return exc::cli::run_main("exc-kinematics", [&] {
    const std::vector<std::string> args(argv + 1, argv + argc);
    return exc::tools::run_kinematics_cli(args, std::cout, std::cerr);
  });
}
