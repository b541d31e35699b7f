// Every program that takes --lcm checks the URL before liblcm sees it: `udpm://GROUP` without a
// port hung inside lcm_create (excavatord ignored --duration and had to be killed); an unknown
// provider, a unicast group, a port out of range or an unknown option was passed on. Each is a
// usage error now: exit 2 and a message naming --lcm and the problem. Run through `timeout`, so
// a program that hangs fails the case (exit 124) instead of the suite.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "program_run.hpp"

namespace exc::test {
namespace {

namespace fs = std::filesystem;

struct BadUrl {
  std::string url;
  std::string problem;  ///< part of the message
};

const std::vector<BadUrl>& bad_urls() {
  static const std::vector<BadUrl> v = {
      {"udpm://239.255.76.67", "needs a port"},
      {"udpm://239.255.76.67:0", "port '0' is not a number 1..65535"},
      {"udpm://239.255.76.67:70000", "port '70000' is not a number 1..65535"},
      {"udpm://10.0.0.1:7667", "is not a multicast address"},
      {"udpm://239.255.76:7667", "is not a dotted IPv4 address"},
      {"udpm://239.255.76.67:7667?tll=0", "option 'tll' is unknown to udpm://"},
      {"udpm://239.255.76.67:7667?ttl=999", "option ttl='999' is not an integer 0..255"},
      {"udpm://239.255.76.67:7667?ttl=0&ttl=1", "option 'ttl' is given twice"},
      {"memq://x", "memq:// takes no address"},
      {"bogus://x", "provider 'bogus://' is not one of"},
      {"239.255.76.67:7667", "has no provider"},
  };
  return v;
}

class LcmUrlCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lcm_url_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    key_ = (dir_ / "k.key").string();
    ASSERT_EQ(run_program(EXC_TELEOP_EXE, "keygen '" + key_ + "'").code, 0);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs `exe args` (args holds @URL@ where the URL goes) with every bad URL.
  void expect_refused(const std::string& exe, const std::string& args) {
    for (const BadUrl& b : bad_urls()) {
      std::string a = args;
      a.replace(a.find("@URL@"), 5, "'" + b.url + "'");
      const ProgramRun r = run_program("timeout", "20 '" + exe + "' " + a);
      EXPECT_EQ(r.code, 2) << exe << " " << a << ":\n" << r.out;
      EXPECT_NE(r.out.find("--lcm"), std::string::npos) << exe << " " << a << ":\n" << r.out;
      EXPECT_NE(r.out.find(b.problem), std::string::npos) << exe << " " << a << ":\n" << r.out;
    }
  }
  fs::path dir_;
  std::string key_;
};

TEST_F(LcmUrlCli, ExcavatordRefusesABadUrlWithExitTwo) {
  expect_refused(EXCAVATORD_EXE, "--bus sim --lockstep --duration 0.1 --realtime=ignore --lcm @URL@");
}

TEST_F(LcmUrlCli, ExcavatordRefusesABadUrlInItsConfigFile) {
  const std::string cfg = (dir_ / "d.yaml").string();
  std::ofstream(cfg) << "lcm: udpm://239.255.76.67\n";
  const ProgramRun r = run_program("timeout", "20 '" + std::string(EXCAVATORD_EXE) + "' --config '" + cfg +
                                                  "' --bus sim --lockstep --duration 0.1 --realtime=ignore");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(cfg + ": lcm: LCM URL needs a port"), std::string::npos) << r.out;
}

TEST_F(LcmUrlCli, ExcTeleopRefusesABadUrlWithExitTwo) {
  expect_refused(EXC_TELEOP_EXE, "--key '" + key_ + "' --lcm @URL@ task enable");
}

#ifdef EXC_SIM_EXE
TEST_F(LcmUrlCli, ExcSimRefusesABadUrlWithExitTwo) {
  expect_refused(EXC_SIM_EXE, "--bus cannelloni:127.0.0.1:1 --duration 0.1 --lcm @URL@");
}
#endif

TEST_F(LcmUrlCli, CalibrationToolsRefuseABadUrlWithExitTwo) {
  const std::string machine = std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml";
  const std::string out = (dir_ / "d.csv").string();
  expect_refused(EXC_CALIBRATE_ARM_EXE,
                 "collect --machine '" + machine + "' --out '" + out + "' --key '" + key_ + "' --lcm @URL@");
  expect_refused(EXC_FIT_JOINTS_EXE,
                 "collect --machine '" + machine + "' --out '" + out + "' --key '" + key_ + "' --lcm @URL@");
}

}  // namespace
}  // namespace exc::test
