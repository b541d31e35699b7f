#include "options.hpp"

#include <gtest/gtest.h>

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
  const Options o = parse({});
  EXPECT_EQ(o.bus, "sim");
  EXPECT_FALSE(o.lockstep);
  EXPECT_NE(o.machine_file.find("ze205e.yaml"), std::string::npos);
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
  EXPECT_NE(error_of({"--bus"}).find("needs a value"), std::string::npos);
  EXPECT_NE(error_of({"--bus", "socketcan:can0", "--lockstep"}).find("--lockstep"), std::string::npos);
}

TEST(Options, ConfigFileIsReadAndFlagsOverrideIt) {
  const std::string f =
      write_temp("excd_ok.yaml", "bus: replay:/tmp/x.log\nlcm: memq://\nrealtime: ignore\npriority: 40\n");
  const Options o = parse({"--config", f.c_str(), "--bus", "sim"});
  EXPECT_EQ(o.bus, "sim");
  EXPECT_EQ(o.lcm_url, "memq://");
  EXPECT_EQ(o.priority, 40);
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

}  // namespace
}  // namespace exc::daemon
