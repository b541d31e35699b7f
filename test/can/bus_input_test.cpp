// Bus URLs and replay logs from outside (docs/RELIABILITY.md): a mistyped cannelloni host is refused rather
// than read as some address, and a replay log that is a FIFO, a device, huge, or all garbage is
// refused or summarised instead of hanging, growing without bound or passing silently.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include "exc/can/bus_registry.hpp"
#include "exc/can/candump.hpp"
#include "exc/can/cannelloni.hpp"

namespace exc::can {
namespace {

namespace fs = std::filesystem;

std::string endpoint_error(const std::string& spec) {
  try {
    (void)parse_cannelloni_endpoint(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CannelloniHost, LegacyNumericFormsAreRefusedNotReadAsAnAddress) {
  // getaddrinfo() reads "999999" as 0.15.66.63: a port typed where the host belongs.
  for (const char* spec : {"999999:20000", "10.1:20000", "127.1:20000", "1.2.3.4.5:20000", "256.0.0.1:20000",
                           "0x7f000001:20000", "0x7f.0.0.1:20000", "1e3:20000"}) {
    const std::string err = endpoint_error(spec);
    EXPECT_NE(err.find("host '"), std::string::npos) << spec << " -> '" << err << "'";
  }
  EXPECT_NE(endpoint_error("999999:20000").find("is not an IPv4 address a.b.c.d with each part 0..255"),
            std::string::npos);
}

TEST(CannelloniHost, NamesMustBeHostNames) {
  for (const char* spec : {"a b:20000", "exc_sim:20000", "-sim:20000", "sim-.local:20000", "a..b:20000",
                           "host/x:20000", "h\xc3\xa9:20000"}) {
    EXPECT_NE(endpoint_error(spec).find("host '"), std::string::npos) << spec;
  }
  EXPECT_NE(endpoint_error(std::string(254, 'a') + ":1").find("longer than 253"), std::string::npos);
}

TEST(CannelloniHost, AddressesAndNamesThatAreFineStillParse) {
  for (const char* spec : {"127.0.0.1:20000", "0.0.0.0:1", "255.255.255.255:65535", "localhost:20000:0",
                           "sim-1.example.org:20000", "a1:20000", "3com.example:1"}) {
    EXPECT_EQ(endpoint_error(spec), "") << spec;
  }
}

TEST(CannelloniHost, OpenBusNamesTheUrl) {
  try {
    (void)open_bus("cannelloni:999999:20000");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("CAN bus URL 'cannelloni:999999:20000'"), std::string::npos)
        << e.what();
  }
  CannelloniEndpoint ep;  // built in code, not parsed: the constructor applies the rule too
  ep.host = "999999";
  ep.remote_port = 20000;
  EXPECT_THROW(CannelloniBus(ep, {}), std::runtime_error);
}

class ReplayInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exc_replay_input_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string open_error(const std::string& file) {
    try {
      ReplayBus bus(file, {}, false);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(ReplayInput, AFifoIsRefusedWithoutBlocking) {
  const std::string p = path("log.fifo");
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  auto f = std::async(std::launch::async, [&] { return open_error(p); });
  ASSERT_EQ(f.wait_for(std::chrono::seconds(20)), std::future_status::ready)
      << "replay open blocked on a FIFO";
  EXPECT_EQ(f.get(), "replay:" + p + ": is a FIFO (named pipe), expected a candump log (a regular file)");
}

TEST_F(ReplayInput, DevZeroAndDirectoriesAreRefused) {
  EXPECT_EQ(open_error("/dev/zero"),
            "replay:/dev/zero: is a character device, expected a candump log (a regular file)");
  EXPECT_EQ(open_error(dir_.string()),
            "replay:" + dir_.string() + ": is a directory, expected a candump log");
  try {
    (void)open_bus("replay:/dev/zero");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("character device"), std::string::npos) << e.what();
  }
}

TEST_F(ReplayInput, ALogBeyondTheSizeBoundIsRefusedBeforeReading) {
  const std::string p = path("huge.log");
  { std::ofstream(p) << "(1.000000) can0 123#00\n"; }
  fs::resize_file(p, kReplayMaxBytes + 1);  // sparse: no disk used
  EXPECT_EQ(open_error(p), "replay:" + p + ": is " + std::to_string(kReplayMaxBytes + 1) +
                               " bytes, more than the 256 MiB a candump log may have");
}

TEST_F(ReplayInput, ALogWithNoValidFrameFailsNamingTheFirstBadLine) {
  const std::string p = path("bad.log");
  {
    std::ofstream out(p);
    for (int i = 0; i < 3; ++i) out << "(1.0) can0 12X#00\n";
  }
  EXPECT_EQ(open_error(p), "replay:" + p + ": no valid frame in the log (3 malformed lines; first: " + p +
                               ":1: bad hex digit in the identifier (column 14))");
  const std::string empty = path("empty.log");
  { std::ofstream{empty}; }
  EXPECT_EQ(open_error(empty), "replay:" + empty + ": no valid frame in the log (0 malformed lines)");
}

TEST_F(ReplayInput, ManyBadLinesAreCountedButOnlyTheFirstFewDescribed) {
  const std::string p = path("mostly_bad.log");
  {
    std::ofstream out(p);
    out << "(1.000000) can0 123#01\n";
    for (int i = 0; i < 5000; ++i) out << "(1.0) can0 12X#00\n";
    out << std::string(10000, 'y') << "\n";  // one over-long line (4096 max)
    out << "(2.000000) can0 123#02\n";
  }
  ReplayBus bus(p, {}, false);
  EXPECT_EQ(bus.frame_count(), 2u);
  EXPECT_EQ(bus.malformed_lines(), 5001u);
  ASSERT_EQ(bus.diagnostics().size(), kReplayMaxDiagnostics);
  EXPECT_EQ(bus.diagnostics()[0], p + ":2: bad hex digit in the identifier (column 14)");
}

TEST_F(ReplayInput, AnOverlongLineIsOneMalformedLineNotAHugeAllocation) {
  const std::string p = path("long.log");
  {
    std::ofstream out(p);
    out << "(1.000000) can0 123#01\n" << std::string(1 << 20, '(') << "\n";
  }
  ReplayBus bus(p, {}, false);
  EXPECT_EQ(bus.frame_count(), 1u);
  ASSERT_EQ(bus.diagnostics().size(), 1u);
  EXPECT_EQ(bus.diagnostics()[0], p + ":2: line longer than 4096 characters (column 4097)");
}

}  // namespace
}  // namespace exc::can
