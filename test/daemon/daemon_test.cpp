// run_daemon() end to end on the sim bus in lock-step: the period comes from the machine file
// through the LoopRunner (a 20 ms file runs half the cycles of a 10 ms one for the same
// duration), and the product's summary carries no simulated ground truth.
#include "daemon.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace exc::daemon {
namespace {

// config/machines/ze205e.yaml with plc.command_period_s replaced.
std::string machine_file_with_period(const std::string& period) {
  std::ifstream in(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string key = "command_period_s: 0.01";
  const auto at = s.find(key);
  if (at == std::string::npos) return "";
  s.replace(at, key.size(), "command_period_s: " + period);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("excavatord_daemon_test_" + period + "_" + std::to_string(::getpid()) + ".yaml"))
                               .string();
  std::ofstream(path) << s;
  return path;
}

std::string run(const std::string& machine_file, int& rc) {
  Options o;
  o.machine_file = machine_file;
  o.bus = "sim";
  o.lcm_url = "memq://";
  o.lockstep = true;
  o.duration_s = 1.0;
  o.status_interval_s = 0;
  o.realtime = RealtimePolicy::kIgnore;
  std::ostringstream out, err;
  g_stop_requested = false;
  rc = run_daemon(o, out, err);
  return out.str() + err.str();
}

TEST(Daemon, LockstepRunsTheMachineFilesPeriodAndPrintsNoTruth) {
  for (const char* period : {"0.01", "0.02"}) {
    const std::string file = machine_file_with_period(period);
    ASSERT_FALSE(file.empty()) << "the machine file has no 'command_period_s: 0.01' to replace";
    int rc = -1;
    const std::string text = run(file, rc);
    std::filesystem::remove(file);
    EXPECT_EQ(rc, 0) << text;
    const std::string expect = std::string(period) == "0.01" ? "summary: 100 cycles (1 s of control"
                                                             : "summary: 50 cycles (1 s of control";
    EXPECT_NE(text.find(expect), std::string::npos) << text;
    EXPECT_EQ(text.find("truth"), std::string::npos) << text;
  }
}

// A bus with nothing on it (cannelloni to a port no one sends from): the status lines and the
// summary say the sensors were never heard and show no pose (it printed theta=[0 3.142 0],
// "sensor age 0 ms", "no fault").
TEST(Daemon, OnABusWithNoFramesTheConsoleSaysNoSensorWasHeardAndShowsNoPose) {
  Options o;
  o.machine_file = EXC_SOURCE_DIR "/config/machines/ze205e.yaml";
  o.bus = "cannelloni:127.0.0.1:21998:21999";
  o.lcm_url = "memq://";
  o.duration_s = 0.5;
  o.status_interval_s = 0.15;
  o.realtime = RealtimePolicy::kIgnore;
  std::ostringstream out, err;
  g_stop_requested = false;
  ASSERT_EQ(run_daemon(o, out, err), 0) << err.str();
  const std::string text = out.str();
  for (const char* expect :
       {"theta=[unknown] tip=unknown",
        "sensors: boom never heard, stick never heard, bucket never heard, cab never heard",
        "summary: sensors: boom never heard, stick never heard, bucket never heard, cab never heard",
        "PLC status stale"})
    EXPECT_NE(text.find(expect), std::string::npos) << expect << " not in\n" << text;
  EXPECT_EQ(text.find("3.142"), std::string::npos) << text;
  EXPECT_EQ(text.find("sensor age"), std::string::npos) << text;
}

TEST(Daemon, AnUnknownBusSchemeIsAStartUpErrorNamingTheKnownOnes) {
  Options o;
  o.machine_file = EXC_SOURCE_DIR "/config/machines/ze205e.yaml";
  o.bus = "vcan:can0";
  o.lcm_url = "memq://";
  std::ostringstream out, err;
  EXPECT_EQ(run_daemon(o, out, err), 2);
  EXPECT_NE(err.str().find("unknown scheme 'vcan'"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("sim[:PLANT.yaml]"), std::string::npos) << err.str();
}

}  // namespace
}  // namespace exc::daemon
