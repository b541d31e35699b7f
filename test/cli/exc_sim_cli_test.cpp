// exc-sim's command line, run as a program: --help lists every option with its default,
// --version, usage errors exit 2 naming the flag (no std::exit, no silent defaults), and the
// flags the multi-process test uses still serve the plant.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "program_run.hpp"

namespace exc::test {
namespace {

ProgramRun sim(const std::string& args) {
  return run_program(EXC_SIM_EXE, args);
}

TEST(ExcSimCli, HelpListsEveryOptionAndItsDefault) {
  const ProgramRun r = sim("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* option :
       {"--plant FILE", "--bus URL", "--seed N", "--truth-csv FILE", "--lcm URL", "--duration S",
        "--plot-side-view OUT.png", "--sweep OUT.png", "--joint boom|stick|bucket", "--sweep-csv FILE",
        "--help", "--version", "(default: 1)", "(default: 0)", "(default: stick)", "ze205e.yaml",
        "Exit status: 0 ok"})
    EXPECT_NE(r.out.find(option), std::string::npos) << option << " not in\n" << r.out;
}

TEST(ExcSimCli, VersionIsTheProjectVersion) {
  const ProgramRun r = sim("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, std::string("exc-sim ") + EXC_PROJECT_VERSION + "\n");
}

TEST(ExcSimCli, BadValuesExitTwoNamingTheFlag) {
  const std::string bus = " --bus cannelloni:127.0.0.1:21990";
  const std::string png = (std::filesystem::temp_directory_path() / "x.png").string();
  for (const std::string& args :
       {"--seed 1e30" + bus, "--seed inf" + bus, "--seed 1.5" + bus, "--seed -1" + bus,
        "--duration inf" + bus, "--duration nan" + bus, "--duration -1" + bus,
        std::string("--bus cannelloni:127.0.0.1:999999"), std::string("--bus cannelloni:127.0.0.1"),
        std::string("--bus="), std::string("--bus ''"), "--plant=" + bus, "--truth-csv=" + bus,
        "--joint arm --sweep " + png, "--sweep " + png + bus, std::string("--frobnicate")}) {
    const ProgramRun r = sim(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_EQ(r.out.rfind("exc-sim: error: ", 0), 0u) << args << ": " << r.out;
    EXPECT_NE(r.out.find(flag_of(args)), std::string::npos) << args << ": " << r.out;
  }
  // No mode at all is a usage error too, not a silent exit.
  const ProgramRun none = sim("--seed 3");
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.out.find("give --bus, --plot-side-view, --sweep or --write-plant"), std::string::npos)
      << none.out;
}

TEST(ExcSimCli, ABadPlantFileExitsTwoAndABusThatCannotOpenExitsOne) {
  const ProgramRun plant = sim("--plant /nonexistent/plant.yaml --bus cannelloni:127.0.0.1:21990");
  EXPECT_EQ(plant.code, 2) << plant.out;
  EXPECT_NE(plant.out.find("/nonexistent/plant.yaml"), std::string::npos) << plant.out;
  const ProgramRun bus = sim("--bus replay:/nonexistent/frames.log --duration 0.01");
  EXPECT_EQ(bus.code, 1) << bus.out;
}

TEST(ExcSimCli, TheMultiprocessFlagsStillServeThePlant) {
  const std::string csv =
      (std::filesystem::temp_directory_path() / ("exc_sim_cli_" + std::to_string(::getpid()) + ".csv"))
          .string();
  const ProgramRun r =
      sim("--bus cannelloni:127.0.0.1:21992:21993 --duration 0.05 --seed 7 --truth-csv " + csv);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("seed 7"), std::string::npos) << r.out;
  std::ifstream in(csv);
  std::string header;
  EXPECT_TRUE(std::getline(in, header)) << "no truth CSV written";
  std::filesystem::remove(csv);
}

// ---- outside inputs: each case crashed, hung, ran a command or was misread --------

/// Text for the shell program_run uses, delivering `s` to the program as one argument.
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class ExcSimInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("exc_sim_input_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(ExcSimInput, APlotFileNameIsNeverRunAsAShellCommand) {
  // std::system() ran this: the quote closes the script's quoting and $(...) runs touch (in the
  // working directory of exc-sim, which is ours).
  const std::string name = "INJECTED_" + std::to_string(::getpid());
  const std::filesystem::path marker = std::filesystem::current_path() / name;
  std::filesystem::remove(marker);
  const std::string png = (dir_ / ("x'$(touch " + name + ")'.png")).string();
  const ProgramRun r = sim("--plot-side-view " + quoted(png));
  EXPECT_FALSE(std::filesystem::exists(marker)) << "the file name ran a command: " << r.out;
  std::filesystem::remove(marker);
  // The plot itself is the plotting script's business (python3-matplotlib); the CSV is ours,
  // written under the very name given.
  EXPECT_TRUE(std::filesystem::exists(png + ".csv")) << r.out;
  EXPECT_TRUE(r.code == 0 || r.out.find("plotting failed") != std::string::npos) << r.code << ": " << r.out;
}

TEST_F(ExcSimInput, PlantFilesThatAreNotRegularFilesExitTwoWithoutBlocking) {
  const std::string fifo = (dir_ / "plant.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string bus = " --bus cannelloni:127.0.0.1:21994 --duration 0.01";
  const struct {
    std::string plant;
    std::string rule;
  } cases[] = {
      {dir_.string(), "is a directory, expected a plant file"},
      {fifo, "is a FIFO (named pipe), expected a plant file (a regular file)"},
      {"/dev/zero", "is a character device, expected a plant file (a regular file)"},
  };
  for (const auto& c : cases) {
    const ProgramRun r = sim("--plant " + quoted(c.plant) + bus);
    EXPECT_EQ(r.code, 2) << c.plant << ": " << r.out;
    EXPECT_NE(r.out.find(c.plant + ": (no position): (file): " + c.rule), std::string::npos) << r.out;
  }
}

TEST_F(ExcSimInput, ReplayLogsThatAreNotRegularFilesExitOne) {
  const std::string fifo = (dir_ / "log.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& log : {fifo, std::string("/dev/zero")}) {
    const ProgramRun r = sim("--bus " + quoted("replay:" + log) + " --duration 0.01");
    EXPECT_EQ(r.code, 1) << log << ": " << r.out;
    EXPECT_NE(r.out.find("replay:" + log + ": is a "), std::string::npos) << r.out;
  }
}

TEST_F(ExcSimInput, DurationsThatRoundToNothingOrOverflowAreUsageErrors) {
  // 1e-12 s rounded to 0 ns, which meant "until a signal": exc-sim never stopped.
  for (const char* d : {"1e-12", "0.0005", "1e300", "1e10"}) {
    const ProgramRun r = sim(std::string("--duration ") + d + " --bus cannelloni:127.0.0.1:21994");
    EXPECT_EQ(r.code, 2) << d << ": " << r.out;
    EXPECT_NE(r.out.find("--duration: must be 0 or in [0.001, 31536000]"), std::string::npos)
        << d << ": " << r.out;
  }
}

TEST_F(ExcSimInput, AnAllDigitHostIsRefusedNotReadAsAnAddress) {
  // getaddrinfo("999999") is 0.15.66.63: a port typed in the host's place was served there.
  for (const char* url :
       {"cannelloni:999999:20000", "cannelloni:127.1:20000", "cannelloni:0x7f000001:20000"}) {
    const ProgramRun r = sim(std::string("--bus ") + url + " --duration 0.01");
    EXPECT_EQ(r.code, 2) << url << ": " << r.out;
    EXPECT_NE(r.out.find("--bus: host '"), std::string::npos) << url << ": " << r.out;
  }
}

TEST_F(ExcSimInput, AnLcmUrlWithoutAServerIsAnErrorNotAnAbort) {
  // liblcm's tcpq provider without a server: FD_SET(-1) aborted exc-sim (SIGABRT, exit 134).
  const ProgramRun r = sim("--bus cannelloni:127.0.0.1:21994 --duration 0.01 --lcm tcpq://127.0.0.1:1");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("exc-sim: error: LCM: URL 'tcpq://127.0.0.1:1' gave no receive descriptor"),
            std::string::npos)
      << r.out;
}

TEST_F(ExcSimInput, OutputPathsThatAreDirectoriesAreUsageErrors) {
  for (const std::string flag : {"--write-plant", "--truth-csv", "--sweep-csv", "--plot-side-view"}) {
    std::string args = flag + " " + quoted(dir_.string());
    if (flag == "--truth-csv") args += " --bus cannelloni:127.0.0.1:21994 --duration 0.01";
    const ProgramRun r = sim(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(flag + ": '" + dir_.string() + "' is a directory"), std::string::npos)
        << args << ": " << r.out;
  }
}

// --realtime / --priority, as excavatord's: the plant loop asks for SCHED_FIFO and locked memory
// (a plant stalled by a busy VM starves the daemon of sensor frames: its 25 ms staleness trips).
TEST(ExcSimCli, RealtimeIsExcavatordsOption) {
  const ProgramRun help = sim("--help");
  for (const char* text : {"--realtime enforce|try|ignore", "(default: try)", "--priority", "(default: 70)"})
    EXPECT_NE(help.out.find(text), std::string::npos) << text << " not in\n" << help.out;
  const std::string bus = " --bus cannelloni:127.0.0.1:21994:21995 --duration 0.05";
  for (const std::string& args :
       {"--realtime on" + bus, "--realtime=" + bus, "--priority 0" + bus, "--priority 100" + bus,
        "--priority 1.5" + bus, std::string("--realtime try --sweep x.png")}) {
    const ProgramRun r = sim(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(flag_of(args)), std::string::npos) << args << ": " << r.out;
  }
  const ProgramRun ignore = sim("--realtime ignore" + bus);
  EXPECT_EQ(ignore.code, 0) << ignore.out;
  EXPECT_NE(ignore.out.find("real-time: real-time scheduling not requested"), std::string::npos)
      << ignore.out;
  // try: what was granted is reported, and the plant is served either way.
  const ProgramRun attempt = sim("--realtime=try --priority 11" + bus);
  EXPECT_EQ(attempt.code, 0) << attempt.out;
  const bool fifo = attempt.out.find("SCHED_FIFO priority 11") != std::string::npos;
  const bool refused = attempt.out.find("SCHED_FIFO refused") != std::string::npos;
  EXPECT_TRUE(fifo != refused) << attempt.out;
  EXPECT_NE(attempt.out.find("stopped at t ="), std::string::npos) << attempt.out;
  // enforce: runs where both are granted, else exits 2 saying why, before serving anything.
  auto expect_enforce = [&](const ProgramRun& enforce) {
    const bool granted = enforce.out.find("memory locked; SCHED_FIFO priority 11") != std::string::npos;
    if (granted) {
      EXPECT_EQ(enforce.code, 0) << enforce.out;
    } else {
      EXPECT_EQ(enforce.code, 2) << enforce.out;
      EXPECT_NE(enforce.out.find("--realtime=enforce and real-time set-up failed"), std::string::npos)
          << enforce.out;
      EXPECT_EQ(enforce.out.find("stopped at t ="), std::string::npos) << enforce.out;
    }
    return granted;
  };
  (void)expect_enforce(sim("--realtime=enforce --priority 11" + bus));
  // Without the right to either (no CAP_SYS_NICE / CAP_IPC_LOCK, RLIMIT_RTPRIO 0, a small
  // RLIMIT_MEMLOCK), so that the refusal is exercised here too; try still serves the plant.
  if (std::filesystem::exists("/usr/bin/prlimit") && std::filesystem::exists("/usr/bin/setpriv")) {
    const std::string jail = std::string(::geteuid() == 0 ? "--bounding-set -sys_nice,-ipc_lock " : "") +
                             "--inh-caps -all -- /usr/bin/prlimit --rtprio=0 --memlock=65536 '" +
                             EXC_SIM_EXE + "' ";
    const ProgramRun jailed =
        run_program("/usr/bin/setpriv", jail + "--realtime=enforce --priority 11" + bus);
    if (jailed.out.rfind("setpriv:", 0) == 0) return;  // not allowed to drop them here: nothing to judge
    EXPECT_FALSE(expect_enforce(jailed)) << jailed.out;
    EXPECT_NE(jailed.out.find("SCHED_FIFO refused"), std::string::npos) << jailed.out;
    const ProgramRun refused_try = run_program("/usr/bin/setpriv", jail + "--realtime=try" + bus);
    EXPECT_EQ(refused_try.code, 0) << refused_try.out;
    EXPECT_NE(refused_try.out.find("SCHED_FIFO refused"), std::string::npos) << refused_try.out;
    EXPECT_NE(refused_try.out.find("stopped at t ="), std::string::npos) << refused_try.out;
  }
}

// An output over the plant file truncated the plant (exit 0 for --sweep-csv): every output that
// names the plant (by another spelling or a link too) is a usage error, the plant untouched.
TEST_F(ExcSimInput, AnOutputThatIsThePlantFileIsRefusedAndThePlantKept) {
  const std::filesystem::path plant = dir_ / "plant.yaml";
  std::filesystem::copy_file(EXC_SOURCE_DIR "/sim/plants/ze205e.yaml", plant);
  std::filesystem::create_symlink(plant, dir_ / "link.yaml");
  const std::string before = [&] {
    std::ifstream in(plant);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  const std::string bus = " --bus cannelloni:127.0.0.1:21994 --duration 0.01";
  const std::pair<std::string, std::string> cases[] = {
      {"--truth-csv " + plant.string() + bus, "--truth-csv"},
      {"--truth-csv " + (dir_ / "." / "plant.yaml").string() + bus, "--truth-csv"},
      {"--sweep-csv " + (dir_ / "link.yaml").string(), "--sweep-csv"},
      {"--write-plant " + plant.string(), "--write-plant"},
  };
  for (const auto& [args, flag] : cases) {
    const ProgramRun r = sim("--plant " + plant.string() + " " + args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(flag + ": "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("is the same file as the plant file (--plant) " + plant.string()), std::string::npos)
        << r.out;
    std::ifstream in(plant);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), before) << args;
  }
}

// The CSV writers opened their output with fopen("w"): a FIFO blocked exc-sim for ever, a device
// was written to. Now refused (exit 1, naming it), and the special file is left as it was.
TEST_F(ExcSimInput, ACsvOutputThatIsNotARegularFileIsRefusedWithoutBlocking) {
  const std::string fifo = (dir_ / "out.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::vector<std::string> runs{"--sweep-csv " + fifo,
                                "--truth-csv " + fifo + " --bus cannelloni:127.0.0.1:21994 --duration 0.01"};
  // As root a device node of our own, never the system's /dev/null (a regression would replace it).
  const std::string dev = (dir_ / "null").string();
  const bool root = ::geteuid() == 0;
  if (root) {
    ASSERT_EQ(::mknod(dev.c_str(), S_IFCHR | 0600, ::makedev(1, 3)), 0);
    runs.push_back("--sweep-csv " + dev);
  }
  for (const std::string& args : runs) {
    const ProgramRun r = sim(args);
    EXPECT_EQ(r.code, 1) << args << ": " << r.out;
    EXPECT_NE(r.out.find("expected a regular file to replace; not written"), std::string::npos) << r.out;
  }
  EXPECT_EQ(std::filesystem::status(fifo).type(), std::filesystem::file_type::fifo);
  if (root) {
    EXPECT_EQ(std::filesystem::symlink_status(dev).type(), std::filesystem::file_type::character);
  }
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, root ? 2 : 1);  // no temporary left
}

}  // namespace
}  // namespace exc::test
