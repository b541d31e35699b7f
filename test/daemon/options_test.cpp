#include "options.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>

#include <cstring>
#include <filesystem>
#include <fstream>

namespace exc::daemon {
namespace {

Options parse(std::vector<const char*> args) {
  args.insert(args.begin(), "excavatord");
  return parse_options(static_cast<int>(args.size()), args.data());
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(std::vector<const char*> args) {
  try {
    parse(std::move(args));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Options, DefaultsAreTheEmbeddedSimulator) {
  if (!build_defaults().source_machine) GTEST_SKIP() << "the cab PC's build: no simulator";
  const Options o = parse({});
  EXPECT_EQ(o.bus, "sim");
  EXPECT_FALSE(o.lockstep);
  EXPECT_NE(o.machine_file.find("ze205e.yaml"), std::string::npos);
}

// The cab PC's build (no simulator) starts on the machine's bus, and without an installed machine
// file it has none: never the nominal file of the source tree. (packaging.cab_pc_deb runs that
// build's excavatord itself.)
TEST(Options, TheCabBuildDefaultsToTheMachinesBusAndHasNoMachineFileOfItsOwn) {
  EXPECT_EQ(build_defaults(false).bus, "socketcan:can0");
  EXPECT_FALSE(build_defaults(false).source_machine);
  EXPECT_EQ(build_defaults(true).bus, "sim");
  // This test host has no installed machine file (the prefix's etc/excavatord/machine.yaml).
  EXPECT_EQ(default_machine_file(build_defaults(false)), "");
  EXPECT_NE(default_machine_file(build_defaults(true)).find("config/machines/ze205e.yaml"),
            std::string::npos);
}

TEST(Options, FlagsInBothSpellings) {
  const Options o =
      parse({"--bus", "cannelloni:127.0.0.1:20000", "--realtime=ignore", "--duration=2.5", "--seed", "9"});
  EXPECT_EQ(o.bus, "cannelloni:127.0.0.1:20000");
  EXPECT_EQ(o.realtime, RealtimePolicy::kIgnore);
  EXPECT_DOUBLE_EQ(o.duration_s, 2.5);
  EXPECT_EQ(o.seed, 9u);
}

TEST(Options, BadFlagsAreNamed) {
  EXPECT_NE(error_of({"--frobnicate"}).find("--frobnicate"), std::string::npos);
  EXPECT_NE(error_of({"--duration", "soon"}).find("--duration"), std::string::npos);
  EXPECT_NE(error_of({"--realtime=always"}).find("--realtime"), std::string::npos);
  EXPECT_NE(error_of({"--bus"}).find("--bus: 1 required URL missing"), std::string::npos)
      << error_of({"--bus"});
  EXPECT_NE(error_of({"--bus", "socketcan:can0", "--lockstep"}).find("--lockstep"), std::string::npos);
}

TEST(Options, LockstepIsAFlagWithoutAValue) {
  // The defect: `--lockstep=no` used to turn lock-step on.
  for (const char* bad : {"--lockstep=no", "--lockstep=false", "--lockstep=0", "--lockstep="}) {
    const std::string e = error_of({bad});
    EXPECT_NE(e.find("--lockstep: is a flag and takes no value"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_TRUE(parse({"--lockstep"}).lockstep);
  EXPECT_FALSE(parse({}).lockstep);
}

TEST(Options, AnEmptyValueIsAnErrorNamingTheFlag) {
  // The defect: `--machine=` silently used the default machine file.
  EXPECT_NE(error_of({"--machine="}).find("--machine: empty value"), std::string::npos)
      << error_of({"--machine="});
  EXPECT_NE(error_of({"--machine", ""}).find("--machine: empty value"), std::string::npos);
  // `--machine= --lockstep` must not take "--lockstep" as the machine file.
  EXPECT_NE(error_of({"--machine=", "--lockstep"}).find("--machine: empty value"), std::string::npos);
  for (const char* flag :
       {"--bus=", "--lcm=", "--key=", "--config=", "--realtime=", "--seed=", "--duration="})
    EXPECT_EQ(error_of({flag}).rfind(std::string(flag, std::strlen(flag) - 1) + ": ", 0), 0u)
        << flag << ": " << error_of({flag});
  EXPECT_EQ(parse({"--machine=/srv/m.yaml"}).machine_file, "/srv/m.yaml");
}

TEST(Options, NumbersAreFiniteInRangeAndIntegralWhereTheyMustBe) {
  for (const char* seed : {"1e30", "inf", "1.5", "-1", "nan", "0x10", "", "18446744073709551616"}) {
    const std::string e = error_of({"--seed", seed});
    EXPECT_EQ(e.rfind("--seed: ", 0), 0u) << seed << ": " << e;
  }
  EXPECT_EQ(parse({"--seed", "18446744073709551615"}).seed, 18446744073709551615ULL);
  EXPECT_EQ(parse({"--seed", "010"}).seed, 10u);  // plain decimal, never octal
  for (const char* d : {"inf", "nan", "-1", "-inf", "1e999", "2s", ""}) {
    const std::string e = error_of({"--duration", d});
    EXPECT_EQ(e.rfind("--duration: ", 0), 0u) << d << ": " << e;
  }
  EXPECT_DOUBLE_EQ(parse({"--duration", "1e1"}).duration_s, 10.0);
  for (const char* p : {"0", "100", "1.5", "-5", "80x", "nan"}) {
    const std::string e = error_of({"--priority", p});
    EXPECT_EQ(e.rfind("--priority: must be an integer in 1..99", 0), 0u) << p << ": " << e;
  }
  EXPECT_EQ(parse({"--priority", "1"}).priority, 1);
  EXPECT_EQ(parse({"--priority=99"}).priority, 99);
  EXPECT_NE(error_of({"--status-interval", "-0.5"}).find("--status-interval: must be in [0, 3600]"),
            std::string::npos);
  // 1e300 once overflowed the console thread's wait: it spun and blocked shutdown.
  EXPECT_NE(error_of({"--status-interval", "1e300"}).find("--status-interval: must be in [0, 3600]"),
            std::string::npos);
}

TEST(Options, BadPortsOnTheCommandLineAreRefused) {
  for (const char* bus : {"cannelloni:127.0.0.1:99999", "cannelloni:127.0.0.1:0", "cannelloni:127.0.0.1:x",
                          "cannelloni:127.0.0.1:20000:70000", "cannelloni:127.0.0.1"}) {
    const std::string e = error_of({"--bus", bus});
    EXPECT_EQ(e.rfind("--bus: ", 0), 0u) << bus << ": " << e;
  }
  EXPECT_EQ(parse({"--bus", "cannelloni:127.0.0.1:21001:0"}).bus, "cannelloni:127.0.0.1:21001:0");
}

TEST(Options, HelpAndVersionAreAnswersNotErrors) {
  EXPECT_TRUE(parse({"--help"}).help);
  EXPECT_TRUE(parse({"-h"}).help);
  EXPECT_TRUE(parse({"--version"}).version);
  const std::string text = usage();
  for (const char* option : {"--config FILE", "--machine FILE", "--bus URL", "--lcm URL", "--key FILE",
                             "--lockstep", "--duration S", "--seed N", "--realtime POLICY", "--priority N",
                             "--status-interval S", "--help", "--version"})
    EXPECT_NE(text.find(option), std::string::npos) << option << " not in\n" << text;
  for (const char* def : {"(default: sim)", "(default: udpm://239.255.76.67:7667?ttl=0)", "(default: 0)",
                          "(default: 1)", "(default: try)", "(default: 80)", "Exit status: 0"})
    EXPECT_NE(text.find(def), std::string::npos) << def << " not in\n" << text;
}

TEST(Options, ConfigFileIsReadAndFlagsOverrideIt) {
  const std::string f =
      write_temp("excd_ok.yaml", "bus: replay:/srv/x.log\nlcm: memq://\nrealtime: ignore\npriority: 40\n");
  const Options o = parse({"--config", f.c_str(), "--bus", "sim"});
  EXPECT_EQ(o.bus, "sim");
  EXPECT_EQ(o.lcm_url, "memq://");
  EXPECT_EQ(o.priority, 40);
  // A flag before --config wins too, and a flag the file also sets overrides it.
  const Options p = parse({"--priority", "70", "--config", f.c_str()});
  EXPECT_EQ(p.priority, 70);
  EXPECT_EQ(p.bus, "replay:/srv/x.log");
  EXPECT_EQ(p.realtime, RealtimePolicy::kIgnore);
  EXPECT_EQ(parse({"--config", f.c_str(), "--realtime=enforce"}).realtime, RealtimePolicy::kEnforce);
  // A bad flag is reported even though the file is fine.
  EXPECT_EQ(error_of({"--config", f.c_str(), "--priority", "0"}).rfind("--priority: ", 0), 0u);
}

TEST(Options, BrokenConfigFilesNameFileLineAndColumn) {
  const std::string unknown = write_temp("excd_unknown.yaml", "bus: sim\nbsu: sim\n");
  EXPECT_NE(error_of({"--config", unknown.c_str()}).find("excd_unknown.yaml:2:1: bsu: unknown key"),
            std::string::npos)
      << error_of({"--config", unknown.c_str()});
  const std::string badprio = write_temp("excd_prio.yaml", "priority: 200\n");
  EXPECT_NE(error_of({"--config", badprio.c_str()}).find(":1:11: priority"), std::string::npos)
      << error_of({"--config", badprio.c_str()});
  const std::string garbled = write_temp("excd_garbled.yaml", "bus: [sim\n");
  EXPECT_NE(error_of({"--config", garbled.c_str()}).find("not valid YAML"), std::string::npos);
  EXPECT_NE(error_of({"--config", "/nonexistent/excd.yaml"}).find("cannot be read"), std::string::npos);
  EXPECT_NE(error_of({"--config", "/tmp"}).find("is a directory"), std::string::npos);
}

// ---- the program itself: exit codes and what it prints --------------------------------------

struct ProgramRun {
  int code = -1;
  std::string out;  ///< stdout and stderr
};

ProgramRun excavatord(const std::string& args) {
  ProgramRun r;
  FILE* p = ::popen((std::string(EXCAVATORD_EXE) + " " + args + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(ExcavatordProgram, HelpVersionAndUsageErrors) {
  const ProgramRun help = excavatord("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_EQ(help.out, usage());
  const ProgramRun version = excavatord("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_EQ(version.out, std::string("excavatord ") + EXC_PROJECT_VERSION + "\n");
  // Usage errors exit 2 before anything runs, naming the flag.
  for (const char* bad : {"--lockstep=no", "--machine=", "--seed 1e30", "--duration inf", "--priority 100",
                          "--bus cannelloni:127.0.0.1:99999", "--frobnicate"}) {
    const ProgramRun r = excavatord(bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    const std::string flag = std::string(bad).substr(0, std::string(bad).find_first_of(" ="));
    EXPECT_NE(r.out.find("excavatord: error: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(flag), std::string::npos) << bad << ": " << r.out;
  }
  // A machine file that cannot be read is a failed start: 2, with the file named.
  const ProgramRun missing =
      excavatord("--machine /nonexistent/m.yaml --realtime=ignore --lcm memq:// --duration 1");
  EXPECT_EQ(missing.code, 2) << missing.out;
  EXPECT_NE(missing.out.find("/nonexistent/m.yaml"), std::string::npos) << missing.out;
}

}  // namespace
}  // namespace exc::daemon
