// exc-teleop's command line, run as a program: --help lists every option, subcommand and its
// arguments, --version, usage errors exit 2 naming the flag, and one-shot task commands (with
// negative numbers, options before or after the subcommand) still go out over memq://.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>

#include "program_run.hpp"

namespace exc::test {
namespace {

ProgramRun teleop(const std::string& args) {
  return run_program(EXC_TELEOP_EXE, args);
}

class ExcTeleopCli : public ::testing::Test {
 protected:
  void SetUp() override {
    key_ =
        (std::filesystem::temp_directory_path() / ("exc_teleop_cli_" + std::to_string(::getpid()) + ".key"))
            .string();
    std::filesystem::remove(key_);
    const ProgramRun r = teleop("keygen " + key_);
    ASSERT_EQ(r.code, 0) << r.out;
  }
  void TearDown() override { std::filesystem::remove(key_); }
  std::string key_;
};

TEST_F(ExcTeleopCli, HelpListsEveryOptionSubcommandAndDefault) {
  const ProgramRun r = teleop("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* option : {"--key FILE",
                             "--lcm URL",
                             "--client-id ID",
                             "--rate HZ",
                             "--script FILE",
                             "--joystick DEV",
                             "--joystick-format auto|js|evdev",
                             "--map FILE",
                             "--pattern iso|sae",
                             "--dig X_M Z_M DEPTH_M",
                             "--grade X_M Z_M SLOPE_RAD LENGTH_M",
                             "--trajectory FILE",
                             "--duration S",
                             "--print-map",
                             "--quiet",
                             "--help",
                             "--version",
                             "keygen",
                             "task",
                             "enable",
                             "disable",
                             "cancel",
                             "dig",
                             "grade",
                             "trajectory",
                             "(default: udpm://239.255.76.67:7667?ttl=0)",
                             "(default: exc-teleop)",
                             "(default: 50)",
                             "(default: auto)",
                             "Exit status: 0 ok"})
    EXPECT_NE(r.out.find(option), std::string::npos) << option << " not in\n" << r.out;
  const ProgramRun dig = teleop("task dig --help");
  EXPECT_EQ(dig.code, 0);
  EXPECT_NE(dig.out.find("X_M Z_M DEPTH_M"), std::string::npos) << dig.out;
}

TEST_F(ExcTeleopCli, VersionIsTheProjectVersion) {
  const ProgramRun r = teleop("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, std::string("exc-teleop ") + EXC_PROJECT_VERSION + "\n");
}

TEST_F(ExcTeleopCli, BadValuesExitTwoNamingTheFlag) {
  const std::string k = " --key " + key_ + " --lcm memq://";
  for (const std::string& args :
       {"--rate 0" + k,       "--rate 19" + k,         "--rate 51" + k,       "--rate inf" + k,
        "--rate nan" + k,     "--duration -1" + k,     "--duration inf" + k,  "--duration nan" + k,
        "--quiet=no" + k,     "--quiet=false" + k,     std::string("--key="), "--lcm=" + k,
        "--client-id ''" + k, "--client-id 'a b'" + k, "--pattern jcb" + k,   "--joystick-format usb" + k,
        "--dig 1 2" + k,      "--grade 1 2 nan 3" + k, "--script=" + k,       "--script a --joystick b" + k,
        "--frobnicate" + k}) {
    const ProgramRun r = teleop(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_EQ(r.out.rfind("exc-teleop: error: ", 0), 0u) << args << ": " << r.out;
    EXPECT_NE(r.out.find(flag_of(args)), std::string::npos) << args << ": " << r.out;
  }
}

TEST_F(ExcTeleopCli, SubcommandMistakesExitTwo) {
  const std::string k = "--key " + key_ + " --lcm memq:// ";
  for (const std::string& args : {k + "task", k + "task fly", k + "task dig 5 -1", k + "task grade 5 -1 0.1",
                                  k + "task trajectory 1 0.1 -0.2", k + "task enable extra",
                                  std::string("keygen"), std::string("task enable"), k + "fly"}) {
    const ProgramRun r = teleop(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find("exc-teleop: error: "), std::string::npos) << args << ": " << r.out;
  }
  // The task's own value rules (the daemon's) still apply: not a number, outside the limits.
  EXPECT_EQ(teleop(k + "task dig 5 -1 nan").code, 2);
}

TEST_F(ExcTeleopCli, TaskCommandsParseWithNegativeNumbersAndOptionsAnywhere) {
  // The command lines are accepted (not a usage error, 2); with no daemon on memq:// to learn the
  // session from (exc/lcm/daemon_session.hpp), nothing is sent and the run fails (1), saying why.
  for (const std::string& args :
       {"--key " + key_ + " --lcm memq:// --client-id op task enable",
        "task dig 5 -1 0.5 --key " + key_ + " --lcm memq://",
        "--key " + key_ + " --lcm memq:// task trajectory 1 0.1 -0.2 0.3 2 0.2 -0.3 0.4"}) {
    const ProgramRun r = teleop(args);
    EXPECT_EQ(r.code, 1) << args << ": " << r.out;
    EXPECT_NE(r.out.find("no EXC_STATE from excavatord"), std::string::npos) << args << ": " << r.out;
    EXPECT_NE(r.out.find("nothing sent"), std::string::npos) << args << ": " << r.out;
  }
  // A key file that cannot be read is a runtime failure: 1.
  EXPECT_EQ(teleop("--key /nonexistent/k --lcm memq:// task enable").code, 1);
}

TEST_F(ExcTeleopCli, InputFilesAndDevicesAreCheckedBeforeAnythingIsSent) {
  const std::string k = " --key " + key_ + " --lcm memq://";
  const std::string dir = std::filesystem::path(key_).parent_path().string();
  const std::string map = dir + "/exc_teleop_cli_" + std::to_string(::getpid()) + ".yaml";
  const std::string traj = dir + "/exc_teleop_cli_" + std::to_string(::getpid()) + ".csv";
  {
    std::FILE* f = std::fopen(map.c_str(), "w");
    std::fputs("pattern: sae\nexpo: 2\n", f);
    std::fclose(f);
    f = std::fopen(traj.c_str(), "w");
    std::fputs("t_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad\n0,0.5,1.8,0.4\n1,0.5\n", f);
    std::fclose(f);
  }
  // A bad map file: exit 2, FILE:LINE:COL: key: rule.
  ProgramRun r = teleop("--map " + map + k);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(map + ":2:7: expo"), std::string::npos) << r.out;
  // A bad trajectory file: exit 1, FILE:LINE.
  r = teleop("--trajectory " + traj + k);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(traj + ":3: expected 4 fields"), std::string::npos) << r.out;
  // Something that is not a joystick (it used to run and exit 0).
  r = teleop("--joystick /dev/null" + k);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("'/dev/null': not a joystick or gamepad"), std::string::npos) << r.out;
  // Without its key the station does not start.
  r = teleop("--key /nonexistent/k --lcm memq:// --joystick /dev/null");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("refusing to start without this station's key"), std::string::npos) << r.out;
  // The map in force, printed, is a map file that reads back (with the pattern override).
  r = teleop("--print-map --pattern sae");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("pattern: sae"), std::string::npos) << r.out;
  std::filesystem::remove(map);
  std::filesystem::remove(traj);
}

