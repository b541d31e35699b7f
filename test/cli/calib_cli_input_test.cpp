// The calibration programs' numbers, run as programs: declared with plain CLI11, they
// took "--seed 1e30" through an undefined cast, "--seed -1" as 2^64 - 1 and "--sigma-m nan" past
// PositiveNumber, and a usage error exited 105. Through exc_cli::parse_or_exit: exit 2, the flag
// and the value named.
#include <gtest/gtest.h>

#include <string>

#include "program_run.hpp"

namespace exc::test {
namespace {

const std::string kMachine = std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml";

void expect_usage_error(const std::string& exe, const std::string& program, const std::string& args) {
  const ProgramRun r = run_program(exe, args);
  EXPECT_EQ(r.code, 2) << program << " " << args << ": " << r.out;
  EXPECT_EQ(r.out.rfind(program + ": error: ", 0), 0u) << program << " " << args << ": " << r.out;
}

TEST(CalibCliInput, CalibrateArmNumbersAreStrict) {
  const std::string solve = "solve --machine " + kMachine + " --data /nonexistent.csv --dry-run ";
  for (const char* bad : {"--seed 1e30", "--seed -1", "--seed 1.5", "--seed inf", "--sigma-m nan",
                          "--sigma-m inf", "--starts 0x10", "--starts 1e1"})
    expect_usage_error(EXC_CALIBRATE_ARM_EXE, "exc-calibrate-arm", solve + bad);
  expect_usage_error(EXC_CALIBRATE_ARM_EXE, "exc-calibrate-arm",
                     "plan --machine " + kMachine + " --poses nan");
  // A good number still gets as far as the data file (exit 1: it does not exist).
  const ProgramRun ok = run_program(EXC_CALIBRATE_ARM_EXE, solve + "--seed 18446744073709551615");
  EXPECT_EQ(ok.code, 1) << ok.out;
  EXPECT_NE(ok.out.find("/nonexistent.csv"), std::string::npos) << ok.out;
}

TEST(CalibCliInput, FitJointsNumbersAreStrict) {
  const std::string base = "--machine " + kMachine + " --data /nonexistent.csv --dry-run ";
  for (const char* bad : {"--p-ref nan", "--p-ref inf", "--transient-s -inf", "--transient-s 1e999"})
    expect_usage_error(EXC_FIT_JOINTS_EXE, "exc-fit-joints", base + bad);
}

#ifdef EXC_CALIB_SIM_DATA_EXE
TEST(CalibCliInput, SimDataNumbersAreStrict) {
  const std::string base = "arm --plant " + std::string(EXC_SOURCE_DIR) +
                           "/sim/plants/ze205e.yaml --machine " + kMachine + " --out /nonexistent/x.csv ";
  for (const char* bad :
       {"--seed 1e30", "--seed inf", "--seed 1.5", "--seed -1", "--poses 1e1", "--noise-m nan"})
    expect_usage_error(EXC_CALIB_SIM_DATA_EXE, "exc-calib-sim-data", base + bad);
}
#endif

}  // namespace
}  // namespace exc::test
