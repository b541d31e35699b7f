// The daemon config file on the config engine: the same rules and the same error format as
// machine and plant files, and one test that all three kinds say the same thing for the same
// kind of error.
#include "daemon_config.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "exc/core/machine_config.hpp"
#include "exc/sim/plant_config.hpp"

namespace exc::daemon {
namespace {

namespace fs = std::filesystem;

class DaemonConfigFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "exc_daemon_config_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  /// The ConfigError loading `text` raises (fails the test when it loads).
  core::ConfigError refusal(const std::string& text) const {
    const std::string file = write("excavatord.yaml", text);
    Options o;
    try {
      load_daemon_config_file(file, o);
    } catch (const core::ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "accepted:\n" << text;
    return core::ConfigError("", 0, 0, "", "");
  }

  fs::path dir_;
};

TEST_F(DaemonConfigFile, TheShippedFileLoads) {
  Options o;
  load_daemon_config_file(EXC_SOURCE_DIR "/config/excavatord.yaml", o);
  EXPECT_EQ(o.bus, "socketcan:can0");
  EXPECT_EQ(o.realtime, RealtimePolicy::kEnforce);
  EXPECT_EQ(o.priority, 80);
  EXPECT_EQ(o.status_interval_s, 0.0);
  EXPECT_EQ(o.machine_file, EXC_SOURCE_DIR "/config/machine.yaml");  // relative to the file
}

TEST_F(DaemonConfigFile, AbsentKeysKeepWhatTheOptionsHold) {
  Options o;
  o.priority = 42;
  o.machine_file = "/etc/excavatord/machine.yaml";
  load_daemon_config_file(write("a.yaml", "bus: sim\nseed: 18446744073\n"), o);
  EXPECT_EQ(o.bus, "sim");
  EXPECT_EQ(o.seed, 18446744073U);
  EXPECT_EQ(o.priority, 42);
  EXPECT_EQ(o.machine_file, "/etc/excavatord/machine.yaml");
}

// key_file, sim:PLANT and replay:LOG resolved against the working directory while machine was
// resolved against the file: the daemon used whichever command.key lay where it was started.
// One rule now: every relative path in the file is relative to the file.
TEST_F(DaemonConfigFile, EveryRelativePathIsRelativeToTheFileNotTheWorkingDirectory) {
  fs::create_directories(dir_ / "etc" / "keys");
  fs::create_directories(dir_ / "cwd");
  const std::string file = write(
      "etc/excavatord.yaml", "machine: machine.yaml\nkey_file: keys/command.key\nbus: sim:plants/p.yaml\n");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_ / "cwd");  // elsewhere: a command.key here must not be the one used
  Options o;
  load_daemon_config_file(file, o);
  EXPECT_EQ(o.machine_file, (dir_ / "etc" / "machine.yaml").string());
  EXPECT_EQ(o.key_file, (dir_ / "etc" / "keys" / "command.key").string());
  EXPECT_EQ(o.bus, "sim:" + (dir_ / "etc" / "plants" / "p.yaml").string());
  Options r;
  load_daemon_config_file(write("etc/replay.yaml", "bus: replay:logs/frames.log\n"), r);
  EXPECT_EQ(r.bus, "replay:" + (dir_ / "etc" / "logs" / "frames.log").string());
  // Absolute paths, other buses and a bare sim stay as written; absent keys keep the options'.
  Options a;
  a.key_file = "given/on/the/command/line.key";
  load_daemon_config_file(write("etc/abs.yaml", "key_file: /etc/excavatord/command.key\nbus: sim\n"), a);
  EXPECT_EQ(a.key_file, "/etc/excavatord/command.key");
  EXPECT_EQ(a.bus, "sim");
  Options b;
  b.key_file = "given.key";
  load_daemon_config_file(write("etc/can.yaml", "bus: cannelloni:127.0.0.1:20000\n"), b);
  EXPECT_EQ(b.bus, "cannelloni:127.0.0.1:20000");
  EXPECT_EQ(b.key_file, "given.key");
  fs::current_path(cwd);
}

TEST_F(DaemonConfigFile, ARefusedFileChangesNothing) {
  Options o;
  const std::string file = write("a.yaml", "bus: replay:/x\npriority: 0\n");
  EXPECT_THROW(load_daemon_config_file(file, o), core::ConfigError);
  EXPECT_EQ(o.bus, Options{}.bus);
}

TEST_F(DaemonConfigFile, ErrorsNameFileLineColumnKeyAndRule) {
  const auto e = refusal("bus: sim\npriority: 200\n");
  EXPECT_EQ(std::string(e.what()),
            (dir_ / "excavatord.yaml").string() + ":2:11: priority: must be in [1, 99] (got 200)");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.column(), 11);
  EXPECT_EQ(e.key_path(), "priority");
  const auto u = refusal("bus: sim\nbsu: sim\n");
  EXPECT_EQ(u.key_path(), "bsu");
  EXPECT_EQ(u.line(), 2);
  EXPECT_NE(u.rule().find("unknown key"), std::string::npos);
}