// A FIFO named as a script or trajectory blocked exc-teleop for ever; /dev/zero as a script grew
// to 16.8 GB before it was refused. Now each is refused at once, naming what it is (exit 1).
TEST_F(ExcTeleopCli, ScriptsAndTrajectoriesThatAreNotRegularFilesAreRefusedAtOnce) {
  const std::string k = " --key " + key_ + " --lcm memq://";
  const std::string fifo = std::filesystem::path(key_).parent_path().string() + "/exc_teleop_cli_" +
                           std::to_string(::getpid()) + ".fifo";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::pair<std::string, std::string> cases[] = {
      {"--script /dev/zero" + k, "/dev/zero: is a character device, expected a teleop script"},
      {"--script " + fifo + k, fifo + ": is a FIFO (named pipe), expected a teleop script"},
      {"--trajectory " + fifo + k, fifo + ": is a FIFO (named pipe), expected a trajectory file"},
      {"task trajectory " + fifo + k, fifo + ": is a FIFO (named pipe), expected a trajectory file"},
  };
  for (const auto& [args, expect] : cases) {
    const ProgramRun r = teleop(args);
    EXPECT_EQ(r.code, 1) << args << ": " << r.out;
    EXPECT_NE(r.out.find(expect), std::string::npos) << args << ": " << r.out;
  }
  std::filesystem::remove(fifo);
}

}  // namespace
}  // namespace exc::test
