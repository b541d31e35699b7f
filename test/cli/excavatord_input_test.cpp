// excavatord's outside inputs, run as the program: each case aborted, hung, or was
// misread before; now each is refused at start-up with exit 2 and a message naming the input.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "program_run.hpp"

namespace exc::test {
namespace {

namespace fs = std::filesystem;

/// Flags that keep a run short and unprivileged; the case adds what it is about.
const std::string kQuiet = " --realtime=ignore --lcm memq://";

ProgramRun excavatord(const std::string& args) {
  return run_program(EXCAVATORD_EXE, args);
}

class ExcavatordInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("excd_input_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fifo_ = (dir_ / "input.fifo").string();
    ASSERT_EQ(::mkfifo(fifo_.c_str(), 0600), 0);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string fifo_;
};

TEST_F(ExcavatordInput, LcmTcpqWithoutAServerIsAFailedStartNotAnAbort) {
  // liblcm: "*** bit out of range 0 - FD_SETSIZE on fd_set ***: terminated", exit 134.
  const ProgramRun r =
      excavatord("--bus sim --lockstep --duration 0.1 --realtime=ignore --lcm tcpq://127.0.0.1:1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("LCM: URL 'tcpq://127.0.0.1:1' gave no receive descriptor"), std::string::npos)
      << r.out;
}

TEST_F(ExcavatordInput, AnLcmFileLogThatIsAFifoOrADeviceIsAFailedStartNotAHang) {
  // liblcm's file:// provider fopen()ed a FIFO (blocked) or read /dev/zero for ever: the daemon
  // ran past --duration (killed by the timeout).
  for (const std::string& path : {fifo_, std::string("/dev/zero")}) {
    const ProgramRun r = excavatord("--bus sim --lockstep --duration 0.05 --realtime=ignore --lcm 'file://" +
                                    path + "?mode=r'");
    EXPECT_EQ(r.code, 2) << path << ": " << r.out;
    EXPECT_NE(r.out.find(path + ": is a "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("expected a log for LCM's file:// provider (a regular file)"), std::string::npos)
        << r.out;
  }
}

TEST_F(ExcavatordInput, AnAllDigitCannelloniHostIsAUsageError) {
  // It was served at 0.15.66.63 and ran (exit 0).
  const ProgramRun r = excavatord("--bus cannelloni:999999:20000 --duration 0.1" + kQuiet);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--bus: host '999999' is not an IPv4 address"), std::string::npos) << r.out;
}

TEST_F(ExcavatordInput, ADurationThatRoundsToNothingIsAUsageError) {
  for (const char* d : {"1e-12", "1e300"}) {
    const ProgramRun r = excavatord(std::string("--bus sim --lockstep --duration ") + d + kQuiet);
    EXPECT_EQ(r.code, 2) << d << ": " << r.out;
    EXPECT_NE(r.out.find("--duration: must be 0 or in [0.001, 31536000]"), std::string::npos) << r.out;
  }
}

TEST_F(ExcavatordInput, ReplayLogsThatAreNotLogsAreAFailedStart) {
  const std::string bad = (dir_ / "bad.log").string();
  std::ofstream(bad) << "not a candump line\n(1.0) can0 12X#00\n";
  const struct {
    std::string log;
    std::string rule;
  } cases[] = {
      {fifo_, "is a FIFO (named pipe), expected a candump log (a regular file)"},
      {"/dev/zero", "is a character device, expected a candump log (a regular file)"},
      {dir_.string(), "is a directory, expected a candump log"},
      {bad, "no valid frame in the log (1 malformed line; first: " + bad +
                ":2: bad hex digit in the identifier (column 14))"},
  };
  for (const auto& c : cases) {
    const ProgramRun r = excavatord("--bus 'replay:" + c.log + "' --duration 0.1" + kQuiet);
    EXPECT_EQ(r.code, 2) << c.log << ": " << r.out;
    EXPECT_NE(r.out.find("replay:" + c.log + ": " + c.rule), std::string::npos) << r.out;
  }
}

TEST_F(ExcavatordInput, MachineAndConfigFilesThatAreNotRegularFilesAreRefusedWithoutBlocking) {
  for (const std::string& f : {fifo_, std::string("/dev/zero")}) {
    const ProgramRun m = excavatord("--machine '" + f + "' --bus sim --lockstep --duration 0.1" + kQuiet);
    EXPECT_EQ(m.code, 2) << f << ": " << m.out;
    EXPECT_NE(m.out.find(f + ": (no position): (file): is a "), std::string::npos) << m.out;
    EXPECT_NE(m.out.find("expected a machine file (a regular file)"), std::string::npos) << m.out;
    const ProgramRun c = excavatord("--config '" + f + "'");
    EXPECT_EQ(c.code, 2) << f << ": " << c.out;
    EXPECT_NE(c.out.find("expected a daemon config file (a regular file)"), std::string::npos) << c.out;
  }
}

}  // namespace
}  // namespace exc::test