TEST_F(DaemonConfigFile, EveryStrictnessRuleHolds) {
  EXPECT_NE(refusal("priority: 1.5\n").rule().find("expected an integer"), std::string::npos);
  EXPECT_NE(refusal("priority: 010\n").rule().find("leading zero"), std::string::npos);
  EXPECT_NE(refusal("priority: 0x10\n").rule().find("hexadecimal is not allowed"), std::string::npos);
  EXPECT_NE(refusal("priority: --50\n").rule().find("expected an integer"), std::string::npos);
  EXPECT_NE(refusal("priority: \"50\"\n").rule().find("the quoted string"), std::string::npos);
  EXPECT_NE(refusal("status_interval_s: \"5.7\"\n").rule().find("expected a number, got the quoted string"),
            std::string::npos);
  EXPECT_NE(refusal("status_interval_s: .nan\n").rule().find("finite"), std::string::npos);
  EXPECT_NE(refusal("status_interval_s: .inf\n").rule().find("finite"), std::string::npos);
  EXPECT_NE(refusal("status_interval_s: -1\n").rule().find("3600"), std::string::npos);
  // A huge interval once overflowed the console thread's wait: bounded.
  EXPECT_NE(refusal("status_interval_s: 1e300\n").rule().find("3600"), std::string::npos);
  EXPECT_NE(refusal("seed: -1\n").rule().find("must be in [0,"), std::string::npos);
  EXPECT_NE(refusal("realtime: always\n").rule().find("must be one of: enforce, try, ignore"),
            std::string::npos);
  EXPECT_NE(refusal("machine:\n").rule().find("expected a string, got an empty value"), std::string::npos);
  EXPECT_NE(refusal("machine: \"\"\n").rule().find("must not be empty"), std::string::npos);
  EXPECT_NE(refusal("bus: [sim]\n").rule().find("expected a string, got a sequence"), std::string::npos);
  const auto dup = refusal("bus: sim\npriority: 10\nbus: socketcan:can0\n");
  EXPECT_EQ(dup.line(), 3);
  EXPECT_EQ(dup.key_path(), "bus");
  EXPECT_NE(dup.rule().find("duplicate key (first at line 1)"), std::string::npos);
  // yaml-cpp 0.7 reports documents for ever on ",&\x18" without consuming input (a hang of
  // excavatord --config, found by fuzz_daemon_yaml): refused, and the call returns.
  EXPECT_FALSE(refusal(std::string(",&\x18")).rule().empty());
  const auto two = refusal("bus: sim\n---\nbus: socketcan:can0\n");
  EXPECT_EQ(two.line(), 3);
  EXPECT_EQ(two.rule(), "more than one YAML document");
  const auto alias = refusal("bus: &b sim\nlcm: *b\n");
  EXPECT_EQ(alias.line(), 1);
  EXPECT_NE(alias.rule().find("anchors and aliases"), std::string::npos);
  EXPECT_NE(refusal("bus: !!str sim\n").rule().find("YAML tags"), std::string::npos);
  EXPECT_NE(refusal("bus: {a: {b: c}}\n").rule().find("nested 3 levels deep"), std::string::npos);
  const auto syntax = refusal("bus: sim: x\n");
  EXPECT_EQ(syntax.key_path(), "(syntax)") << syntax.what();
  EXPECT_EQ(syntax.line(), 1);
  // A syntax error wins over the structural rules the half-parsed text seems to break.
  EXPECT_EQ(refusal("bus: [sim\n").key_path(), "(syntax)");
}

TEST_F(DaemonConfigFile, EmptyMissingAndDirectoryHaveNoPosition) {
  const std::string empty = write("empty.yaml", "# nothing\n");
  Options o;
  try {
    load_daemon_config_file(empty, o);
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        empty +
            ": (no position): (document): file is empty (expected a mapping of daemon config file settings)");
  }
  try {
    load_daemon_config_file((dir_ / "missing.yaml").string(), o);
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir_ / "missing.yaml").string() +
                  ": (no position): (file): cannot be read: No such file or directory");
  }
  try {
    load_daemon_config_file(dir_.string(), o);
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              dir_.string() + ": (no position): (file): is a directory, expected a daemon config file");
  }
}

