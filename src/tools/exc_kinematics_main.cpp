// exc-kinematics: forward and inverse kinematics of one machine file, for a person at a terminal.
// Everything happens in run_kinematics_cli() (kinematics_cli.cpp), which the tests call directly.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "kinematics_cli.hpp"

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> args(argv + 1, argv + argc);
    return exc::tools::run_kinematics_cli(args, std::cout, std::cerr);
  } catch (const std::exception& e) {
    // run_kinematics_cli reports every expected error itself; this is the last resort.
    std::cerr << "exc-kinematics: internal error: " << e.what() << "\n";
    return 1;
  }
}