TEST_F(DaemonConfigFile, WrittenTextReadsBackTheSame) {
  Options o;
  o.machine_file = "/etc/excavatord/machine.yaml";
  o.bus = "cannelloni:10.0.0.2:20000";
  o.key_file = "/etc/excavatord/command.key";
  o.realtime = RealtimePolicy::kIgnore;
  o.priority = 61;
  o.seed = 1234567890123ULL;
  o.status_interval_s = 0.1;
  const std::string text = daemon_config_to_yaml(o);
  Options back;
  parse_daemon_config(text, "/etc/excavatord/excavatord.yaml", back);
  EXPECT_EQ(back.machine_file, o.machine_file);
  EXPECT_EQ(back.bus, o.bus);
  EXPECT_EQ(back.lcm_url, o.lcm_url);
  EXPECT_EQ(back.key_file, o.key_file);
  EXPECT_EQ(back.realtime, o.realtime);
  EXPECT_EQ(back.priority, o.priority);
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_EQ(back.status_interval_s, o.status_interval_s);
}

// ---- one format for the three file kinds ---------------------------------------------------------

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Loads `text` as each file kind and returns what() with the file name cut off.
std::string machine_error(const std::string& text) {
  try {
    (void)core::parse_machine_config(text, "F");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}
std::string plant_error(const std::string& text) {
  try {
    (void)sim::load_plant_from_string(text, "F");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}
std::string daemon_error(const std::string& text) {
  Options o;
  try {
    parse_daemon_config(text, "F", o);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(OneErrorFormat, TheThreeFileKindsSayTheSameForTheSameError) {
  // The same broken first line prepended to a valid file of each kind.
  const std::string machine = read_text(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  const std::string plant = read_text(EXC_SOURCE_DIR "/sim/plants/ze205e.yaml");
  const std::string daemon = read_text(EXC_SOURCE_DIR "/config/excavatord.yaml");
  struct Case {
    std::string line;
    std::string expected;  // what() for a file named F whose first line is `line`
  };
  const Case cases[] = {
      {"zz_unknown: 1\n", "F:1:1: zz_unknown: unknown key (expected one of: "},
      {"a: &x 1\n", "F:1:4: (document): anchors and aliases (&, *) are not allowed in a "},
      {"a: b: c\n", "F:1:5: (syntax): not valid YAML: "},
      {"a: !!int 1\n", "F:1:4: (document): YAML tags (tag:yaml.org,2002:int) are not allowed"},
  };
  for (const Case& c : cases) {
    for (const auto& [kind, what] : {std::pair{"machine", machine_error(c.line + machine)},
                                     std::pair{"plant", plant_error(c.line + plant)},
                                     std::pair{"daemon", daemon_error(c.line + daemon)}}) {
      EXPECT_EQ(what.rfind(c.expected, 0), 0U)
          << kind << ": " << what << "\n  expected prefix " << c.expected;
    }
  }
  // A second document, a duplicate key, an empty text: same rule text everywhere.
  for (const auto& [kind, what] : {std::pair{"machine", machine_error(machine + "---\nx: 1\n")},
                                   std::pair{"plant", plant_error(plant + "---\nx: 1\n")},
                                   std::pair{"daemon", daemon_error(daemon + "---\nx: 1\n")}}) {
    EXPECT_NE(what.find(": (document): more than one YAML document"), std::string::npos)
        << kind << ": " << what;
  }
  for (const auto& [kind, what] : {std::pair{"machine", machine_error("name: a\nname: b\n")},
                                   std::pair{"plant", plant_error("plant: {name: a}\nplant: {name: b}\n")},
                                   std::pair{"daemon", daemon_error("bus: a\nbus: b\n")}}) {
    EXPECT_NE(what.find("F:2:1: "), std::string::npos) << kind << ": " << what;
    EXPECT_NE(what.find(": duplicate key (first at line 1)"), std::string::npos) << kind << ": " << what;
  }
  for (const auto& [kind, what] :
       {std::pair{"machine file", machine_error("")}, std::pair{"plant file", plant_error("")},
        std::pair{"daemon config file", daemon_error("")}}) {
    EXPECT_EQ(what, std::string("F: (no position): (document): file is empty (expected a mapping of ") +
                        kind + " settings)");
  }
}

}  // namespace
}  // namespace exc::daemon
